#!/usr/bin/env python3
"""`make bench`: dem's throughput on the reference scene (bench/README.md), side by side with
LIGGGHTS 3.8 when it is installed, and the issue-8 matrix (lubrication, friction, threads,
size scaling, memory, neighbour rebuilds). Writes results/bench/ (CSV, PNG, provenance).

Every comparison is a ratio of runs made in this one script, interleaved round by round, so
the load of a shared machine hits both sides alike. Usage:

    scripts/bench.py [--repeats 3] [--peer-steps 2000] [--quick] [--out DIR] [--no-polydisperse]

`--quick` runs a two-variant smoke test (seconds) instead of the matrix.
"""
import argparse
import csv
import datetime
import hashlib
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(HERE, "results", "bench")
# The reference beds, made by `make bench-beds` (`dem make-bed`, seeded: bench/README.md).
BENCH_DIR = os.environ.get("BENCH_DIR", os.path.join(HERE, "target", "bench-beds"))
PEER_DECK = os.path.join(HERE, "bench", "in.liggghts")
DEM = os.environ.get("DEM_BIN", os.path.join(HERE, "target", "release", "dem"))
WARMUP = 100
# The peer deck's warm-up (rebuilds the contact history), used for both codes side by side.
PEER_WARMUP = 300
# Particle-steps per timed run: ~4 s at 8 M particle-steps/s.
BUDGET = 3.2e7

# (name, bed file, tiles, threads, extra flags, cost factor per particle-step)
MATRIX = [
    ("dry", "reference_20000.txt", 1, 1, [], 1.0),
    ("lubricated", "reference_20000.txt", 1, 1, ["--lubrication-pa-s", "0.25"], 5.0),
    ("frictionless", "reference_20000.txt", 1, 1, ["--friction", "0"], 1.0),
    ("dry", "reference_20000.txt", 1, 2, [], 1.0),
    ("dry", "reference_5000.txt", 1, 1, [], 1.0),
    ("dry", "reference_20000.txt", 2, 1, [], 1.0),
    ("dry", "reference_20000.txt", 3, 1, [], 1.0),
    ("dry", "reference_20000.txt", 3, 2, [], 1.0),
    ("dry", "reference_20000.txt", 4, 1, [], 1.0),
    ("dry", "reference_20000.txt", 6, 1, [], 1.0),
]
QUICK = MATRIX[:2]
SHEAR_CELL = os.environ.get("SHEAR_CELL_BIN", os.path.join(HERE, "target", "release", "shear-cell"))
SHEARED_CONFIG = os.path.join(HERE, "scripts", "bench_sheared.toml")
PIPELINE = os.path.join(HERE, "pipeline.toml")
# Settled beds are made once per code version and arguments (about 7 + 3 minutes here).
BED_CACHE = os.path.join(HERE, "target", "bench-beds")
BED_COUNT, BED_SIDE_M, BED_YOUNG_SCALE = 20000, 0.15, 1e-3


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_atomic(path, text):
    tmp = path + ".part"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def write_rows(path, rows):
    """A list of dicts as CSV (columns in the first row's key order), atomically."""
    fields = list(rows[0])
    lines = [",".join(fields)] + [",".join(str(x[k]) for k in fields) for x in rows]
    write_atomic(path, "\n".join(lines) + "\n")


def write_csv_atomic(name, rows):
    """results/bench/NAME from a list of dicts (columns in the first row's key order)."""
    path = os.path.join(OUT, name)
    with open(path + ".part", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    os.replace(path + ".part", path)


def dem_command(bed, tiles, threads, steps, warmup=WARMUP, dem=DEM):
    """`dem bench` on BED (in BENCH_DIR) tiled TILES x TILES: the one command every timing
    script here runs (scripts/ab_threads.py too)."""
    return [dem, "--threads", str(threads), "bench", "--from", os.path.join(BENCH_DIR, bed),
            "--steps", str(steps), "--warmup", str(warmup), "--replicate", f"{tiles},{tiles}"]


def run_dem(bed, tiles, threads, flags, steps, warmup=WARMUP):
    cmd = dem_command(bed, tiles, threads, steps, warmup)
    out = subprocess.run(cmd + flags, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def code_version():
    """`git describe --always --dirty` of this checkout."""
    return subprocess.run(["git", "-C", HERE, "describe", "--always", "--dirty"],
                          capture_output=True, text=True).stdout.strip()


def cpu_model(default):
    """The CPU's model name from /proc/cpuinfo, or DEFAULT."""
    return next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo")
                 if l.startswith("model name")), default)


