#!/usr/bin/env python3
"""Two dem binaries side by side on the bench bed, interleaved: throughput per thread count and tiling.

The machines here are shared and noisy, so the rounds alternate the binaries, the thread
counts and the scenes, and the summary reports medians and per-round ratios. Every run's
state checksum is recorded: two binaries that claim the same physics must print the same ones.

    python3 scripts/ab_threads.py --base /tmp/dem_base --new target/release/dem \
        --rounds 8 --out results/bench/host-2026-12-18/threads_ab
    python3 scripts/ab_threads.py --base /tmp/dem_base --new target/release/dem \
        --threads 1 --tiles 1,2,3,4,6 --contention-rounds 0 --rounds 4 --out DIR
writes `runs.csv`, `summary.md` and `provenance.json` in --out, and `contention.csv`: the
new binary on 1 thread alone against two copies run at once (--contention-rounds). With
--tiles the summary also has the scaling: each binary's time per particle-step against
its own at the first tiling.
"""
import argparse
import datetime
import json
import os
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
# One command line, hashing, atomic write and provenance with bench.py.
from bench import (  # noqa: E402
    BENCH_DIR, code_version, cpu_model, dem_command, sha256, write_atomic, write_rows)

BED = "reference_20000.txt"
WARMUP = 50
# (label, tiles, steps): about 3.5 s each on one thread here.
SCENES = [("20000", 1, 800), ("180000", 3, 90)]


