#!/bin/sh
# The full fuzz run of issue 16: COUNT (default 10000) mutated cases per input kind (pattern
# TOML, state JSON, K JSON, command-line arguments, SVG and FOLD imports; FOLDMAT_FUZZ_KINDS
# picks some, e.g. svg,fold). It runs in the test profile, which is
# optimized (opt-level 2, dependencies 3) and keeps debug assertions and overflow checks, so
# the fuzz also catches integer overflow; set FUZZ_PROFILE=--release for the release build.
# The whole run is under a 16 GiB address-space cap (each binary case has its own 4 GiB
# cap). Prints the counts per kind; failing cases go to target/fuzz-failures/.
# Seed: FOLDMAT_FUZZ_SEED (default 16).
set -eu
COUNT=${1:-10000}
cd "$(dirname "$0")/.."
ulimit -v 16777216
FOLDMAT_FUZZ_CASES=$COUNT exec cargo test ${FUZZ_PROFILE:-} --test integration fuzz_many -- --ignored --nocapture
