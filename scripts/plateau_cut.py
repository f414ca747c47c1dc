#!/usr/bin/env python3
"""What the fine sweep loses without its costliest quasi-static points (issue 41).

The validation sweeps (results/validation/fine_*/all/sweep.csv, `make validate`) are fitted by
`closure-fit fit --k-0-held 0.25` (the pipeline's [fit]) once with every point and once per
cut, a cut dropping low-K lubricated points of fine_lowk. For each cut: the largest change of
a fitted parameter in units of its standard error, and the largest change of the closure's
mu_eff (Eq. 8) and phi (Eq. 9) at any steady validation point in units of that point's
measured standard error. Writes results/validation/plateau_cut/{cuts.csv,cuts.md,provenance.json}.

    python3 scripts/plateau_cut.py
"""
import csv
import datetime
import json
import math
import os
import subprocess
import sys
import tempfile
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench import HERE, code_version, sha256, write_atomic, write_rows  # noqa: E402

VAL = os.path.join(HERE, "results", "validation")
FIT = os.path.join(HERE, "target", "release", "closure-fit")
OTHERS = ["fine_collapse", "fine_dry", "fine_kone"]
LOWK = os.path.join(VAL, "fine_lowk", "all", "sweep.csv")
# Cheapest first to costliest last of the K <= 1e-7 points (shear-cell plan --preset paper).
CUTS = [["r10_km8"], ["r1_km8", "r10_km8"], ["r01_km8", "r1_km8", "r10_km8"],
        ["r01_km8", "r1_km7", "r1_km8", "r10_km8"]]


def fit(lowk, out):
    sweeps = [os.path.join(VAL, s, "all", "sweep.csv") for s in OTHERS] + [lowk]
    r = subprocess.run([FIT, "fit", "--sweep", *sweeps, "--out", out, "--k-0-held", "0.25"],
                       capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"closure-fit failed:\n{r.stderr[-3000:]}")
    return tomllib.load(open(out, "rb"))


def mu(p, k):
    return p["mu_1"] + (p["mu_2"] - p["mu_1"]) / (1 + math.sqrt(p["k_0"] / k))


def phi(p, k):
    return p["phi_m"] / (1 + p["b"] * math.sqrt(k))


def main():
    if not os.path.exists(FIT):
        raise SystemExit(f"error: {FIT} is missing: run `make build`")
    work = tempfile.mkdtemp(prefix="plateau_cut_")
    full = fit(LOWK, os.path.join(work, "full.toml"))
    points = [r for s in OTHERS + ["fine_lowk"]
              for r in csv.DictReader(open(os.path.join(VAL, s, "all", "sweep.csv")))
              if r["steady"] == "true"]
    rows = list(csv.reader(open(LOWK)))
    ids = rows[0].index("point_id")
    out_rows = []
    for drop in CUTS:
        path = os.path.join(work, "lowk_" + "_".join(drop) + ".csv")
        with open(path, "w", newline="") as f:
            csv.writer(f).writerows([rows[0]] + [r for r in rows[1:] if r[ids] not in drop])
        cut = fit(path, path.replace(".csv", ".toml"))
        pa, pc, se = full["parameters"], cut["parameters"], full["standard_errors"]
        dparam = max((abs(pc[k] - pa[k]) / se[k], k) for k in pa if se[k] > 0)
        dmu = max((abs(mu(pc, float(r["k_number"])) - mu(pa, float(r["k_number"])))
                   / float(r["mu_eff_stderr"]), r["point_id"]) for r in points)
        dphi = max((abs(phi(pc, float(r["k_number"])) - phi(pa, float(r["k_number"])))
                    / float(r["phi_stderr"]), r["point_id"]) for r in points)
        out_rows.append({"dropped": " ".join(drop), "mu_1_full": pa["mu_1"],
                         "mu_1_cut": pc["mu_1"], "max_param_change_se": dparam[0],
                         "max_param_change_name": dparam[1],
                         "max_mu_eff_change_point_se": dmu[0], "at_point_mu": dmu[1],
                         "max_phi_change_point_se": dphi[0], "at_point_phi": dphi[1]})
    dest = os.path.join(VAL, "plateau_cut")
    os.makedirs(dest, exist_ok=True)
    write_rows(os.path.join(dest, "cuts.csv"),
               [{k: f"{v:.6g}" if isinstance(v, float) else v for k, v in r.items()}
                for r in out_rows])
    md = [f"Validation points: {len(points)} steady. Fit: closure-fit --k-0-held 0.25.", "",
          "| dropped | mu_1 | largest parameter change (its SEs) | largest mu_eff change "
          "(the point's SEs) | largest phi change (the point's SEs) |", "|---|---|---|---|---|"]
    for r in out_rows:
        md.append(f"| {r['dropped']} | {r['mu_1_full']:.4f} -> {r['mu_1_cut']:.4f} | "
                  f"{r['max_param_change_se']:.2f} ({r['max_param_change_name']}) | "
                  f"{r['max_mu_eff_change_point_se']:.2f} ({r['at_point_mu']}) | "
                  f"{r['max_phi_change_point_se']:.2f} ({r['at_point_phi']}) |")
    write_atomic(os.path.join(dest, "cuts.md"), "\n".join(md) + "\n")
    prov = {"script": "scripts/plateau_cut.py", "code_version": code_version(),
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            "closure_fit_sha256": sha256(FIT),
            "sweeps_sha256": {s: sha256(os.path.join(VAL, s, "all", "sweep.csv"))
                              for s in OTHERS + ["fine_lowk"]}}
    write_atomic(os.path.join(dest, "provenance.json"), json.dumps(prov, indent=2) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
