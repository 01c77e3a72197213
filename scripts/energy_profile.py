#!/usr/bin/env python3
"""Where a homogenized stiffness sits: bins the energy of one macro strain over the distance
to the nearest crease (or crease vertex), per element kind, from `foldmat run --energy-map`
CSV files (one per mesh, to see where two meshes differ).

usage: energy_profile.py [--load 4+5] [--by crease|vertex] [--bins-um 25,50,...] A.csv [B.csv ...]

--load: the macro strain s as a sum of unit strains, 1-based in the order
(eps_xx, eps_yy, gamma_xy, k_xx, k_yy, k_xy): "4+5" is spherical bending (k_xx = k_yy = 1),
"1" a stretch along x. The energy of an element is s^T K_e s / 2 per unit cell area [J/m^2 per
unit strain^2]; the table gives each bin's share of the total, then the energy per unit distance
(the bin's energy over its width, so that bins of different widths compare).
"""
import csv
import sys


def parse(argv):
    load, by, bins, files = "4+5", "crease", None, []
    it = iter(argv)
    for a in it:
        if a == "--load":
            load = next(it)
        elif a == "--by":
            by = next(it)
        elif a == "--bins-um":
            bins = [float(x) * 1e-6 for x in next(it).split(",")]
        else:
            files.append(a)
    if not files:
        sys.exit(__doc__)
    if bins is None:
        bins = [x * 1e-6 for x in (25, 50, 100, 200, 400, 800, 1600, 3200)]
    s = [0.0] * 6
    for term in load.split("+"):
        s[int(term) - 1] += 1.0
    return s, by, bins, files


def energy(row, s):
    e = 0.0
    for i in range(6):
        for j in range(i, 6):
            k = float(row[f"K{i + 1}{j + 1}"])
            e += (1.0 if i == j else 2.0) * s[i] * k * s[j]
    return 0.5 * e


def main():
    s, by, bins, files = parse(sys.argv[1:])
    column = "crease_distance_m" if by == "crease" else "vertex_distance_m"
    edges = [0.0] + bins + [float("inf")]
    labels = [f"<{b * 1e6:.0f}" for b in bins] + [f">{bins[-1] * 1e6:.0f}"]
    print(f"energy of load {s} by distance to the nearest {by} [um]; share of the total (%)")
    for f in files:
        rows = list(csv.DictReader(open(f)))
        total = sum(energy(r, s) for r in rows)
        kinds = sorted({r["kind"] for r in rows})
        print(f"\n{f}: total {total:.6e} J/m^2 ({len(rows)} elements)")
        print(f"{'kind':9s} " + " ".join(f"{l:>7s}" for l in labels) + "    all")
        for kind in kinds + ["all"]:
            sums = [0.0] * len(labels)
            for r in rows:
                if kind != "all" and r["kind"] != kind:
                    continue
                d = float(r[column])
                for b in range(len(labels)):
                    if edges[b] <= d < edges[b + 1]:
                        sums[b] += energy(r, s)
                        break
            print(f"{kind:9s} " + " ".join(f"{100 * x / total:7.2f}" for x in sums)
                  + f" {100 * sum(sums) / total:6.2f}")


if __name__ == "__main__":
    main()