def bed_header(bed):
    """The `# young_scale` and `# dt_radius_m` a `dem make-bed` file records."""
    got = {}
    with open(os.path.join(BENCH_DIR, bed)) as f:
        for line in f:
            if not line.startswith("#"):
                break
            w = line[1:].split()
            if len(w) == 2 and w[0] in ("young_scale", "dt_radius_m"):
                got[w[0]] = float(w[1])
    return got["young_scale"], got["dt_radius_m"]


def run_liggghts(steps, bed="reference_20000.txt"):
    """The peer deck on BED's LAMMPS data file, at the modulus and time step `dem bench`
    uses for it (granite's E times the bed's young_scale; 0.2 Rayleigh steps of its
    dt_radius_m)."""
    young_scale, dt_radius = bed_header(bed)
    data = os.path.join(BENCH_DIR, bed.replace(".txt", ".lig.data"))
    log = tempfile.NamedTemporaryFile(suffix=".log", delete=False).name
    subprocess.run(["liggghts", "-var", "bed", data, "-var", "E", repr(29.0e9 * young_scale),
                    "-var", "Rmin", repr(dt_radius), "-var", "steps", str(steps), "-var",
                    "warm", str(PEER_WARMUP), "-in", PEER_DECK, "-log", log, "-screen", "none"],
                   cwd=HERE, check=True)
    text = open(log).read()
    os.unlink(log)
    loop = [l for l in text.splitlines() if l.startswith("Loop time of")][-1]
    seconds = float(loop.split()[3])
    thermo = [l.split() for l in text.splitlines() if l.strip() and l.split()[0].isdigit()]
    contacts = float(thermo[-1][4])
    return seconds, contacts


def peer(repeats, steps):
    """LIGGGHTS and dem (identical physics: the deck's law, damping, friction, dt, skin)."""
    rows = []
    have = shutil.which("liggghts") is not None
    def row(r, code, particles, wall_s, contacts):
        return {"run": r, "code": code, "particles": particles, "steps": steps, "threads": 1,
                "wall_s": wall_s, "particle_steps_per_s": particles * steps / wall_s,
                "contacts_per_particle": contacts}

    for r in range(1, repeats + 1):
        if have:
            rows.append(row(r, "liggghts", 20000, *run_liggghts(steps)))
        d = run_dem("reference_20000.txt", 1, 1, [], steps, warmup=PEER_WARMUP)
        rows.append(row(r, "dem", d["particles"], d["wall_s"], d["contacts_per_particle"]))
        print(f"peer round {r}: " + ", ".join(
            f"{x['code']} {x['particle_steps_per_s'] / 1e6:.2f} M" for x in rows[-2:]), flush=True)
    write_csv_atomic("side_by_side.csv", rows)
    by = {}
    for x in rows:
        by.setdefault(x["code"], []).append(x["particle_steps_per_s"])
    summary = {code: statistics.median(v) for code, v in by.items()}
    if have:
        ratios = [d / l for d, l in zip(by["dem"], by["liggghts"])]
        summary["ratio_per_round"] = ratios
        summary["ratio_median"] = statistics.median(ratios)
    return summary, have


def matrix(variants, repeats):
    rows = []
    for r in range(1, repeats + 1):
        for name, bed, tiles, threads, flags, cost in variants:
            n_est = (20000 if "20000" in bed else 5000) * tiles * tiles
            steps = max(100, int(BUDGET / cost / n_est))
            d = run_dem(bed, tiles, threads, flags, steps)
            n = d["particles"]
            rows.append({
                "round": r, "variant": name, "particles": n, "tiles": tiles, "threads": threads,
                "steps": steps, "wall_s": d["wall_s"],
                "particle_steps_per_s": d["particle_steps_per_s"],
                "ns_per_particle_step": 1e9 / d["particle_steps_per_s"],
                "peak_rss_bytes": d["peak_rss_bytes"],
                "rss_bytes_per_particle": d["peak_rss_bytes"] / n,
                "neighbour_pairs": d["neighbour_pairs"],
                "contacts_per_particle": d["contacts_per_particle"],
                "rebuilds_per_1000_steps": 1000.0 * d["neighbour_rebuilds"] / steps,
                "state_checksum": d["state_checksum"],
            })
            print(f"round {r}: {name:12s} N={n:7d} threads={threads} "
                  f"{d['particle_steps_per_s'] / 1e6:6.2f} M particle-steps/s, "
                  f"{rows[-1]['rss_bytes_per_particle']:.0f} B/particle", flush=True)
    write_csv_atomic("matrix.csv", rows)
    return rows


