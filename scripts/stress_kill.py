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

Beyond identical outputs it checks that no finished file (a sweep point under points/) is
rewritten by a later invocation, and reports the most work one kill lost: from the newest
file the invocation had written (a checkpoint or a finished result) to the kill.

Writes OUT/kill.csv (one row per job) and OUT/kill.md; exits 1 if any output differs, a
finished file was recomputed, the audit fails or a rerun fails. Standard library only.
`make stress-kill` runs it with 20 kills per job; `make stress` includes it.
"""
import argparse
import contextlib
import csv
import hashlib
import io
import json
import os
import random
import re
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
# Columns and keys that measure the machine or the invocation (wall time, dates, the host,
# the worker-thread count dem records), not the model.
MACHINE_KEYS = ("wall_s", "wall_time", "_utc", "created", "host", "elapsed", "threads")


def is_machine_key(name):
    n = name.lower()
    return any(k in n for k in MACHINE_KEYS)


# A hash: 12-64 hex digits with at least one letter, not part of a number (1.0e-3) or a word.
# (An all-digit hash prefix is missed: compared as it is, a false alarm, never a false pass.)
HEX = re.compile(r"(?<![.\w-])(?=[0-9]*[a-f])[0-9a-f]{12,64}(?![\w.])")
# The provenance strip of every figure (crates/figures: FOOTER_PX rows at the bottom).
FOOTER_PX = 30


def png_rows_above_footer(data):
    """The filtered scanlines of a PNG above its provenance footer. The encoder picks each
    row's filter from that row and the one above, so equal pixels above the footer give
    equal bytes here, whatever the footer (which carries hashes of wall-time files) says."""
    import zlib
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        n = int.from_bytes(data[pos:pos + 4], "big")
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            ihdr = body
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    w, h = int.from_bytes(ihdr[0:4], "big"), int.from_bytes(ihdr[4:8], "big")
    depth, colour = ihdr[8], ihdr[9]
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[colour]
    stride = 1 + (w * channels * depth + 7) // 8
    return ihdr + zlib.decompress(idat)[: stride * (h - FOOTER_PX)]


def drop_machine_sections_md(lines):
    """Markdown without sections whose heading names a machine quantity (`## 6. Wall times`)."""
    out, skip = [], False
    for l in lines:
        if l.startswith("#"):
            skip = is_machine_key(l.replace(" ", "_"))
        if not skip:
            out.append(l)
    return out


def drop_machine_columns_md(lines):
    """Markdown tables without their machine columns (a `wall s` column, say)."""
    out, drop = [], None
    for l in lines:
        if not l.startswith("|"):
            drop = None
            out.append(l)
            continue
        cells = l.rstrip("\n").strip("|").split("|")
        if drop is None:
            drop = {i for i, c in enumerate(cells) if is_machine_key(c.strip().replace(" ", "_"))}
        out.append("|" + "|".join(c for i, c in enumerate(cells) if i not in drop) + "|\n")
    return out


def normalise(path, raw_hashes):
    """Bytes of `path` with machine-dependent fields taken out. A hash (12-64 hex digits)
    that is, or starts, the raw SHA-256 of a file of the tree becomes that file's name (the
    file itself is compared after its own normalisation); any other hash becomes `<hash>`:
    hashes over content that holds wall times differ between any two runs, and the chain
    of hashes is checked by the audit instead (see main)."""
    data = path.read_bytes()
    if path.suffix == ".png":
        return png_rows_above_footer(data)
    if path.suffix in (".csv", ".json", ".toml", ".md", ".txt"):
        def name(m):
            h = m.group(0)
            hit = [f for full, f in raw_hashes.items() if full.startswith(h)]
            return "sha256-of:" + hit[0] if len(hit) == 1 else "<hash>"
        data = HEX.sub(name, data.decode()).encode()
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
        lines = [l for l in lines if not is_machine_key(l)]
        if path.suffix == ".md":
            lines = drop_machine_columns_md(drop_machine_sections_md(lines))
        return "".join(lines).encode()
    return data


def tree(root):
    files = [p for p in sorted(root.rglob("*"))
             if p.is_file() and not p.name.endswith(SKIP_SUFFIXES) and ".pipeline.lock" not in p.name]
    raw = {hashlib.sha256(p.read_bytes()).hexdigest(): p.relative_to(root).as_posix() for p in files}
    return {p.relative_to(root).as_posix(): hashlib.sha256(normalise(p, raw)).hexdigest() for p in files}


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


def finished_files(root):
    """(inode, mtime) of every finished result file under root: points of a sweep and
    per-binder curves; a rerun must leave these alone (it may rewrite the aggregates)."""
    out = {}
    for p in root.rglob("*"):
        rel = p.relative_to(root).as_posix()
        if p.is_file() and "/points/" in "/" + rel and not p.name.endswith(SKIP_SUFFIXES):
            st = p.stat()
            out[rel] = (st.st_ino, st.st_mtime_ns)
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
    p = subprocess.run(["make", "--no-print-directory", "-C", str(REPO), "audit", f"CONFIG={TINY}", "PRESET=tiny",
                        f"RESULTS={work}", f"BIN={Path(bin_dir).resolve()}", "BUILD="],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if p.returncode != 0:
        print(p.stdout[-3000:], file=sys.stderr)
    return "passed" if p.returncode == 0 else "FAILED"


def git_head():
    p = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], stdout=subprocess.PIPE, text=True)
    return p.stdout.strip() or "unknown"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kills", type=int, default=20, help="kills that land on a running job, per job")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", default="shear-cell,compactor,pipeline")
    ap.add_argument("--bin", default=str(REPO / "target/release"))
    ap.add_argument("--out", default=str(REPO / "results/stress"))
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
            cmd = commands(job, a.bin, work)
            t_ref = run_to_end(cmd)
            work.rename(ref)
            r = tree(ref)
            t0 = time.time()
            rounds, landed, lost, recomputed, differ, audits = 0, 0, 0.0, set(), set(), set()
            # Rounds until `kills` kills have landed; every round's outputs are compared.
            while landed < a.kills:
                n, l, rec = kill_round(cmd, work, rng, t_ref)
                rounds, landed, lost = rounds + 1, landed + n, max(lost, l)
                recomputed |= set(rec)
                k = tree(work)
                differ |= {f for f in set(r) | set(k) if r.get(f) != k.get(f)}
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
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0].keys()), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    md = ["# Kill campaign (scripts/stress_kill.py)", "",
          f"`python3 scripts/stress_kill.py --kills {a.kills} --seed {a.seed} --jobs {a.jobs}` "
          f"(commit {git_head()}, {time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())})", "",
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
    for name, text in (("kill.csv", buf.getvalue()), ("kill.md", "\n".join(md) + "\n")):
        part = out / (name + ".part")
        part.write_text(text)
        part.replace(out / name)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
