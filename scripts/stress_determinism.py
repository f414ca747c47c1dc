#!/usr/bin/env python3
"""Determinism (issue 9): the same config and seed give the same outputs with 1 and 2
threads and across a checkpoint/restart, for every binary that writes results, on the tiny
preset of crates/compactor/tests/data/tiny_pipeline.toml.

  dem          `dem run examples/rough_shear.toml`: 1 thread; 2 threads; stopped at step
               12,000 (after its checkpoints at 5,000 and 10,000) on 2 threads, resumed on 1
  shear-cell   the tiny sweep: 1 thread; 2 threads; stopped after 3,000 steps of a point
               (a checkpoint is written there) on 2 threads, resumed on 1
  closure-fit  the fit of that sweep with bootstrap: 1 thread; 2 threads (rayon and polars
               pools); a fit has no checkpoint (seconds long), so its restart is a rerun
               from scratch, which must also agree
  compactor    binder low with the paper closure: 1 thread; 2 threads; SIGKILLed on 2
               threads just after its checkpoint after gyration 1 (checkpoint.bin written
               for the third time: filling, ramp, gyration 1) and resumed on 1
  pipeline     `make pipeline`: JOBS=1 with --threads 1 per job against JOBS=2

Outputs are compared as scripts/stress_kill.py compares them: every file byte for byte,
after taking out wall-clock fields, with hashes compared by the file they name. Each
variant writes into the same folder path (paths are in the outputs) and is moved aside.

  python3 scripts/stress_determinism.py [--bin target/release] [--out results/stress]
      [--jobs dem,shear-cell,closure-fit,compactor,pipeline]

Writes OUT/determinism.csv and OUT/determinism.md; exits 1 on any difference.
"""
import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stress_common import REPO, add_common_args, differing, job_command, run_ok, stamp, tree, write_tables  # noqa: E402

SCENE = REPO / "examples/rough_shear.toml"


def threads_env(n):
    return {"RAYON_NUM_THREADS": str(n), "POLARS_MAX_THREADS": str(n)}


def kill_after_writes(cmd, path, writes, env):
    """Start cmd, SIGKILL it once `path` has been written `writes` times (by mtime)."""
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                         env={**os.environ, **env})
    seen, last = 0, None
    while p.poll() is None:
        try:
            m = path.stat().st_mtime_ns
        except FileNotFoundError:
            m = None
        if m is not None and m != last:
            seen, last = seen + 1, m
            if seen >= writes:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
                return True
        time.sleep(0.005)
    return False


def variants(job, b, work, tmp):
    """(name, action) pairs; each action writes the job's outputs into `work`."""
    if job == "dem":
        base = lambda t: [str(b / "dem"), "--threads", str(t), "run", str(SCENE), "--out", str(work)]
        return [
            ("1 thread", lambda: run_ok(base(1))),
            ("2 threads", lambda: run_ok(base(2))),
            ("restart 2 -> 1", lambda: (run_ok(base(2) + ["--stop-after-steps", "12000"]), run_ok(base(1)))),
        ]
    if job == "shear-cell":
        base = lambda t: job_command(job, b, work, threads=t)
        return [
            ("1 thread", lambda: run_ok(base(1))),
            ("2 threads", lambda: run_ok(base(2))),
            ("restart 2 -> 1", lambda: (run_ok(base(2) + ["--stop-after-steps", "3000"]), run_ok(base(1)))),
        ]
    if job == "closure-fit":
        sweep = Path(tmp) / "fit_input"
        if not sweep.exists():
            run_ok(job_command("shear-cell", b, sweep, threads=2))
        base = job_command(job, b, work, sweep=sweep / "sweep.csv") + ["--bootstrap", "20"]
        return [
            ("1 thread", lambda: run_ok(base, threads_env(1))),
            ("2 threads", lambda: run_ok(base, threads_env(2))),
            ("rerun 2 threads", lambda: run_ok(base, threads_env(2))),
        ]
    if job == "compactor":
        base = lambda t: job_command(job, b, work, threads=t)

        def restart():
            if not kill_after_writes(base(2), work / "low" / "checkpoint.bin", 3, {}):
                raise RuntimeError("compactor finished before its third checkpoint: nothing to resume")
            run_ok(base(1))
        return [("1 thread", lambda: run_ok(base(1))), ("2 threads", lambda: run_ok(base(2))),
                ("restart 2 -> 1", restart)]
    if job == "pipeline":
        base = lambda jobs: job_command(job, b, work, jobs=jobs)
        return [("JOBS=1", lambda: run_ok(base(1))), ("JOBS=2", lambda: run_ok(base(2)))]
    raise SystemExit(f"unknown job {job}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(ap, "dem,shear-cell,closure-fit,compactor,pipeline")
    a = ap.parse_args()
    b = Path(a.bin).resolve()
    rows, bad = [], False
    with tempfile.TemporaryDirectory(prefix="stress_det_") as tmp:
        for job in a.jobs.split(","):
            work = Path(tmp) / job
            trees = []
            t0 = time.time()
            for i, (name, action) in enumerate(variants(job, b, work, tmp)):
                shutil.rmtree(work, ignore_errors=True)
                action()
                trees.append((name, tree(work)))
                work.rename(Path(tmp) / f"{job}_{i}")
            ref_name, ref = trees[0]
            for name, t in trees[1:]:
                differ = differing(ref, t)
                rows.append({"binary": job, "reference": ref_name, "variant": name, "files_compared": len(ref),
                             "files_differing": len(differ), "differing": " ".join(differ)})
                bad |= bool(differ) or not ref
                print(f"stress_determinism: {job}: {name} vs {ref_name}: {len(ref)} files, {len(differ)} differ "
                      f"{differ[:5]}", flush=True)
            print(f"stress_determinism: {job}: {time.time() - t0:.1f} s", flush=True)
    md = ["# Determinism across threads and restarts (scripts/stress_determinism.py)", "",
          stamp(f"python3 scripts/stress_determinism.py --jobs {a.jobs}") + "; what each variant is: the "
          "script's docstring.",
          "", "| binary | reference | variant | files compared | files differing |", "|---|---|---|---|---|"]
    md += [f"| {r['binary']} | {r['reference']} | {r['variant']} | {r['files_compared']} | "
           f"{r['files_differing']} {r['differing']} |" for r in rows]
    write_tables(a.out, "determinism", rows, md)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