def sheared(repeats):
    """The shear-cell scene (2,000 free spheres between walls of glued spheres), dry, at
    I = 1e-2: particles cross cells and the list is rebuilt. Cost per free particle-step of
    the whole run (packing, compression, shear, measurement), one thread."""
    rows = []
    for r in range(1, repeats + 1):
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([SHEAR_CELL, "--threads", "1", "run", "--config", SHEARED_CONFIG,
                            "--point", "dry_i1em2", "--out", out, "--quiet"], check=True)
            row = json.load(open(os.path.join(out, "points", "dry_i1em2", "row.json")))
        ps = row["particles"] * row["steps"] / row["wall_s"]
        rows.append({"round": r, "particles": row["particles"], "steps": row["steps"],
                     "wall_s": row["wall_s"], "particle_steps_per_s": ps,
                     "ns_per_particle_step": 1e9 / ps,
                     "inertial_number": row["inertial_number"]})
        print(f"sheared round {r}: {ps / 1e6:.2f} M particle-steps/s "
              f"(I = {row['inertial_number']:.3g})", flush=True)
    write_csv_atomic("sheared.csv", rows)
    return statistics.median(r["ns_per_particle_step"] for r in rows)


def coarse_gradation():
    """The compactor's coarse spheres from pipeline.toml's [coarse.mix]: the sieve classes
    above coarse_min_m, diameters uniform within a class (as crates/compactor/src/mix.rs
    draws them), number fraction = mass fraction / E[d^3]."""
    import tomllib
    mix = tomllib.load(open(PIPELINE, "rb"))["coarse"]["mix"]
    sieves, passing = mix["sieves_m"], mix["passing_percent"]
    classes, weights = [], []
    for k in range(len(sieves) - 1):
        hi, lo = sieves[k], sieves[k + 1]
        if lo < mix["coarse_min_m"] - 1e-12:
            break
        mean_d3 = (hi ** 4 - lo ** 4) / (4 * (hi - lo))
        classes.append([lo, hi])
        weights.append((passing[k] - passing[k + 1]) / mean_d3)
    frac = [w / sum(weights) for w in weights]
    mean_d = sum(f * (a + b) / 2 for f, (a, b) in zip(frac, classes))
    return {"distribution": "classes", "diameters_m": classes, "number_fraction": frac}, mean_d


def make_bed(name, sizes):
    """`dem make-bed` into the cache unless a bed of the same arguments and code exists."""
    version = subprocess.run([DEM, "--version"], capture_output=True, text=True).stdout.strip()
    args = ["--sizes-json", json.dumps(sizes), "--count", str(BED_COUNT), "--side-m",
            str(BED_SIDE_M), "--young-scale", str(BED_YOUNG_SCALE), "--seed", "1"]
    key = hashlib.sha256(json.dumps([version] + args).encode()).hexdigest()[:16]
    path = os.path.join(BED_CACHE, f"{name}_{key}.txt")
    if not os.path.exists(path):
        os.makedirs(BED_CACHE, exist_ok=True)
        print(f"settling the {name} bed (once; cached as {path})", flush=True)
        subprocess.run([DEM, "make-bed"] + args + ["--out", path], check=True)
    return path


def polydisperse(repeats):
    """Issue 8's size-ratio target: a bed of the compactor gradation against a monodisperse
    bed of its number-mean diameter, both poured and settled the same way (same count, box,
    modulus, seed), benched alternately. Cost per contact (sphere-sphere + wall) and the
    cost of a forced neighbour rebuild per particle. The beds still creep (spheres roll
    down their cages; nothing resists rolling), so the timed steps include rebuilds, as
    rows' rebuilds_per_1000_steps say: the search is part of what is measured."""
    sizes, mean_d = coarse_gradation()
    beds = {"polydisperse": make_bed("polydisperse", sizes),
            "monodisperse": make_bed("monodisperse", {"distribution": "uniform",
                                                      "min_m": mean_d, "max_m": mean_d})}
    rows = []
    for r in range(1, repeats + 1):
        for name, bed in beds.items():
            d = run_dem(bed, 1, 1, ["--rebuilds", "3"], 2000, warmup=PEER_WARMUP)
            rows.append({
                "round": r, "variant": name, "particles": d["particles"],
                "size_ratio": d["size_ratio"], "steps": d["steps"], "wall_s": d["wall_s"],
                "ns_per_particle_step": 1e9 / d["particle_steps_per_s"],
                "contacts_per_particle": d["contacts_per_particle"],
                "wall_contacts": d["wall_contacts"],
                "ns_per_contact": d["ns_per_contact"],
                "neighbour_pairs": d["neighbour_pairs"],
                "rebuilds_per_1000_steps": 1000.0 * d["neighbour_rebuilds"] / d["steps"],
                "rebuild_ns_per_particle": 1e9 * d["rebuild_s"] / d["particles"],
                "bed_sha256": sha256(bed),
            })
            print(f"polydisperse round {r}: {name:12s} size ratio {d['size_ratio']:.2f}, "
                  f"{d['ns_per_contact']:.1f} ns per contact, "
                  f"{rows[-1]['rebuilds_per_1000_steps']:.1f} rebuilds/1000", flush=True)
    write_csv_atomic("polydisperse.csv", rows)
    return rows


