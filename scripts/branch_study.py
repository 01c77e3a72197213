#!/usr/bin/env python3
"""Issue 18 studies: bifurcations of the symmetric path and mode renewal.

branches: for each pattern and mesh (the file's edge length h, and h / sqrt 2; EDGE_FACTORS=1,0.5
picks other multiples of h), folds to the magnitude on the symmetric branch and on the free
branch (stability watched on both) and records energy (and its membrane / bending split), peak
strain, the negative-eigenvalue counts, bifurcations, A and D (the matrices, their Voigt entries,
k_mem and k_bend extremes with their directions), wall and CPU time and the load. Rows are
written as they finish.
renewal: for each pattern and magnitude, folds with the flat-state mode and with the mode
renewed every N steps.

usage: scripts/branch_study.py branches OUT.csv MAG PATTERN...
       scripts/branch_study.py renewal OUT.csv N MAG[,MAG..] PATTERN...
"""
import csv, json, math, os, re, resource, subprocess, sys, time

exe = os.environ.get("FOLDMAT") or os.path.join(os.path.dirname(__file__), "..", "target", "debug", "foldmat")
pdir = os.path.join(os.path.dirname(__file__), "..", "patterns")


def edge(name):
    t = open(os.path.join(pdir, name + ".toml")).read()
    return float(re.search(r"target_edge_length\s*=\s*([0-9.eE+-]+)", t).group(1))


def cpu():
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def run(name, flags):
    t, c = time.time(), cpu()
    r = subprocess.run([exe, "run", os.path.join(pdir, name + ".toml"), "--quiet", "--no-estimate", "--json"] + flags,
                       capture_output=True, text=True)
    wall, cpu_s = time.time() - t, cpu() - c
    try:
        d = json.loads(r.stdout)
    except Exception:
        return dict(pattern=name, flags=" ".join(flags), error=r.stderr.strip()[-300:], wall_s=round(wall, 1),
                    cpu_s=round(cpu_s, 1))
    st = d["stiffness"]
    sm = d.get("summary") or {}
    ext = {}
    for key, short in [("membrane_stiffness", "k_mem"), ("bending_stiffness", "k_bend")]:
        for end in ["max", "min"]:
            e = sm.get(key + "_" + end) or {}
            ext["%s_%s" % (short, end)] = e.get("value", "")
            ext["%s_%s_deg" % (short, end)] = e.get("alpha_deg", "")
    # Voigt entries (engineering shear and twist): 11, 22, 12, 66.
    for blk in ["A", "D"]:
        m = st[blk]
        for lab, (i, j) in [("11", (0, 0)), ("22", (1, 1)), ("12", (0, 1)), ("66", (2, 2)), ("16", (0, 2)), ("26", (1, 2))]:
            ext[blk + lab] = m[i][j]
    return dict(pattern=name, flags=" ".join(flags), vertices=st["mesh"]["vertices"],
                magnitude=d["fold"]["fold_magnitude_deg"], energy_J=d["fold"]["energy"]["total"],
                membrane_J=d["fold"]["energy"]["membrane"], bending_J=d["fold"]["energy"]["bending"],
                mode_symmetric_fraction=(d["fold"].get("mode") or {}).get("symmetric_fraction"),
                **ext,
                max_strain=d["fold"]["max_membrane_strain"],
                max_asymmetry_m=max([a[2] for a in d.get("asymmetry_m", [])] or [float("nan")]),
                negative=" ".join(str(n[2]) for n in d.get("negative_eigenvalues", [])),
                bifurcations=json.dumps(d.get("bifurcations", [])),
                renewals=len(d.get("renewals", [])),
                class_A=d["symmetry"]["A"]["class"], class_D=d["symmetry"]["D"]["class"],
                dev_A=json.dumps(d["symmetry"]["A"]["deviation"]), dev_D=json.dumps(d["symmetry"]["D"]["deviation"]),
                A=json.dumps(st["A"]), D=json.dumps(st["D"]), wall_s=round(wall, 1), cpu_s=round(cpu_s, 1),
                load1=round(os.getloadavg()[0], 2), error="")


mode, out = sys.argv[1], sys.argv[2]
keys = ["pattern", "branch", "flags", "vertices", "magnitude", "energy_J", "membrane_J", "bending_J", "max_strain",
        "max_asymmetry_m", "mode_symmetric_fraction", "negative", "bifurcations", "renewals", "class_A", "class_D",
        "dev_A", "dev_D",
        "A11", "A22", "A12", "A66", "A16", "A26", "D11", "D22", "D12", "D66", "D16", "D26",
        "k_mem_max", "k_mem_max_deg", "k_mem_min", "k_mem_min_deg",
        "k_bend_max", "k_bend_max_deg", "k_bend_min", "k_bend_min_deg",
        "A", "D", "wall_s", "cpu_s", "load1", "error"]
# Written row by row (flushed), so a stopped study keeps the rows it finished.
outf = open(out, "w", newline="")
writer = csv.DictWriter(outf, fieldnames=keys)
writer.writeheader()
outf.flush()
rows = []


def keep(row):
    rows.append(row)
    writer.writerow({k: row.get(k, "") for k in keys})
    outf.flush()


if mode == "branches":
    mag = sys.argv[3]
    for name in sys.argv[4:]:
        h = edge(name)
        factors = [float(x) for x in os.environ.get("EDGE_FACTORS", "1,%r" % (1 / math.sqrt(2))).split(",")]
        for hh in [h * f for f in factors]:
            for branch in ["symmetric", "free"]:
                row = run(name, ["--magnitude", mag, "--edge-length", "%.6g" % hh, "--branch", branch, "--watch-stability"])
                row["branch"] = branch
                keep(row)
                print({k: row.get(k) for k in ["pattern", "vertices", "branch", "magnitude", "energy_J", "max_strain", "max_asymmetry_m", "bifurcations", "class_A", "class_D", "wall_s", "cpu_s", "load1", "error"]}, flush=True)
else:
    n, mags = sys.argv[3], sys.argv[4].split(",")
    for name in sys.argv[5:]:
        for mag in mags:
            for r in ["0", n]:
                row = run(name, ["--magnitude", mag, "--renew-every", r])
                row["branch"] = "renew " + r
                keep(row)
                print({k: row.get(k) for k in ["pattern", "vertices", "branch", "magnitude", "energy_J", "max_strain", "renewals", "wall_s", "error"]}, flush=True)
outf.close()
