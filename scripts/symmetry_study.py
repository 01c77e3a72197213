#!/usr/bin/env python3
"""Issue 18 study: symmetry deviations of A and D on symmetric meshes, symmetric branch.

For every shipped pattern with a symmetry (patterns/*.toml), folds to each magnitude with
`foldmat run --branch symmetric --no-estimate --json` and writes one CSV row per run with the
deviation of A and D from the class the pattern's symmetry implies (paper Sec. 6.1), the
largest asymmetry of the path before projection, and the negative-eigenvalue counts.

usage: scripts/symmetry_study.py OUT.csv [MAGNITUDES...] [-- extra foldmat run flags]
ONLY=a,b picks patterns; RUN_TIMEOUT_S=N stops (and records as skipped) a run that takes longer.
Rows are written as they finish, with wall and CPU time and the load.
"""
import csv, glob, json, os, resource, subprocess, sys, time

exe = os.environ.get("FOLDMAT") or os.path.join(os.path.dirname(__file__), "..", "target", "debug", "foldmat")
args = sys.argv[1:]
extra = []
if "--" in args:
    i = args.index("--")
    args, extra = args[:i], args[i + 1:]
out = args[0]
mags = [float(m) for m in args[1:]] or [30.0, 60.0]
only = os.environ.get("ONLY")
limit = float(os.environ["RUN_TIMEOUT_S"]) if os.environ.get("RUN_TIMEOUT_S") else None
keys = ["pattern", "order", "expected", "magnitude", "vertices", "dev_A", "dev_D", "class_A", "class_D",
        "max_asymmetry_m", "max_negative", "bifurcations", "energy_J", "max_strain", "wall_s", "cpu_s", "load1",
        "error"]
outf = open(out, "w", newline="")
writer = csv.DictWriter(outf, fieldnames=keys)
writer.writeheader()
outf.flush()


def keep(row):
    writer.writerow({k: row.get(k, "") for k in keys})
    outf.flush()


def cpu():
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


for path in sorted(glob.glob(os.path.join(os.path.dirname(__file__), "..", "patterns", "*.toml"))):
    name = os.path.basename(path)[:-5]
    if only and name not in only.split(","):
        continue
    sym = subprocess.run([exe, "pattern", "--symmetry", path], capture_output=True, text=True).stdout
    line = [l for l in sym.splitlines() if l.startswith("symmetry:")][0]
    order = int(line.split("group of order ")[1].split()[0])
    if order <= 1:
        continue
    expect = line.split("(")[1].split(")")[0]
    for mag in mags:
        t, c = time.time(), cpu()
        try:
            r = subprocess.run([exe, "run", path, "--magnitude", str(mag), "--quiet", "--no-estimate",
                                "--branch", "symmetric", "--json"] + extra, capture_output=True, text=True,
                               timeout=limit)
        except subprocess.TimeoutExpired:
            wall = time.time() - t
            keep(dict(pattern=name, order=order, expected=expect, magnitude=mag, wall_s=round(wall, 1),
                      load1=round(os.getloadavg()[0], 2), error="skipped: over %g s" % limit))
            print(name, mag, "SKIPPED after", round(wall, 1), "s", flush=True)
            continue
        wall, cpu_s = time.time() - t, cpu() - c
        try:
            d = json.loads(r.stdout)
        except Exception:
            keep(dict(pattern=name, order=order, expected=expect, magnitude=mag, wall_s=round(wall, 1),
                      cpu_s=round(cpu_s, 1), error=r.stderr.strip()[-300:]))
            print(name, mag, "FAILED", r.stderr.strip()[-300:], flush=True)
            continue
        cls = {"isotropic": "isotropic", "tetragonal": "tetragonal", "orthotropic": "orthotropic"}.get(expect)
        devA = d["symmetry"]["A"]["deviation"].get(cls) if cls else None
        devD = d["symmetry"]["D"]["deviation"].get(cls) if cls else None
        asym = max([a[2] for a in d.get("asymmetry_m", [])] or [float("nan")])
        neg = [n[2] for n in d.get("negative_eigenvalues", [])]
        row = dict(pattern=name, order=order, expected=expect, magnitude=d["fold"]["fold_magnitude_deg"],
                   vertices=d["stiffness"]["mesh"]["vertices"], dev_A=devA, dev_D=devD,
                   class_A=d["symmetry"]["A"]["class"], class_D=d["symmetry"]["D"]["class"],
                   max_asymmetry_m=asym, max_negative=max(neg) if neg else None,
                   bifurcations=len(d.get("bifurcations", [])),
                   energy_J=d["fold"]["energy"]["total"], max_strain=d["fold"]["max_membrane_strain"],
                   wall_s=round(wall, 1), cpu_s=round(cpu_s, 1), load1=round(os.getloadavg()[0], 2), error="")
        keep(row)
        print(row, flush=True)
outf.close()