def poly_summary(rows):
    m = lambda v, k: statistics.median(x[k] for x in rows if x["variant"] == v)
    return {
        "polydisperse_over_monodisperse_cost_per_contact":
            m("polydisperse", "ns_per_contact") / m("monodisperse", "ns_per_contact"),
        "polydisperse_over_monodisperse_rebuild_cost":
            m("polydisperse", "rebuild_ns_per_particle") / m("monodisperse",
                                                             "rebuild_ns_per_particle"),
        "polydisperse_size_ratio": m("polydisperse", "size_ratio"),
        "polydisperse_rebuilds_per_1000_steps": m("polydisperse", "rebuilds_per_1000_steps"),
        "monodisperse_rebuilds_per_1000_steps": m("monodisperse", "rebuilds_per_1000_steps"),
    }


def med(rows, **key):
    v = [r["ns_per_particle_step"] for r in rows if all(r[k] == x for k, x in key.items())]
    return statistics.median(v) if v else None


def summarise(rows):
    """The issue-8 figures of merit, each a ratio of medians measured in this run."""
    out = {}
    dry = med(rows, variant="dry", particles=20000, threads=1)
    lub = med(rows, variant="lubricated", threads=1)
    fric0 = med(rows, variant="frictionless", threads=1)
    if lub:
        out["lubricated_over_dry_cost"] = lub / dry
    if fric0:
        out["frictionless_over_dry_cost"] = fric0 / dry
    for n in sorted({r["particles"] for r in rows if r["threads"] == 2}):
        one, two = med(rows, variant="dry", particles=n, threads=1), med(
            rows, variant="dry", particles=n, threads=2)
        sums = {r["state_checksum"] for r in rows if r["variant"] == "dry" and r["particles"] == n}
        out[f"two_thread_speedup_{n}"] = one / two
        out[f"two_thread_bit_identical_{n}"] = len(sums) == 1
    scale = {}
    for n in sorted({r["particles"] for r in rows if r["variant"] == "dry" and r["threads"] == 1}):
        scale[n] = med(rows, variant="dry", particles=n, threads=1) / dry
    out["ns_per_particle_step_over_20000"] = scale
    out["max_rss_bytes_per_particle"] = max(
        r["rss_bytes_per_particle"] for r in rows if r["particles"] >= 80000) if any(
        r["particles"] >= 80000 for r in rows) else None
    out["static_bed_rebuilds_per_1000_steps"] = max(r["rebuilds_per_1000_steps"] for r in rows
                                                    if r["variant"] == "dry")
    return out


