#!/usr/bin/env bash
# Scripted screenshot of the desktop app under a virtual X server.
#
# Opens patterns/miura.toml (or $1) in `foldmat view`, folds a few steps, waits until the live
# analysis of the last step is shown, saves a PNG screenshot and exits. Frame times are logged
# to stderr (`frame-times:` lines) and kept in the log file beside the screenshot.
#
# This script installs nothing. It needs, on Debian/Ubuntu:
#   apt-get update
#   apt-get install -y xvfb mesa-vulkan-drivers libegl1 libgl1-mesa-dri libxkbcommon-x11-0
# (Xvfb for the display; Mesa's llvmpipe/lavapipe gives wgpu a software Vulkan or GL device.)
#
# Usage: scripts/screenshot.sh [PATTERN] [OUT.png] [FOLD_STEPS] [EDGE_LENGTH_M]
#   env: FOLDMAT_BIN (default: cargo run --release), DISPLAY_NUM (default 99),
#        WGPU_BACKEND (e.g. gl; default: let wgpu choose, Vulkan on lavapipe),
#        REFINE (preview|standard|fine: the background refinement the screenshot waits for;
#        "off": the preview plots only; default standard),
#        SHEET (a load, e.g. bend:0:40: show the sheet scene of the last step's material under
#        it, its handle dragged there one move per frame, before the screenshot; the native
#        tiles are solved too unless SHEET_NATIVE=0)
set -euo pipefail

cd "$(dirname "$0")/.."
pattern="${1:-patterns/miura.toml}"
out="${2:-out/screenshot.png}"
steps="${3:-25}"
edge="${4:-}"
display_num="${DISPLAY_NUM:-99}"

for tool in Xvfb; do
    if ! command -v "$tool" >/dev/null; then
        echo "error: $tool not found; install: apt-get install -y xvfb mesa-vulkan-drivers libegl1 libgl1-mesa-dri libxkbcommon-x11-0" >&2
        exit 2
    fi
done

mkdir -p "$(dirname "$out")"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d /tmp/foldmat-xdg.XXXXXX)}"
chmod 700 "$XDG_RUNTIME_DIR"

Xvfb ":$display_num" -screen 0 1600x1000x24 -nolisten tcp >/dev/null 2>&1 &
xvfb_pid=$!
trap 'kill "$xvfb_pid" 2>/dev/null || true' EXIT
for _ in $(seq 50); do
    [ -e "/tmp/.X11-unix/X$display_num" ] && break
    sleep 0.1
done
export DISPLAY=":$display_num"

args=(view "$pattern" --fold-steps "$steps" --screenshot "$out" --exit --frame-log --size 1600x1000)
case "${REFINE:-standard}" in
    off) args+=(--no-refine) ;;
    *) args+=(--refine "${REFINE:-standard}") ;;
esac
if [ -n "$edge" ]; then
    args+=(--edge-length "$edge")
fi
if [ -n "${SHEET:-}" ]; then
    args+=(--sheet "$SHEET")
    if [ "${SHEET_NATIVE:-1}" = 0 ]; then
        args+=(--sheet-plate-only)
    fi
fi
log="${out%.png}.log"
if [ -n "${FOLDMAT_BIN:-}" ]; then
    "$FOLDMAT_BIN" "${args[@]}" 2>&1 | tee "$log"
else
    cargo run --release --quiet -- "${args[@]}" 2>&1 | tee "$log"
fi
test -s "$out"
echo "wrote $out (log: $log)"
