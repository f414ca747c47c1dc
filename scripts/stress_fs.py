#!/usr/bin/env python3
"""Crash safety (issue 9): an output folder that is read-only or on a full disk. Each job
gets a small tmpfs holding a previous, finished result of the same job with some work left
to do (a sweep point removed, another binder to run, a refit), then:

  read-only   the tmpfs remounted read-only
  disk-full   the tmpfs's free space filled up (a filler file written until ENOSPC)

and the job is run on it. Each case must exit non-zero with an error that names the output
path and the cause (the OS's "Read-only file system" / "No space left on device"), without
a panic or a hang, and leave every previous file byte for byte as it was. Files the run
created are listed (on a full disk a resumable stream, `NAME.csv.part`, may stay: it is how
a run resumes, and the next run truncates it to its checkpoint).

Jobs, on the tiny preset of crates/compactor/tests/data/tiny_pipeline.toml:
  shear-cell    `shear-cell run` with one point left
  closure-fit   `closure-fit fit` of the finished sweep over a previous closure (another seed)
  compactor     `compactor run --binder high` beside binder low's finished curve
  pipeline      `make pipeline` with one sweep point left (the lock file is the first write)

Needs root (mount); exits 2 with a message otherwise. Writes OUT/fs.csv and OUT/fs.md; exits
1 if any case misbehaves. Standard library only.

  python3 scripts/stress_fs.py [--bin target/release] [--out results/stress]
"""
import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stress_common import add_common_args, job_command, run_ok, stamp, write_tables  # noqa: E402

CAUSE = {"read-only": "Read-only file system", "disk-full": "No space left on device"}


def commands(job, b, out):
    if job == "closure-fit":
        return job_command(job, b, out, sweep=out / "sweep.csv") + ["--seed", "7"]
    return job_command(job, b, out, binder="high", jobs=1)


def previous(job, b, out):
    """A finished previous result of `job` in `out`, with work left for the next run."""
    if job == "shear-cell":
        run_ok(commands(job, b, out))
        shutil.rmtree(out / "points" / "t_km4")
    elif job == "closure-fit":
        run_ok(commands("shear-cell", b, out))
        run_ok(job_command(job, b, out, sweep=out / "sweep.csv") + ["--seed", "1"])
    elif job == "compactor":
        run_ok(job_command(job, b, out, binder="low"))
    elif job == "pipeline":
        run_ok(commands(job, b, out))
        shutil.rmtree(out / "fine" / "tiny" / "points" / "t_km4")


def snapshot(root):
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def mount(point, size_kib, ro=False):
    opts = f"size={size_kib}k" + (",ro" if ro else "")
    subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(point)], check=True)


def remount_ro(point):
    subprocess.run(["mount", "-o", "remount,ro", str(point)], check=True)


def umount(point):
    subprocess.run(["umount", str(point)], check=False)


def fill(point):
    """Write a filler file until the tmpfs is full."""
    f = open(point / "filler.bin", "wb", buffering=0)
    try:
        while True:
            f.write(b"\0" * 4096)
    except OSError:
        pass
    finally:
        f.close()


def case(job, mode, b, tmp):
    base = Path(tmp) / f"{job}_{mode}"
    staging, point = base / "staging" / "out", base / "mnt"
    point.mkdir(parents=True)
    previous(job, b, staging)
    used_kib = sum(p.stat().st_size for p in staging.rglob("*") if p.is_file()) // 1024
    # Room for the previous result plus its directory entries; full or read-only after.
    mount(point, used_kib + 512)
    try:
        out = point / "out"
        shutil.copytree(staging, out)
        if mode == "read-only":
            remount_ro(point)
        else:
            fill(point)
        before = snapshot(out)
        t0 = time.time()
        try:
            p = subprocess.run(commands(job, b, out), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               timeout=600)
            rc, log = p.returncode, p.stdout
        except subprocess.TimeoutExpired as e:
            rc, log = "timeout", (e.stdout or b"").decode(errors="replace")
        wall = time.time() - t0
        after = snapshot(out)
        changed = sorted(f for f in before if after.get(f) != before[f])
        created = sorted(set(after) - set(before))
        # The message: the last error lines (anyhow's chain, or make's).
        # The line that says the cause (make adds its own "Error 2" lines after it).
        err = ([l for l in log.splitlines() if CAUSE[mode] in l]
               or [l for l in log.splitlines() if "rror" in l])
        ok = (rc not in (0, "timeout") and CAUSE[mode] in log and str(point) in log
              and "panicked" not in log and not changed)
        return {"job": job, "mode": mode, "exit": rc, "wall_s": f"{wall:.1f}", "names_path_and_cause":
                CAUSE[mode] in log and str(point) in log, "panic": "panicked" in log,
                "previous_files": len(before), "previous_changed": " ".join(changed) or "none",
                "created": " ".join(created) or "none", "ok": ok,
                "message": (err or log.strip().splitlines() or [""])[-1].replace(str(point), "MNT")[:300]}
    finally:
        umount(point)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(ap, "shear-cell,closure-fit,compactor,pipeline")
    a = ap.parse_args()
    if os.geteuid() != 0:
        print("stress_fs: needs root to mount the tmpfs folders; skipped", file=sys.stderr)
        sys.exit(2)
    b = Path(a.bin).resolve()
    rows = []
    with tempfile.TemporaryDirectory(prefix="stress_fs_") as tmp:
        for job in a.jobs.split(","):
            for mode in ("read-only", "disk-full"):
                r = case(job, mode, b, tmp)
                rows.append(r)
                print(f"stress_fs: {job} {mode}: exit {r['exit']}, ok {r['ok']}, changed {r['previous_changed']}, "
                      f"created {r['created']}: {r['message']}", flush=True)
    md = ["# Read-only and full output folders (scripts/stress_fs.py)", "",
          stamp("python3 scripts/stress_fs.py") + ".",
          "Each job runs on a tmpfs holding a finished previous result with work left, remounted read-only "
          "or filled up. Pass: non-zero exit, the error names the path and the cause, no panic, every "
          "previous file unchanged. MNT is the tmpfs (the message names its full path).", "",
          "| job | folder | exit | pass | previous files (changed) | created | error (last line) |",
          "|---|---|---|---|---|---|---|"]
    md += [f"| {r['job']} | {r['mode']} | {r['exit']} | {'yes' if r['ok'] else 'NO'} | {r['previous_files']} "
           f"({r['previous_changed']}) | {r['created']} | `{r['message'].replace('|', '/')}` |" for r in rows]
    write_tables(a.out, "fs", rows, md)
    sys.exit(0 if all(r["ok"] for r in rows) else 1)


if __name__ == "__main__":
    main()