def plot(rows, summary, peer_summary, footer, poly_rows):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed (python3 -m pip install matplotlib): no PNG")
        return False
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.2))
    for threads, marker in [(1, "o"), (2, "s")]:
        pts = sorted({r["particles"] for r in rows if r["variant"] == "dry"
                      and r["threads"] == threads})
        ys = [med(rows, variant="dry", particles=n, threads=threads) for n in pts]
        a.plot(pts, ys, marker=marker, label=f"dem dry, {threads} thread(s)")
    dry = med(rows, variant="dry", particles=20000, threads=1)
    a.axhspan(0.75 * dry, 1.25 * dry, color="0.9", label="+-25 % of 20,000")
    if "liggghts" in peer_summary:
        a.axhline(1e9 / peer_summary["liggghts"], color="C3", ls="--",
                  label="LIGGGHTS 3.8, 1 rank, 20,000")
    a.set_xscale("log")
    a.set_xlabel("particles")
    a.set_ylabel("wall ns per particle-step")
    a.set_title("Size scaling (reference bed tiled)")
    a.legend(fontsize=8)
    names = ["dry", "frictionless", "lubricated"]
    vals = [1.0, summary.get("frictionless_over_dry_cost"), summary.get("lubricated_over_dry_cost")]
    b.bar(names, [v or 0 for v in vals], color=["C0", "C2", "C1"])
    b.axhline(1.5, color="C3", ls="--", label="issue 8: lubricated <= 1.5x dry")
    b.set_ylabel("cost per particle-step / dry")
    b.set_title("Scene-dependent work, 20,000 spheres, 1 thread")
    b.legend(fontsize=8)
    if poly_rows:
        ps = poly_summary(poly_rows)
        c.bar(["per contact\n(timed steps)", "per particle\n(one rebuild)"],
              [ps["polydisperse_over_monodisperse_cost_per_contact"],
               ps["polydisperse_over_monodisperse_rebuild_cost"]], color=["C0", "C4"])
        c.axhline(1.0, color="0.5", lw=0.8)
        c.axhline(1.5, color="C3", ls="--", label="issue 8: <= 1.5x")
        c.set_ylabel("compactor gradation / monodisperse")
        c.set_title(f"Size ratio {ps['polydisperse_size_ratio']:.1f}, 20,000 spheres, 1 thread")
        c.legend(fontsize=8)
    fig.text(0.01, 0.005, footer, fontsize=6, color="0.4")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    tmp = os.path.join(OUT, "bench.part.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, os.path.join(OUT, "bench.png"))
    return True


def main():
    global OUT
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--peer-steps", type=int, default=2000)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=OUT,
                    help="output folder (default results/bench; another host's run goes beside it)")
    ap.add_argument("--no-polydisperse", action="store_true",
                    help="skip the polydisperse study (it settles two beds first: ~7-17 min)")
    args = ap.parse_args()
    OUT = os.path.abspath(args.out)
    if args.repeats < 1 or args.peer_steps < 1:
        sys.exit("--repeats and --peer-steps must be >= 1")
    for exe in (DEM, SHEAR_CELL):
        if not os.access(exe, os.X_OK):
            sys.exit(f"{exe} not built: run `cargo build --release --workspace`")
    os.makedirs(OUT, exist_ok=True)
    # Before this run rewrites results/bench/ (which would mark the tree dirty).
    git = code_version()
    peer_summary, have = peer(1 if args.quick else args.repeats, args.peer_steps)
    rows = matrix(QUICK if args.quick else MATRIX, 1 if args.quick else max(2, args.repeats - 1))
    summary = summarise(rows)
    if not args.quick:
        ns = sheared(2)
        summary["sheared_ns_per_particle_step"] = ns
        summary["sheared_over_static_cost"] = ns / med(rows, variant="dry", particles=20000,
                                                       threads=1)
    if not args.quick and not args.no_polydisperse:
        poly_rows = polydisperse(2)
        summary.update(poly_summary(poly_rows))
    else:
        poly_rows = []
    cpu = cpu_model(platform.processor())
    prov = {
        "command": " ".join(["scripts/bench.py"] + sys.argv[1:]),
        "code_version": git,
        "dem_binary_sha256": sha256(DEM),
        "bed_files_sha256": {b: sha256(os.path.join(BENCH_DIR, b))
                             for b in ("reference_20000.txt", "reference_5000.txt")},
        "sheared_config_sha256": sha256(SHEARED_CONFIG),
        "pipeline_toml_sha256": sha256(PIPELINE),
        "settled_beds": {"count": BED_COUNT, "side_m": BED_SIDE_M,
                         "young_scale": BED_YOUNG_SCALE, "seed": 1, "made_by": "dem make-bed"},
        "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "peer_installed": have,
        "warmup_steps": WARMUP,
        "peer": peer_summary,
        "summary": summary,
    }
    footer = (f"dem {git}, {prov['date_utc']}, {cpu}; scripts/bench.py "
              f"({os.path.relpath(OUT, HERE)}/)")
    prov["png"] = plot(rows, summary, peer_summary, footer, poly_rows)
    write_atomic(os.path.join(OUT, "provenance.json"), json.dumps(prov, indent=2) + "\n")
    print(json.dumps({"peer": peer_summary, "summary": summary}, indent=2))


if __name__ == "__main__":
    main()
