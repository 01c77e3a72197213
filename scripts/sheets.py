#!/usr/bin/env python3
"""Finite sheets (issue 15): native-scale tiles against the homogenized plate.

Folds each pattern once (`foldmat fold`, default settings: 60 deg RMS crease angle), then runs
`foldmat sheet STATE --tiles T --load L --json` for every tile count and load, and prints one
markdown table row per run (the table of docs/results/sheets.md):

    python3 scripts/sheets.py [--bin target/debug/foldmat] [--out out/sheets]
        [--tiles 3x3,4x4,6x6] [--loads bend:0:30,bend:90:30,stretch:0:0.01,stretch:90:0.01]
        [--edge-length M] [--plate-triangles N | --plate-edge-length M] [--load-steps N]
        [--timeout S] PATTERN...

`--edge-length` is the cell mesh's (passed to `foldmat fold`); without `--plate-triangles` or
`--plate-edge-length` the plate gets `foldmat sheet`'s default (its edge one plate bending
length of the material, at least 112 triangles per tile).

Each run's OBJ/PLY, overlay.png and sheet.json go to OUT/NAME-TILES-LOAD/. Wall time is the
whole command (homogenization of the state included), cpu the process's CPU seconds; the load average is `os.getloadavg()`
when the run ended (a shared machine: compare the time ratios, not the absolute times).
`--timeout S` stops a run after S seconds of wall time and prints it as skipped.
"""
import argparse
import json
import os
import subprocess
import sys
import time


def fold(binary, pattern, out, extra):
    name = os.path.splitext(os.path.basename(pattern))[0]
    state = os.path.join(out, "states", f"{name}.state.json")
    if not os.path.exists(state):
        subprocess.run([binary, "fold", pattern, "-o", os.path.join(out, "states"), "--quiet"]
                       + extra, check=True, capture_output=True, text=True)
    return name, state


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/debug/foldmat")
    ap.add_argument("--out", default="out/sheets")
    ap.add_argument("--tiles", default="3x3")
    ap.add_argument("--loads", default="bend:0:30,bend:90:30,stretch:0:0.01,stretch:90:0.01")
    ap.add_argument("--edge-length", default=None)
    ap.add_argument("--plate-triangles", default=None)
    ap.add_argument("--plate-edge-length", default=None)
    ap.add_argument("--load-steps", default=None)
    ap.add_argument("--timeout", type=float, default=None)
    ap.add_argument("patterns", nargs="+")
    a = ap.parse_args()
    extra = ["--edge-length", a.edge_length] if a.edge_length else []
    print("| pattern | tiles | load | native tri | plate tri | k_orth native [1/m] | k_orth plate [1/m]"
          " | k_along native / plate [1/m] | kind native / plate | energy native / plate [J]"
          " | rms / max dist / size | Newton native / plate | s/step native / plate | ratio"
          " | wall / cpu [s] | load avg |")
    print("|" + "---|" * 16)
    for p in a.patterns:
        name, state = fold(a.bin, p, a.out, extra)
        for tiles in a.tiles.split(","):
            for load in a.loads.split(","):
                plate = ["--plate-triangles", a.plate_triangles] if a.plate_triangles else []
                tag = f"-plate{a.plate_triangles}" if a.plate_triangles else ""
                if a.plate_edge_length:
                    plate += ["--plate-edge-length", a.plate_edge_length]
                    tag += f"-edge{a.plate_edge_length}"
                if a.load_steps:
                    plate += ["--load-steps", a.load_steps]
                    tag += f"-steps{a.load_steps}"
                d = os.path.join(a.out, f"{name}-{tiles}-{load.replace(':', '_')}{tag}")
                t = time.time()
                try:
                    r = subprocess.run([a.bin, "sheet", state, "--tiles", tiles, "--load", load,
                                        "--json", "--quiet", "-o", d] + plate,
                                       capture_output=True, text=True, timeout=a.timeout)
                except subprocess.TimeoutExpired:
                    print(f"| {name} | {tiles} | {load} | skipped: still running after"
                          f" {a.timeout:.0f} s (load avg {os.getloadavg()[0]:.1f}) |")
                    sys.stdout.flush()
                    continue
                wall = time.time() - t
                if r.returncode != 0:
                    print(f"| {name} | {tiles} | {load} | failed: {r.stderr.strip().splitlines()[-1]} |")
                    sys.stdout.flush()
                    continue
                j = json.loads(r.stdout)
                n, h = j["native"], j["homogenized"]
                print(f"| {name} | {tiles} | {load} | {n['triangles']} | {h['triangles']}"
                      f" | {n['orthogonal_curvature']:+.3f} | {h['orthogonal_curvature']:+.3f}"
                      f" | {n['along_curvature']:+.2f} / {h['along_curvature']:+.2f}"
                      f" | {n['curvature_kind']} / {h['curvature_kind']}"
                      f" | {n['energy_J']:.3e} / {h['energy_J']:.3e}"
                      f" | {j['rms_distance_over_size']:.2e} / {j['max_distance_over_size']:.2e}"
                      f" | {n['newton_steps']} / {h['newton_steps']}"
                      f" | {n['step_time_s']:.3f} / {h['step_time_s']:.4f} | {j['step_time_ratio']:.0f}x"
                      f" | {wall:.0f} / {j['cpu_s']:.0f} | {os.getloadavg()[0]:.1f} |")
                sys.stdout.flush()


if __name__ == "__main__":
    main()
