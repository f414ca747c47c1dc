#!/usr/bin/env python3
"""Error against wall time over the levers (issue 8): the shear-cell point of
validation/fine_cost.toml (particle count, measurement strain, stiffness number, dt safety)
and the compactor runs of validation/coarse_sensitivity.toml (stiffness reduction, dt
safety, the gyration speed-up, the eta mapping). Reads what `make validate` wrote; writes
results/validation/error_vs_time.{csv,md,png}. Generated, never hand-edited.

Shear cell: the error of mu_eff is its shift from the reference run (4000 spheres,
measurement strain 4), taken on mu_eff / Eq. 8 at each run's own measured K (the slip
control leaves each cell at a slightly different K; this removes that to first order), with
the combined standard error. Compactor: the shift of the final %Gmm and of the compaction
slope from `base` (E / 10, gyration x 50, dt safety 0.2); when a stiffer E / 5 run of the
same model version exists, base's own error is read against it.

Cost: particle-steps for the shear cell and steps relative to base (simulated time / dt)
for the compactor, because the rows were run in several sessions on a shared machine (and the
compactor's base with the engine before the batched kernel): their wall seconds are kept
but are not comparable with each other.

Usage: scripts/error_vs_time.py [results/validation]
"""
import csv
import math
import os
import re
import sys

ROOT = sys.argv[1] if len(sys.argv) > 1 else "results/validation"
MU1, MU2, K0 = 0.27, 2.2, 0.25  # Table 2 (reference/paper-table2.toml)


def mu_eq8(k):
    return MU1 + (MU2 - MU1) / (1 + math.sqrt(K0 / k))


def read(path):
    return list(csv.DictReader(open(path))) if os.path.exists(path) else []


def lever_of(preset):
    """n1000_s1_k3e4 -> (1000, 1.0, 'E/sigma 3e4'); the defaults are E/sigma 1e4, dt 0.2."""
    m = re.fullmatch(r"n(\d+)_s(\d+)(?:_(k|dt)(\w+))?", preset)
    n, s = int(m.group(1)), float(m.group(2).replace("05", "0.5"))
    if m.group(3) == "k":
        return n, s, f"E/sigma {m.group(4)}"
    if m.group(3) == "dt":
        return n, s, f"dt safety {m.group(4)[0]}.{m.group(4)[1:]}"
    return n, s, "defaults"


def shear_cell():
    rows = read(os.path.join(ROOT, "fine_cost", "summary.csv"))
    ref = next((r for r in rows if r["preset"] == "n4000_s4"), None)
    if ref is None:
        return []
    qr = float(ref["mu_eff"]) / mu_eq8(float(ref["k_number"]))
    sr = float(ref["mu_eff_stderr"]) / float(ref["mu_eff"])
    out = []
    for r in rows:
        n, s, lever = lever_of(r["preset"])
        q = float(r["mu_eff"]) / mu_eq8(float(r["k_number"]))
        se = math.hypot(float(r["mu_eff_stderr"]) / float(r["mu_eff"]), sr)
        out.append({
            "study": "shear_cell", "run": r["preset"], "particles": n, "measure_strain": s,
            "lever": lever, "wall_s": float(r["wall_s"]),
            "cost": int(r["particles"]) * int(r["steps"]), "cost_of": "particle-steps",
            "error_percent": 100 * (q / qr - 1) if r is not ref else 0.0,
            "error_se_percent": 100 * se if r is not ref else 0.0,
            "second_error_percent": 100 * (float(r["phi"]) / float(ref["phi"]) - 1),
            "error_of": "mu_eff / Eq. 8 vs n4000_s4", "second_error_of": "phi vs n4000_s4",
        })
    return sorted(out, key=lambda x: x["cost"])


def compactor():
    rows = read(os.path.join(ROOT, "coarse_sensitivity", "report.csv"))
    rows = [r for r in rows if r["binder"] == "gnp_0.0"]
    base = next((r for r in rows if r["preset"] == "base"), None)
    if base is None:
        return []
    stiff = next((r for r in rows if r["preset"] == "stiffness_5"), None)
    out = []
    for r in rows:
        ref = stiff if (r["preset"] == "base" and stiff) else base
        out.append({
            "study": "compactor", "run": r["preset"], "particles": 462, "measure_strain": "",
            "lever": r["preset"], "wall_s": float(r["wall_s"]),
            # Steps are simulated time / dt (the report's steps_vs_base).
            "cost": float(r["steps_vs_base"]), "cost_of": "steps relative to base",
            "error_percent": float(r["final_gmm_percent"]) - float(ref["final_gmm_percent"]),
            "error_se_percent": "",
            "second_error_percent": float(r["gmm_slope_percent_per_decade"])
            - float(ref["gmm_slope_percent_per_decade"]),
            "error_of": f"final %Gmm minus {ref['preset']}'s (points)",
            "second_error_of": f"slope minus {ref['preset']}'s (%Gmm per decade)",
        })
    return sorted(out, key=lambda x: x["cost"])


