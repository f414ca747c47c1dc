#!/usr/bin/env python3
"""Report of the coarse-scale sensitivity study (scripts/validate_coarse.sh).

For each preset: the gnp_0.0 curve against `base`'s: the phi_coarse and %Gmm differences at
the last gyration, the compaction slope (per decade of N, with its standard error from
summary.csv), and the measured regime (inertial number, overlap, lubrication/contact force
ratio). Next to it, the binder effect: base's gnp_6.0 minus gnp_0.0 (Table 3's extremes).
A preset run under another model version than base's (provenance `model_version`: the
engine or the compactor changed its numbers since) is not compared; it is listed as
stale, to be rerun. Presets named common_fill* hold gnp_6.0 alone, compacting gnp_0.0's
filling of their seed: they are read as pairs with that seed's gnp_0.0 run (the binder's
effect without the filling's scatter). Usage: coarse_sensitivity_report.py OUT base PRESET... Writes
OUT/report.md and OUT/report.csv. Standard library only.
"""
import csv, json, os, sys

out = sys.argv[1]
# common_fill*: gnp_6.0 alone on gnp_0.0's filling (levers.filling_binder), read in pairs below.
COMMON = [p for p in sys.argv[2:] if p.startswith("common_fill")]
PRESETS = [p for p in sys.argv[2:] if p not in COMMON] or ["base"]


def rows(preset, binder):
    with open(os.path.join(out, preset, f"{binder}.csv")) as f:
        return [{k: float(v) if v not in ("",) else None for k, v in r.items()} for r in csv.DictReader(f)]


def summary(preset, binder):
    with open(os.path.join(out, preset, "summary.csv")) as f:
        for r in csv.DictReader(f):
            if r["binder"] == binder:
                return r
    raise SystemExit(f"{preset}: no summary row for {binder}")


def prov(preset, binder):
    with open(os.path.join(out, preset, f"{binder}.provenance.json")) as f:
        return json.load(f)


def mean(v):
    v = [x for x in v if x is not None]
    return sum(v) / len(v) if v else float("nan")


def steps(pv, curve):
    """The run's steps: recorded in the provenance since stop 27; before, the curve's clock
    (step x dt, from the start of the filling) over the one dt of a run that kept it (every
    "contact_step" run here). (Until stop 27 this added the fill's time to the clock again
    and read both at the final dt: wrong for the model-4 runs, whose dt was lowered.)"""
    if "steps" in pv:
        return pv["steps"]
    return curve[-1]["time_s"] / pv["dt_s"]


base = rows("base", "gnp_0.0")
base_pv = prov("base", "gnp_0.0")
model = base_pv["model_version"]
base_steps = steps(base_pv, base)
if prov("base", "gnp_6.0")["model_version"] != model:
    raise SystemExit("base: gnp_0.0 and gnp_6.0 were run under different model versions; rerun base")
table, stale = [], []
for p in PRESETS:
    pv = prov(p, "gnp_0.0")
    if pv["model_version"] != model:
        stale.append(f"{p} (model version {pv['model_version']})")
        continue
    r = rows(p, "gnp_0.0")
    s = summary(p, "gnp_0.0")
    table.append({
        "preset": p,
        "binder": "gnp_0.0",
        "final_phi_coarse": r[-1]["phi_coarse"],
        "d_final_phi_coarse": r[-1]["phi_coarse"] - base[-1]["phi_coarse"],
        "final_gmm_percent": r[-1]["gmm_percent"],
        "d_final_gmm_percent": r[-1]["gmm_percent"] - base[-1]["gmm_percent"],
        "gmm_slope_percent_per_decade": float(s["gmm_slope_percent_per_decade"]),
        "gmm_slope_stderr": float(s["gmm_slope_stderr"]),
        "mean_inertial_number": mean([x["inertial_number"] for x in r]),
        "mean_overlap_fraction": mean([x["mean_overlap_fraction"] for x in r]),
        "mean_lubrication_to_contact_force": mean([x["lubrication_to_contact_force"] for x in r]),
        # The shear-rate ceiling (model 5): the compaction's ceiling, the mean share of
        # lubricated pairs above it and what it changes in the pair forces (over contact).
        "ceiling_1_s": (pv.get("lubrication_shear_rate_ceiling_1_s") or {}).get("compaction"),
        "mean_pairs_above_ceiling": mean([x.get("shear_rate_ceiling_pair_fraction") for x in r]),
        "mean_ceiling_force_change": mean([x.get("shear_rate_ceiling_force_change") for x in r]),
        "dt_s": pv["dt_s"],
        "final_time_s": r[-1]["time_s"],
        "steps_vs_base": steps(pv, r) / base_steps,
        "wall_s": r[-1]["wall_s"],
        "forced": pv["regime"]["forced"],
        "model_version": pv["model_version"],
    })
