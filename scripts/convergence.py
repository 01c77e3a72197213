#!/usr/bin/env python3
"""Mesh convergence of K (issue 12): `foldmat run` on a pattern at four edge lengths
(h, h/sqrt 2, h/2, h/(2 sqrt 2)) with each bending operator and the physical hinge creases,
printing A11, A22, A12, D11, D22, D12, D66 and their relative change per refinement step.

    python3 scripts/convergence.py [--bin target/release/foldmat] [--h 1e-3] PATTERN...

Extra arguments after `--` are passed to `foldmat run` (e.g. `-- --crease-model paper`).
"""
import argparse
import json
import math
import subprocess
import sys
import time

ENTRIES = [("A11", "A", 0, 0), ("A22", "A", 1, 1), ("A12", "A", 0, 1),
           ("D11", "D", 0, 0), ("D22", "D", 1, 1), ("D12", "D", 0, 1), ("D66", "D", 2, 2)]


def run(binary, pattern, h, bending, extra):
    cmd = [binary, "run", pattern, "--edge-length", repr(h), "--json", "--quiet",
           "--bending", bending, "--fold-bending", bending] + extra
    t = time.time()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    wall = time.time() - t
    s = json.loads(out)["stiffness"]
    return s["mesh"]["vertices"], {n: s[b][i][j] for n, b, i, j in ENTRIES}, wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/release/foldmat")
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("patterns", nargs="+")
    args, extra = ap.parse_known_args()
    extra = [e for e in extra if e != "--"]
    hs = [args.h / math.sqrt(2) ** k for k in range(4)]
    for pattern in args.patterns:
        for bending in ["midedge", "paper"]:
            print(f"\n{pattern}, bending = {bending} {' '.join(extra)}")
            head = " | ".join(f"{n:>11}" for n, *_ in ENTRIES)
            print(f"| h [mm] | vertices | wall [s] | {head} |")
            print("|" + "---|" * (3 + len(ENTRIES)))
            prev = None
            worst_last = 0.0
            for k, h in enumerate(hs):
                n, vals, wall = run(args.bin, pattern, h, bending, extra)
                cells = [f"{vals[e]:11.5g}" for e, *_ in ENTRIES]
                print(f"| {1e3 * h:.3f} | {n} | {wall:.1f} | " + " | ".join(cells) + " |")
                if prev is not None:
                    ch = {e: (vals[e] - prev[e]) / abs(vals[e]) for e, *_ in ENTRIES}
                    print("| change | | | " + " | ".join(f"{100 * ch[e]:+10.2f}%" for e, *_ in ENTRIES) + " |")
                    if k == 3:
                        worst_last = max(abs(v) for v in ch.values())
                prev = vals
                sys.stdout.flush()
            print(f"largest change at the last step: {100 * worst_last:.2f} %")


if __name__ == "__main__":
    main()