def provenance_footer():
    """What the figure was made from: the script, the commit, the two input tables' hashes."""
    import hashlib
    import subprocess
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        rev = "unknown"
    parts = [f"scripts/error_vs_time.py, commit {rev}"]
    for rel in ("fine_cost/summary.csv", "coarse_sensitivity/report.csv"):
        path = os.path.join(ROOT, rel)
        if os.path.exists(path):
            digest = hashlib.sha256(open(path, "rb").read()).hexdigest()[:16]
            parts.append(f"{rel} sha256 {digest}")
    return "; ".join(parts)


def write_atomic(path, text):
    with open(path + ".part", "w") as f:
        f.write(text)
    os.replace(path + ".part", path)


def main():
    sc, co = shear_cell(), compactor()
    rows = sc + co
    if not rows:
        sys.exit(f"no fine_cost or coarse_sensitivity results under {ROOT}: run make validate")
    cols = list(rows[0])
    import io
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols)
    w.writeheader()
    w.writerows(rows)
    write_atomic(os.path.join(ROOT, "error_vs_time.csv"), buf.getvalue())
    L = ["# Error against wall time (issue 8)\n",
         "Generated by `scripts/error_vs_time.py` from `make validate` outputs; do not edit.\n",
         "## Shear-cell point (lubricated, K = 1e-3, J/I^2 = 1; reference 4000 spheres, strain 4)\n",
         "Cost in particle-steps (machine-independent); wall seconds as measured when each run was made",
         "(the rows come from several sessions on a shared 2-core machine and two engine versions: compare",
         "particle-steps, not seconds). Errors within about 2 standard errors are noise: the dt 0.1 run, which",
         "cannot be less accurate than dt 0.2, sits at -3.3 % (se 2.4).\n",
         "| run | particles | measure strain | lever | particle-steps | wall s | mu_eff error (se) | phi error |",
         "|---|---|---|---|---|---|---|---|"]
    for r in sc:
        L.append(f"| {r['run']} | {r['particles']} | {r['measure_strain']:g} | {r['lever']} | "
                 f"{r['cost']:.2e} | {r['wall_s']:.0f} | {r['error_percent']:+.1f} % "
                 f"({r['error_se_percent']:.1f}) | {r['second_error_percent']:+.2f} % |")
    L += ["", "## Compactor (0.15 kg, 462 spheres, 50 mm mould, 20 gyrations, gnp_0.0)\n",
          "Cost as steps relative to base (simulated time / dt: the gyration speed-up shortens the time, the",
          "time-step levers change dt); wall seconds as",
          "measured, one thread, two runs at a time. Only runs of base's model version are compared",
          "(coarse_sensitivity/report.md lists the stale ones).\n",
          "| run | steps / base | wall s | final %Gmm shift (points) | slope shift (%Gmm/decade) | against |",
          "|---|---|---|---|---|---|"]
    for r in co:
        L.append(f"| {r['run']} | {r['cost']:.2f} | {r['wall_s']:.0f} | {r['error_percent']:+.2f} | "
                 f"{r['second_error_percent']:+.2f} | {r['error_of'].split(' minus ')[1].split(chr(39))[0]} |")
    write_atomic(os.path.join(ROOT, "error_vs_time.md"), "\n".join(L) + "\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed (python3 -m pip install matplotlib): no PNG")
        return
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    for r in sc:
        if r["run"] == "n4000_s4":
            continue
        marker = {"defaults": "o"}.get(r["lever"], "s" if r["lever"].startswith("E") else "^")
        a.errorbar(r["cost"], abs(r["error_percent"]), yerr=r["error_se_percent"],
                   fmt=marker, color="C0" if r["lever"] == "defaults" else "C1", capsize=2)
        a.annotate(r["run"], (r["cost"], abs(r["error_percent"])), fontsize=6,
                   xytext=(3, 3), textcoords="offset points")
    a.set_xscale("log")
    a.set_xlabel("particle-steps")
    a.set_ylabel("|mu_eff error| vs 4000 spheres, strain 4 (%)")
    a.set_title("Shear-cell point: o size/strain, s stiffness, ^ dt")
    for r in co:
        b.plot(r["cost"], abs(r["error_percent"]), "o", color="C0")
        b.plot(r["cost"], abs(r["second_error_percent"]), "s", color="C2")
        b.annotate(r["run"], (r["cost"], abs(r["error_percent"])), fontsize=7,
                   xytext=(3, 3), textcoords="offset points")
    b.plot([], [], "o", color="C0", label="|final %Gmm shift| (points)")
    b.plot([], [], "s", color="C2", label="|slope shift| (%Gmm per decade)")
    b.set_xlabel("steps relative to base (simulated time / dt)")
    b.set_ylabel("shift against the reference run")
    same = len({round(r["cost"], 6) for r in co}) == 1
    b.set_title("Compactor, 462 spheres, 20 gyrations"
                + (": one dt for all (lubrication-bound)" if same else ""))
    b.legend(fontsize=8)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.text(0.01, 0.005, provenance_footer(), fontsize=6, color="0.4")
    tmp = os.path.join(ROOT, "error_vs_time.part.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, os.path.join(ROOT, "error_vs_time.png"))


if __name__ == "__main__":
    main()