def scenes_of(tiles):
    """The bed tiled t x t for each t, with steps for about the same wall time each."""
    return [(str(20000 * t * t), t, max(40, 800 // (t * t))) for t in tiles]


def command(binary, threads, tiles, steps):
    return dem_command(BED, tiles, threads, steps, WARMUP, dem=binary)


def run(binary, threads, tiles, steps):
    out = subprocess.run(command(binary, threads, tiles, steps), check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)


def contention(binary, rounds, out, scenes):
    """Each scene on 1 thread alone, then two copies at once: how much two cores slow each
    other down through what they share (L3, memory), which caps any 2-thread speed-up at
    2 / (that slowdown) before our code's own losses."""
    rows = []
    for r in range(1, rounds + 1):
        for particles, tiles, steps in scenes:
            alone = run(binary, 1, tiles, steps)["wall_s"]
            cmd = command(binary, 1, tiles, steps)
            procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) for _ in range(2)]
            together = [json.loads(p.communicate()[0])["wall_s"] for p in procs]
            rows.append({"round": r, "particles": particles, "alone_s": alone,
                         "together_a_s": together[0], "together_b_s": together[1]})
            print(f"contention round {r} N={particles}: alone {alone:.3f} s, together "
                  f"{together[0]:.3f} s and {together[1]:.3f} s", flush=True)
    write_rows(os.path.join(out, "contention.csv"), rows)
    md = ["| particles | median slowdown of a 1-thread run beside another | cap on 2 threads |",
          "|---|---|---|"]
    for particles, _, _ in scenes:
        slow = statistics.median(
            (x["together_a_s"] + x["together_b_s"]) / 2 / x["alone_s"]
            for x in rows if x["particles"] == particles)
        md.append(f"| {particles} | {slow:.3f}x | {2 / slow:.2f}x |")
    return md


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="the dem binary before the change")
    ap.add_argument("--new", required=True, help="the dem binary after the change")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--out", required=True)
    ap.add_argument("--contention-rounds", type=int, default=3,
                    help="rounds of the new binary alone against two copies at once (0: none)")
    ap.add_argument("--threads", default="1,2",
                    help="thread counts, comma-separated (default 1,2)")
    ap.add_argument("--tiles", default=None,
                    help="tilings of the bed, comma-separated (default: 20,000 and 180,000)")
    a = ap.parse_args()
    if a.rounds < 1:
        raise SystemExit("error: --rounds must be >= 1")
    try:
        thread_counts = [int(x) for x in a.threads.split(",")]
        tilings = None if a.tiles is None else [int(x) for x in a.tiles.split(",")]
    except ValueError:
        raise SystemExit("error: --threads and --tiles take comma-separated integers >= 1")
    if min(thread_counts) < 1 or (tilings is not None and min(tilings) < 1):
        raise SystemExit("error: --threads and --tiles take comma-separated integers >= 1")
    scenes = SCENES if tilings is None else scenes_of(tilings)
    if a.contention_rounds < 0:
        raise SystemExit("error: --contention-rounds must be >= 0")
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for r in range(1, a.rounds + 1):
        for label, binary in [("base", a.base), ("new", a.new)]:
            for threads in thread_counts:
                for particles, tiles, steps in scenes:
                    d = run(binary, threads, tiles, steps)
                    rows.append({"round": r, "binary": label, "particles": particles,
                                 "threads": threads, "steps": steps, "wall_s": d["wall_s"],
                                 "state_checksum": d["state_checksum"]})
                    print(f"round {r} {label} N={particles} threads={threads} "
                          f"{d['wall_s']:.3f} s", flush=True)
    write_rows(os.path.join(a.out, "runs.csv"), rows)

    def walls(label, particles, threads):
        return [x["wall_s"] for x in rows if (x["binary"], x["particles"], x["threads"])
                == (label, particles, threads)]

    def per_step_ns(label, particles, threads):
        steps = next(x["steps"] for x in rows if x["particles"] == particles)
        return 1e9 * statistics.median(walls(label, particles, threads)) / (
            steps * int(particles))

    md = ["| binary | particles | threads | median ns per particle-step | new / base speed | "
          "against the first scene |", "|---|---|---|---|---|---|"]
    for threads in thread_counts:
        for label in ("base", "new"):
            first = per_step_ns(label, scenes[0][0], threads)
            for particles, _, _ in scenes:
                ns = per_step_ns(label, particles, threads)
                speed = per_step_ns("base", particles, threads) / ns
                md.append(f"| {label} | {particles} | {threads} | {ns:.1f} | "
                          f"{speed:.3f}x | {ns / first:.2f} |")
    if 1 in thread_counts and 2 in thread_counts:
        md += ["", "| binary | particles | median 1 thread (s) | median 2 threads (s) | "
               "2-thread speed-up (medians) | per round |", "|---|---|---|---|---|---|"]
        for label in ("base", "new"):
            for particles, _, _ in scenes:
                one, two = walls(label, particles, 1), walls(label, particles, 2)
                per = ", ".join(f"{x / y:.2f}" for x, y in zip(one, two))
                md.append(f"| {label} | {particles} | {statistics.median(one):.3f} | "
                          f"{statistics.median(two):.3f} | "
                          f"**{statistics.median(one) / statistics.median(two):.2f}x** | {per} |")
    sums = {(x["particles"], x["binary"]): set() for x in rows}
    for x in rows:
        sums[(x["particles"], x["binary"])].add(x["state_checksum"])
    same = all(sums[(p, "base")] == sums[(p, "new")] and len(sums[(p, "new")]) == 1
               for p, _, _ in scenes)
    md.append("")
    md.append(f"State checksums: {'one per scene, equal for both binaries and thread counts' if same else 'DIFFER'}.")
    if a.contention_rounds > 0:
        md += [""] + contention(a.new, a.contention_rounds, a.out, scenes)
    write_atomic(os.path.join(a.out, "summary.md"), "\n".join(md) + "\n")
    prov = {"script": "scripts/ab_threads.py", "code_version": code_version(),
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            "base_sha256": sha256(a.base), "new_sha256": sha256(a.new), "rounds": a.rounds,
            "contention_rounds": a.contention_rounds,
            "threads": thread_counts, "scenes": scenes, "bed_sha256": sha256(os.path.join(BENCH_DIR, BED)),
            "cpu": cpu_model("unknown")}
    write_atomic(os.path.join(a.out, "provenance.json"), json.dumps(prov, indent=2) + "\n")
    print("\n".join(md))
    if not same:
        raise SystemExit("error: the two binaries' state checksums differ")


if __name__ == "__main__":
    main()