b6 = rows("base", "gnp_6.0")
s6 = summary("base", "gnp_6.0")
binder = {
    "d_final_phi_coarse": b6[-1]["phi_coarse"] - base[-1]["phi_coarse"],
    "d_final_gmm_percent": b6[-1]["gmm_percent"] - base[-1]["gmm_percent"],
    "gmm_slope_percent_per_decade": float(s6["gmm_slope_percent_per_decade"]),
    "gmm_slope_stderr": float(s6["gmm_slope_stderr"]),
    "mean_lubrication_to_contact_force": mean([x["lubrication_to_contact_force"] for x in b6]),
}

with open(os.path.join(out, "report.csv.part"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(table[0].keys()))
    w.writeheader()
    w.writerows(table)
os.replace(os.path.join(out, "report.csv.part"), os.path.join(out, "report.csv"))

L = []
L.append("# Coarse-scale sensitivity (generated by scripts/coarse_sensitivity_report.py)\n")
L.append("Command: `make validate` (scripts/validate_coarse.sh, config "
         "validation/coarse_sensitivity.toml: 0.15 kg of the default gradation below 9.5 mm "
         "(462 spheres) in a 50 mm mould, 20 gyrations, paper's Table 2 closure). Each preset changes one "
         "thing against `base` (E / 10, gyration x 50, Eqs. 3-4 mapping, dt_safety 0.2); wall seconds "
         "are as measured when each run was made (several sessions on a shared machine): compare "
         "steps / base; "
         f"binder gnp_0.0 (0.24 Pa s). Model version {model}.\n")
def fmt(x, spec):
    return "-" if x is None or x != x else format(x, spec)


L.append("| preset | final phi_coarse | diff vs base | final %Gmm | diff | slope %Gmm/decade (se) | mean I | mean overlap/d | lub/contact | ceiling 1/s | pairs above | ceiling change/contact | dt s | steps / base | wall s |")
L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for t in table:
    L.append(f"| {t['preset']}{' (forced)' if t['forced'] else ''} | {t['final_phi_coarse']:.4f} | {t['d_final_phi_coarse']:+.4f} | "
             f"{t['final_gmm_percent']:.2f} | {t['d_final_gmm_percent']:+.2f} | {t['gmm_slope_percent_per_decade']:.2f} ({t['gmm_slope_stderr']:.2f}) | "
             f"{t['mean_inertial_number']:.2e} | {t['mean_overlap_fraction']:.2e} | {t['mean_lubrication_to_contact_force']:.2e} | "
             f"{fmt(t['ceiling_1_s'], '.0f')} | {fmt(t['mean_pairs_above_ceiling'], '.2e')} | {fmt(t['mean_ceiling_force_change'], '.1e')} | "
             f"{t['dt_s']:.2e} | {t['steps_vs_base']:.2f} | {t['wall_s']:.0f} |")
L.append("")
# Filling-to-filling scatter: base and the seed_* presets, both binders.
fillings = ["base"] + [p for p in PRESETS if p.startswith("seed_") and p not in [x.split()[0] for x in stale]]
if len(fillings) > 1:
    def sd(v):
        m = sum(v) / len(v)
        return (sum((x - m) ** 2 for x in v) / (len(v) - 1)) ** 0.5
    per = {b: [rows(f, b)[-1]["phi_coarse"] for f in fillings] for b in ("gnp_0.0", "gnp_6.0")}
    slopes = {b: [float(summary(f, b)["gmm_slope_percent_per_decade"]) for f in fillings] for b in ("gnp_0.0", "gnp_6.0")}
    diffs = [a6 - a0 for a0, a6 in zip(per["gnp_0.0"], per["gnp_6.0"])]
    sdiffs = [a6 - a0 for a0, a6 in zip(slopes["gnp_0.0"], slopes["gnp_6.0"])]
    n = len(fillings)
    L.append(f"Filling-to-filling scatter ({', '.join(fillings)}: the same mix and levers, other seeds): "
             f"final phi_coarse of gnp_0.0 {', '.join(f'{x:.4f}' for x in per['gnp_0.0'])} (SD {sd(per['gnp_0.0']):.4f}), "
             f"of gnp_6.0 {', '.join(f'{x:.4f}' for x in per['gnp_6.0'])} (SD {sd(per['gnp_6.0']):.4f}); "
             f"slopes of gnp_0.0 {', '.join(f'{x:.2f}' for x in slopes['gnp_0.0'])} (SD {sd(slopes['gnp_0.0']):.2f}) %Gmm/decade. "
             f"Binder effect per filling (gnp_6.0 - gnp_0.0): phi_coarse {', '.join(f'{x:+.4f}' for x in diffs)}, "
             f"mean {sum(diffs) / n:+.4f} +- {sd(diffs) / n ** 0.5:.4f} (standard error); slope "
             f"{', '.join(f'{x:+.2f}' for x in sdiffs)}, mean {sum(sdiffs) / n:+.2f} +- {sd(sdiffs) / n ** 0.5:.2f} %Gmm/decade.\n")
# The binder effect on one filling: gnp_6.0 compacting the specimen gnp_0.0 filled (same
# seed), against gnp_0.0's own curve of that seed (the filling preset of that seed).
by_seed = {prov(f, "gnp_0.0")["seed"]: f for f in fillings}
pairs = []
for p in COMMON:
    pv = prov(p, "gnp_6.0")
    if pv["model_version"] != model:
        stale.append(f"{p} (model version {pv['model_version']})")
        continue
    if pv["seed"] not in by_seed:
        raise SystemExit(f"{p}: no gnp_0.0 run of seed {pv['seed']} among {', '.join(fillings)}")
    f = by_seed[pv["seed"]]
    r0, r6 = rows(f, "gnp_0.0"), rows(p, "gnp_6.0")
    pairs.append({
        "preset": p, "seed": pv["seed"], "paired_with": f,
        "d_phi": r6[-1]["phi_coarse"] - r0[-1]["phi_coarse"],
        "d_slope": float(summary(p, "gnp_6.0")["gmm_slope_percent_per_decade"])
        - float(summary(f, "gnp_0.0")["gmm_slope_percent_per_decade"]),
        # At the first gyration: what the binder changed during the ramp and one gyration.
        "d_phi_1": r6[0]["phi_coarse"] - r0[0]["phi_coarse"],
    })
if len(pairs) > 1:
    def msd(v):
        m = sum(v) / len(v)
        return m, (sum((x - m) ** 2 for x in v) / (len(v) - 1)) ** 0.5 / len(v) ** 0.5
    L.append("Binder effect on a common filling (gnp_6.0 compacting the specimen gnp_0.0 filled, "
             "`levers.filling_binder`, minus gnp_0.0's own curve of the same seed):\n")
    L.append("| preset | seed | paired with | d phi_coarse, gyration 1 | d final phi_coarse | d slope %Gmm/decade |")
    L.append("|---|---|---|---|---|---|")
    for q in pairs:
        L.append(f"| {q['preset']} | {q['seed']} | {q['paired_with']} | {q['d_phi_1']:+.5f} | "
                 f"{q['d_phi']:+.5f} | {q['d_slope']:+.3f} |")
    (m1, e1), (mp, ep), (ms, es) = (msd([q[k] for q in pairs]) for k in ("d_phi_1", "d_phi", "d_slope"))
    L.append(f"| mean +- standard error ({len(pairs)}) | | | {m1:+.5f} +- {e1:.5f} | "
             f"{mp:+.5f} +- {ep:.5f} | {ms:+.3f} +- {es:.3f} |")
    L.append("")
if stale:
    L.append("Not compared, run under an older model version than base's (rerun them with "
             "`PRESETS=... make validate-coarse`): " + ", ".join(stale) + ".\n")
L.append(f"Binder effect (base, gnp_6.0 at 0.33 Pa s minus gnp_0.0 at 0.24 Pa s): final phi_coarse "
         f"{binder['d_final_phi_coarse']:+.4f}, final %Gmm {binder['d_final_gmm_percent']:+.2f}; gnp_6.0 slope "
         f"{binder['gmm_slope_percent_per_decade']:.2f} ({binder['gmm_slope_stderr']:.2f}) %Gmm/decade; "
         f"lub/contact {binder['mean_lubrication_to_contact_force']:.2e}.")
L.append("")
L.append("Read: a lever whose |diff| is below the binder effect cannot mask it; one above it "
         "would; a diff within the filling-to-filling SD is not resolved by one run. The %Gmm column follows the issue's definition (FAM void-free, counted "
         "with the coarse volume); above 100 it says the sphere skeleton is denser than the "
         "mix's FAM volume allows (README, compactor: %Gmm).")
with open(os.path.join(out, "report.md.part"), "w") as f:
    f.write("\n".join(L) + "\n")
os.replace(os.path.join(out, "report.md.part"), os.path.join(out, "report.md"))
print("\n".join(L))
