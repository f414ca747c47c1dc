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

What "identical" means: every output file of the killed tree against the reference tree,
byte for byte after taking out what measures the machine: wall-clock columns, keys, lines and
Markdown table columns or sections (`wall_s`, `wall s`, `## Wall times`). A hash (in
provenance, closure files, the report) is compared by the file it points at; a hash over
content holding wall times (a closure's content hash covers its sweep's hash, which covers
wall_s) differs between any two runs, so the pipeline job runs `make audit` on the killed
tree to check that every recorded hash matches its file. PNGs are compared above their
provenance footer (crates/figures), whose text carries such hashes.

Beyond identical outputs it checks that no finished file (of a sweep point whose row.json, written last, exists) is
rewritten by a later invocation, and reports the most work one kill lost: from the newest
file the invocation had written (a checkpoint or a finished result) to the kill.

Writes OUT/kill.csv (one row per job) and OUT/kill.md; exits 1 if any output differs, a
finished file was recomputed, the audit fails or a rerun fails. Standard library only.
`make stress-crash` runs it with 20 kills per job; `make stress` includes it.
"""
import argparse
import contextlib
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stress_common import (SKIP_SUFFIXES, add_common_args, differing, job_command, make_command, run_ok,  # noqa: E402
                           stamp, tree, write_tables)


def finished_files(root):
    """(inode, mtime) of every file of a finished sweep point under root (one whose
    `row.json`, written last, exists): a rerun must leave these alone. A point killed while
    its files were being written is not finished and is rightly recomputed from its last
    checkpoint; the aggregates (sweep.csv, provenance) may be rewritten."""
    out = {}
    for row in root.rglob("points/*/row.json"):
        for p in row.parent.iterdir():
            if p.is_file() and not p.name.endswith(SKIP_SUFFIXES):
                st = p.stat()
                out[p.relative_to(root).as_posix()] = (st.st_ino, st.st_mtime_ns)
    return out


def newest_mtime(root):
    ts = [p.stat().st_mtime for p in root.rglob("*") if p.is_file()] if root.exists() else []
    return max(ts, default=0.0)


def kill_round(cmd, out, rng, t_ref):
    """One round from an empty folder: start `cmd`, SIGKILL it (its whole process group) at
    a moment drawn uniformly over 0.02-1 x the reference duration, start it again, and so
    on until an invocation finishes before its kill. Returns the kills that landed, the
    most work (s) one kill lost (from the newest file the invocation had written, a
    checkpoint or a finished result, to the kill) and the finished files a later
    invocation rewrote (recomputed)."""
    shutil.rmtree(out, ignore_errors=True)
    landed, lost_max, seen = 0, 0.0, {}
    while True:
        start = time.time()
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
        try:
            _, err = p.communicate(timeout=rng.uniform(0.02, 1.0) * t_ref)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.communicate()
            landed += 1
            lost_max = max(lost_max, time.time() - max(start, newest_mtime(out)))
            seen.update({k: v for k, v in finished_files(out).items() if k not in seen})
            continue
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed after {landed} kills ({p.returncode}):\n{err[-3000:]}")
        now = finished_files(out)
        return landed, lost_max, sorted(k for k, v in seen.items() if now.get(k) != v)


def audit(job, work, bin_dir):
    """Hashes are compared by what they point at (normalise); that every recorded hash
    matches its file is the audit's job, run on the killed tree of the pipeline."""
    if job != "pipeline":
        return "-"
    p = subprocess.run(make_command("audit", work, bin_dir), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True)
    if p.returncode != 0:
        print(p.stdout[-3000:], file=sys.stderr)
    return "passed" if p.returncode == 0 else "FAILED"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kills", type=int, default=20, help="kills that land on a running job, per job")
    ap.add_argument("--seed", type=int, default=1)
    add_common_args(ap, "shear-cell,compactor,pipeline")
    ap.add_argument("--keep", help="work in this folder and keep both trees (to inspect a difference)")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    rows = []
    bad = False
    if a.keep:
        shutil.rmtree(a.keep, ignore_errors=True)
        Path(a.keep).mkdir(parents=True)
    with (contextlib.nullcontext(a.keep) if a.keep else tempfile.TemporaryDirectory(prefix="stress_kill_")) as tmp:
        for job in a.jobs.split(","):
            # Every run writes into the same folder (its path is in the outputs: scenes,
            # provenance); the reference is moved aside first.
            work, ref = Path(tmp) / job, Path(tmp) / f"{job}_reference"
            cmd = job_command(job, a.bin, work)
            t_ref = run_ok(cmd)
            work.rename(ref)
            r = tree(ref)
            t0 = time.time()
            rounds, landed, lost, recomputed, differ, audits = 0, 0, 0.0, set(), set(), set()
            # Rounds until `kills` kills have landed; every round's outputs are compared.
            while landed < a.kills:
                n, l, rec = kill_round(cmd, work, rng, t_ref)
                rounds, landed, lost = rounds + 1, landed + n, max(lost, l)
                recomputed |= set(rec)
                differ |= set(differing(r, tree(work)))
                audits.add(audit(job, work, a.bin))
                if differ and a.keep:
                    break
            audit_result = "FAILED" if "FAILED" in audits else audits.pop()
            differ = sorted(differ) + (["(audit failed)"] if audit_result == "FAILED" else [])
            recomputed = sorted(recomputed)
            t_kill = time.time() - t0
            rows.append({
                "job": job, "kills_landed": landed, "rounds": rounds, "reference_wall_s": f"{t_ref:.1f}",
                "campaign_wall_s": f"{t_kill:.1f}", "files_compared": len(r), "files_differing": len(differ),
                "differing": " ".join(differ), "max_lost_s": f"{lost:.1f}",
                "finished_files_recomputed": len(recomputed), "audit": audit_result,
            })
            print(f"stress_kill: {job}: {landed} kills in {rounds} rounds, reference {t_ref:.1f} s, campaign "
                  f"{t_kill:.1f} s, {len(r)} files, {len(differ)} differ {differ[:5]}, at most {lost:.1f} s lost "
                  f"per kill, {len(recomputed)} finished files recomputed {recomputed[:5]}", flush=True)
            bad |= bool(differ) or bool(recomputed)
    md = ["# Kill campaign (scripts/stress_kill.py)", "",
          stamp(f"python3 scripts/stress_kill.py --kills {a.kills} --seed {a.seed} --jobs {a.jobs}"), "",
          "Each round starts from an empty folder and SIGKILLs the job at a moment drawn uniformly over "
          "0.02-1 x the reference duration, starts it again, and so on until an invocation finishes first; "
          "rounds go on until the kills that landed reach the target. Every round's final outputs are "
          "compared with the uninterrupted reference (wall-clock fields taken out, hashes by the file they "
          "name; see the script's docstring).", "",
          "| job | kills landed | rounds | reference wall s | campaign wall s | files compared | files differing | "
          "most work lost by one kill, s | finished files recomputed | audit of the killed trees |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    md += [f"| {r['job']} | {r['kills_landed']} | {r['rounds']} | {r['reference_wall_s']} | {r['campaign_wall_s']} | "
           f"{r['files_compared']} | {r['files_differing']} {r['differing']} | {r['max_lost_s']} | "
           f"{r['finished_files_recomputed']} | {r['audit']} |" for r in rows]
    write_tables(a.out, "kill", rows, md)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
