#!/usr/bin/env python3
"""Crash safety (issue 9): SIGKILL a job at random moments, rerun it to the end, and compare
its outputs with an uninterrupted run's, byte for byte after taking out what measures the
machine rather than the model (wall-clock columns and keys).

Jobs, each on the tiny preset of crates/compactor/tests/data/tiny_pipeline.toml:
  shear-cell   the sweep (`shear-cell run`; a point checkpoints every 300 s of wall time, so
               here a killed point restarts and a finished one is kept)
  compactor    one binder's compaction (`compactor run --binder low`, paper closure)
  pipeline     `make pipeline` (sweep -> fit -> compactor per binder -> report)

  python3 scripts/stress_kill.py [--kills 20] [--seed 1] [--jobs shear-cell,compactor,pipeline]
      [--bin target/release] [--out results/stress]

Writes OUT/kill.csv (one row per job: kills, reference and campaign wall time, files
compared, mismatches) and OUT/kill.md; exits 1 if any output differs or a rerun fails.
Standard library only.

Status: written in the stop that started issue 9 and not yet run (no results/stress/kill.*
exist); the next stop runs it, fixes what it finds and wires it into `make stress`.
"""
import argparse
import csv
import hashlib
import io
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TINY = REPO / "crates/compactor/tests/data/tiny_pipeline.toml"
PAPER = REPO / "reference/paper-table2.toml"

# Files that are not results: checkpoints, locks, partial writes, progress logs.
SKIP_SUFFIXES = (".bin", ".lock", ".part", ".tmp", ".log")
# Columns and keys that measure the machine (wall time, dates, the host), not the model.
MACHINE_KEYS = ("wall_s", "wall_time", "_utc", "created", "host", "elapsed")


def is_machine_key(name):
    n = name.lower()
    return any(k in n for k in MACHINE_KEYS)


def normalise(path):
    """Bytes of `path` with machine-dependent fields taken out."""
    data = path.read_bytes()
    if path.suffix == ".csv":
        text = data.decode()
        lines = text.splitlines(keepends=True)
        # Leading comment lines (provenance) may carry dates: drop machine lines there.
        head = [l for l in lines if l.startswith("#") and not is_machine_key(l.split("=")[0])]
        body = [l for l in lines if not l.startswith("#")]
        rows = list(csv.reader(io.StringIO("".join(body))))
        if not rows:
            return "".join(head).encode()
        keep = [i for i, h in enumerate(rows[0]) if not is_machine_key(h)]
        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        for r in rows:
            w.writerow([r[i] for i in keep if i < len(r)])
        return ("".join(head) + out.getvalue()).encode()
    if path.suffix == ".json":
        def strip(v):
            if isinstance(v, dict):
                return {k: strip(x) for k, x in v.items() if not is_machine_key(k)}
            if isinstance(v, list):
                return [strip(x) for x in v]
            return v
        return json.dumps(strip(json.loads(data)), sort_keys=True).encode()
    if path.suffix in (".toml", ".md", ".txt"):
        lines = data.decode().splitlines(keepends=True)
        return "".join(l for l in lines if not is_machine_key(l)).encode()
    return data


def tree(root):
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file() and not p.name.endswith(SKIP_SUFFIXES) and ".pipeline.lock" not in p.name:
            out[p.relative_to(root).as_posix()] = hashlib.sha256(normalise(p)).hexdigest()
    return out


def commands(job, bin_dir, out):
    b = Path(bin_dir)
    if job == "shear-cell":
        return [str(b / "shear-cell"), "--threads", "1", "run", "--config", str(TINY), "--preset", "tiny",
                "--out", str(out), "--quiet"]
    if job == "compactor":
        return [str(b / "compactor"), "--threads", "1", "run", "--config", str(TINY), "--preset", "tiny",
                "--closure", str(PAPER), "--binder", "low", "--out", str(out), "--quiet"]
    if job == "pipeline":
        return ["make", "--no-print-directory", "-C", str(REPO), "pipeline", f"CONFIG={TINY}", "PRESET=tiny",
                f"RESULTS={out}", f"BIN={Path(bin_dir).resolve()}", "BUILD=", "JOBS=2"]
    raise SystemExit(f"unknown job {job}")


def run_to_end(cmd):
    t0 = time.time()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout[-3000:]}")
    return time.time() - t0


def campaign(cmd, kills, rng, t_ref):
    """Kill `cmd` (its whole process group) `kills` times at random moments, then let it finish."""
    t0 = time.time()
    done = 0
    while done < kills:
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        # A moment within the reference duration: early kills hit set-up and writes,
        # late ones the last points; the rerun only has what is left.
        wait = rng.uniform(0.02, 1.0) * t_ref
        try:
            p.wait(timeout=wait)
            # Finished before the kill: start again (it must find everything done).
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
        done += 1
    run_to_end(cmd)
    return time.time() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", default="shear-cell,compactor,pipeline")
    ap.add_argument("--bin", default=str(REPO / "target/release"))
    ap.add_argument("--out", default=str(REPO / "results/stress"))
    a = ap.parse_args()
    rng = random.Random(a.seed)
    rows = []
    bad = False
    with tempfile.TemporaryDirectory(prefix="stress_kill_") as tmp:
        for job in a.jobs.split(","):
            ref, kil = Path(tmp) / f"{job}_ref", Path(tmp) / f"{job}_killed"
            t_ref = run_to_end(commands(job, a.bin, ref))
            t_kill = campaign(commands(job, a.bin, kil), a.kills, rng, t_ref)
            r, k = tree(ref), tree(kil)
            differ = sorted(f for f in set(r) | set(k) if r.get(f) != k.get(f))
            rows.append({
                "job": job, "kills": a.kills, "reference_wall_s": f"{t_ref:.1f}",
                "campaign_wall_s": f"{t_kill:.1f}", "files_compared": len(r), "files_differing": len(differ),
                "differing": " ".join(differ),
            })
            print(f"stress_kill: {job}: {a.kills} kills, reference {t_ref:.1f} s, campaign {t_kill:.1f} s, "
                  f"{len(r)} files, {len(differ)} differ {differ[:5]}", flush=True)
            bad |= bool(differ)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0].keys()), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    md = ["# Kill campaign (scripts/stress_kill.py)", "",
          f"`python3 scripts/stress_kill.py --kills {a.kills} --seed {a.seed} --jobs {a.jobs}`", "",
          "| job | kills | reference wall s | campaign wall s | files compared | files differing |",
          "|---|---|---|---|---|---|"]
    md += [f"| {r['job']} | {r['kills']} | {r['reference_wall_s']} | {r['campaign_wall_s']} | "
           f"{r['files_compared']} | {r['files_differing']} {r['differing']} |" for r in rows]
    for name, text in (("kill.csv", buf.getvalue()), ("kill.md", "\n".join(md) + "\n")):
        part = out / (name + ".part")
        part.write_text(text)
        part.replace(out / name)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
