#!/usr/bin/env python3
"""Issue 18 studies: bifurcations of the symmetric path and mode renewal.

branches: for each pattern and mesh (the file's edge length h, and h / sqrt 2), folds to the
magnitude on the symmetric branch and on the free branch (stability watched on both) and
records energy, peak strain, the negative-eigenvalue counts, bifurcations, and A and D.
renewal: for each pattern and magnitude, folds with the flat-state mode and with the mode
renewed every N steps.

usage: scripts/branch_study.py branches OUT.csv MAG PATTERN...
       scripts/branch_study.py renewal OUT.csv N MAG[,MAG..] PATTERN...
"""
import csv, json, math, os, re, subprocess, sys, time

exe = os.environ.get("FOLDMAT") or os.path.join(os.path.dirname(__file__), "..", "target", "debug", "foldmat")
pdir = os.path.join(os.path.dirname(__file__), "..", "patterns")


def edge(name):
    t = open(os.path.join(pdir, name + ".toml")).read()
    return float(re.search(r"target_edge_length\s*=\s*([0-9.eE+-]+)", t).group(1))


def run(name, flags):
    t = time.time()
    r = subprocess.run([exe, "run", os.path.join(pdir, name + ".toml"), "--quiet", "--no-estimate", "--json"] + flags,
                       capture_output=True, text=True)
    wall = time.time() - t
    try:
        d = json.loads(r.stdout)
    except Exception:
        return dict(pattern=name, flags=" ".join(flags), error=r.stderr.strip()[-300:], wall_s=round(wall, 1))
    st = d["stiffness"]
    return dict(pattern=name, flags=" ".join(flags), vertices=st["mesh"]["vertices"],
                magnitude=d["fold"]["fold_magnitude_deg"], energy_J=d["fold"]["energy"]["total"],
                max_strain=d["fold"]["max_membrane_strain"],
                max_asymmetry_m=max([a[2] for a in d.get("asymmetry_m", [])] or [float("nan")]),
                negative=" ".join(str(n[2]) for n in d.get("negative_eigenvalues", [])),
                bifurcations=json.dumps(d.get("bifurcations", [])),
                renewals=len(d.get("renewals", [])),
                class_A=d["symmetry"]["A"]["class"], class_D=d["symmetry"]["D"]["class"],
                dev_A=json.dumps(d["symmetry"]["A"]["deviation"]), dev_D=json.dumps(d["symmetry"]["D"]["deviation"]),
                A=json.dumps(st["A"]), D=json.dumps(st["D"]), wall_s=round(wall, 1), error="")


mode, out = sys.argv[1], sys.argv[2]
rows = []
if mode == "branches":
    mag = sys.argv[3]
    for name in sys.argv[4:]:
        h = edge(name)
        for hh in [h, h / math.sqrt(2)]:
            for branch in ["symmetric", "free"]:
                row = run(name, ["--magnitude", mag, "--edge-length", "%.6g" % hh, "--branch", branch, "--watch-stability"])
                row["branch"] = branch
                rows.append(row)
                print({k: row.get(k) for k in ["pattern", "vertices", "branch", "magnitude", "energy_J", "max_strain", "max_asymmetry_m", "bifurcations", "class_A", "class_D", "wall_s", "error"]}, flush=True)
else:
    n, mags = sys.argv[3], sys.argv[4].split(",")
    for name in sys.argv[5:]:
        for mag in mags:
            for r in ["0", n]:
                row = run(name, ["--magnitude", mag, "--renew-every", r])
                row["branch"] = "renew " + r
                rows.append(row)
                print({k: row.get(k) for k in ["pattern", "vertices", "branch", "magnitude", "energy_J", "max_strain", "renewals", "wall_s", "error"]}, flush=True)
keys = ["pattern", "branch", "flags", "vertices", "magnitude", "energy_J", "max_strain", "max_asymmetry_m", "negative",
        "bifurcations", "renewals", "class_A", "class_D", "dev_A", "dev_D", "A", "D", "wall_s", "error"]
with open(out, "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=keys)
    w.writeheader()
    for r in rows:
        w.writerow({k: r.get(k, "") for k in keys})
