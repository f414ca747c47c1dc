#!/usr/bin/env python3
"""The coated scenes side by side with the engine of another commit (issue 41).

Two parts, each a set of runs interleaved round by round (the machines are shared and
noisy: every comparison is a median of ratios made in this one script):

1. a gyration scene written by `compactor bench-scene` (a binder's run continued from its
   checkpoint: docs/compactor.md), run by `dem run` of the base commit and of this build in
   each --variants K:F (the coating every K steps, at F times the scene's time step), for
   the scene's gyrations each;
2. with --bed (default when the reference bed exists, `make bench-beds`): `dem bench
   --lubrication-pa-s ETA` on the reference bed, the same variants.

The base commit's engine is built once into target/bench-base/COMMIT (a git worktree with
its own target folder; minutes) unless --base-dem names a binary. Its scene format predates
three keys: the script writes its copy of the scene without them, with the coating as
that commit's compactor made it (docs/performance.md says what differs and why it does not
change the work per step):
- `time_compression` S (the similarity eta(gamma_dot / S) / S): eta_fl / S instead (its
  model 6), with the shear-rate ceiling "contact_step" that model needed to keep the step;
- `wall_h_max_m`: its walls reach h_max;
- `lubrication_every_steps`: it evaluates the coating on every step.

    scripts/bench_coated.py --scene target/bench-coated/gnp_0.0.toml --threads 2 \\
        --variants 1:1,10:1,1:2,4:2 --rounds 3 --out results/bench/coated_150mm

writes runs.csv, summary.md and provenance.json in --out.
"""
import argparse
import datetime
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench import (  # noqa: E402
    BENCH_DIR, HERE, code_version, cpu_model, sha256, write_atomic, write_rows)

DEM = os.path.join(HERE, "target", "release", "dem")
BED = "reference_20000.txt"


def base_dem(commit):
    """The base commit's `dem`, built once in a worktree of this repository."""
    root = os.path.join(HERE, "target", "bench-base", commit)
    binary = os.path.join(root, "target", "release", "dem")
    if os.path.exists(binary):
        return binary
    if not os.path.exists(os.path.join(root, "Cargo.toml")):
        subprocess.run(["git", "-C", HERE, "worktree", "add", "--detach", root, commit],
                       check=True)
    print(f"building dem at {commit} in {root} (once; minutes)", flush=True)
    subprocess.run(["cargo", "build", "--release", "--bin", "dem"], cwd=root, check=True,
                   env={**os.environ, "CARGO_TARGET_DIR": os.path.join(root, "target")})
    return binary


def base_scene(text):
    """The scene in the base commit's format (the module docstring says what changes)."""
    m = re.search(r"^time_compression = (\S+)\n", text, re.M)
    if m:
        s = float(m.group(1))
        text = text[:m.start()] + text[m.end():]
        text = re.sub(r"^eta_fl_pa_s = (\S+)$",
                      lambda v: f"eta_fl_pa_s = {float(v.group(1)) / s!r}", text, flags=re.M)
        text = re.sub(r"^max_shear_rate_1_s = .*\n", "", text, flags=re.M)
        text = text.replace("[fluid]\n", '[fluid]\nmax_shear_rate_1_s = "contact_step"\n', 1)
    return re.sub(r"^(wall_h_max_m|lubrication_every_steps) = .*\n", "", text, flags=re.M)


def new_scene(text, every, dt_factor):
    """The scene with the coating's time stepping set to EVERY steps and the time step
    times DT_FACTOR (`coarse.levers.gyration_dt_safety` / 0.2 does this in the compactor)."""
    text = re.sub(r"^lubrication_every_steps = .*\n", "", text, flags=re.M)
    if dt_factor != 1:
        text = re.sub(r"^dt_s = (\S+)$", lambda v: f"dt_s = {float(v.group(1)) * dt_factor!r}",
                      text, count=1, flags=re.M)
    if every == 1:
        return text
    return text.replace("[fluid]\n", f"[fluid]\nlubrication_every_steps = {every}\n", 1)


def gyrations_of(text):
    """The scene's length in gyrations: compactor bench-scene writes energy.csv once a
    gyration, so a gyration is interval_steps x dt_s of the scene as written."""
    get = lambda key: re.search(rf"^{key} = (\S+)$", text, re.M).group(1)  # noqa: E731
    return float(get("duration_s")) / (int(get("interval_steps")) * float(get("dt_s")))


def run_scene(dem, scene, threads, work):
    """`dem run` of SCENE in a fresh folder: (wall s, steps, state checksum)."""
    out = tempfile.mkdtemp(dir=work)
    got = subprocess.run([dem, "--threads", str(threads), "run", scene, "--out", out],
                         check=True, capture_output=True, text=True).stdout
    d = json.loads(got.strip().splitlines()[-1])
    return d["wall_s"], d["steps"], d["state_checksum"]


def run_bed(dem, threads, every, eta, steps):
    cmd = [dem, "--threads", str(threads), "bench", "--from", os.path.join(BENCH_DIR, BED),
           "--steps", str(steps), "--warmup", "100", "--lubrication-pa-s", str(eta)]
    if every is not None:
        cmd += ["--lubrication-every-steps", str(every)]
    d = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return d["wall_s"], steps, d["state_checksum"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", help="a scene of `compactor bench-scene`")
    ap.add_argument("--base-commit", default="721b658")
    ap.add_argument("--base-dem", help="the base commit's dem binary (default: built)")
    ap.add_argument("--new-dem", default=DEM)
    ap.add_argument("--variants", default="1:1,10:1",
                    help="this build's runs as K:F, comma-separated: the coating every K steps "
                         "(1..=100) at F times the scene's time step")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--bed", choices=["auto", "yes", "no"], default="auto",
                    help="also the reference bed at --bed-eta (auto: when it exists)")
    ap.add_argument("--bed-eta", type=float, default=0.3)
    ap.add_argument("--bed-steps", type=int, default=400)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    try:
        pairs = [(int(k), float(f)) for k, f in (v.split(":") for v in a.variants.split(","))]
    except ValueError:
        raise SystemExit("error: --variants takes K:F pairs, e.g. 1:1,10:1,4:2")
    if not all(1 <= k <= 100 and f > 0 for k, f in pairs):
        raise SystemExit("error: --variants: K must be in 1..=100 and F > 0")
    if a.rounds < 1 or a.threads < 1:
        raise SystemExit("error: --rounds and --threads must be >= 1")
    bed = a.bed == "yes" or (a.bed == "auto" and os.path.exists(os.path.join(BENCH_DIR, BED)))
    if a.scene is None and not bed:
        raise SystemExit("error: nothing to run: give --scene (compactor bench-scene) or --bed yes")
    base = a.base_dem or base_dem(a.base_commit)
    os.makedirs(a.out, exist_ok=True)
    work = tempfile.mkdtemp(prefix="bench_coated_")
    # (name, binary, k, dt factor); the base engine takes neither lever.
    variants = [("base", base, None, 1)] + [
        (f"k{k}" if f == 1 else f"k{k}_dt{f:g}", a.new_dem, k, f) for k, f in pairs]
    scenes, gyrations = {}, None
    if a.scene:
        text = open(a.scene).read()
        gyrations = gyrations_of(text)
        scenes["base"] = os.path.join(work, "base.toml")
        write_atomic(scenes["base"], base_scene(text))
        for name, _, k, f in variants[1:]:
            scenes[name] = os.path.join(work, f"{name}.toml")
            write_atomic(scenes[name], new_scene(text, k, f))
    rows = []
    for r in range(1, a.rounds + 1):
        for name, dem, every, factor in variants:
            if a.scene:
                wall, steps, checksum = run_scene(dem, scenes[name], a.threads, work)
                rows.append({"round": r, "case": "scene", "variant": name, "threads": a.threads,
                             "steps": steps, "gyrations": gyrations, "wall_s": wall,
                             "state_checksum": checksum})
                print(f"round {r} scene {name}: {wall / gyrations:.2f} s per gyration",
                      flush=True)
            # The bed has its own time step: only the variants at the scene's step run it.
            if bed and factor == 1:
                wall, steps, checksum = run_bed(dem, a.threads, every, a.bed_eta, a.bed_steps)
                rows.append({"round": r, "case": "bed", "variant": name, "threads": a.threads,
                             "steps": steps, "gyrations": "", "wall_s": wall,
                             "state_checksum": checksum})
                print(f"round {r} bed {name}: {wall:.2f} s", flush=True)
    write_rows(os.path.join(a.out, "runs.csv"), rows)

    def per_round(case, name):
        unit = (lambda x: x["wall_s"] / x["gyrations"]) if case == "scene" else (
            lambda x: x["wall_s"])
        return [unit(x) for x in rows if (x["case"], x["variant"]) == (case, name)]

    md = [f"Base: `dem` at {a.base_commit}; new: `dem` at {code_version()}; {a.threads} "
          f"thread(s); {a.rounds} rounds, interleaved.", "",
          "| case | variant | median time (s) | base / variant (median of per-round ratios) "
          "| per round |", "|---|---|---|---|---|"]
    for case in (["scene"] if a.scene else []) + (["bed"] if bed else []):
        unit = "per gyration" if case == "scene" else f"{a.bed_steps} steps"
        b = per_round(case, "base")
        for name, *_ in variants:
            v = per_round(case, name)
            if not v:
                continue
            ratios = [x / y for x, y in zip(b, v)]
            md.append(f"| {case} ({unit}) | {name} | {statistics.median(v):.3f} | "
                      f"**{statistics.median(ratios):.2f}x** | "
                      f"{', '.join(f'{x:.2f}' for x in ratios)} |")
    write_atomic(os.path.join(a.out, "summary.md"), "\n".join(md) + "\n")
    prov = {"script": "scripts/bench_coated.py", "code_version": code_version(),
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            "base_commit": a.base_commit, "base_sha256": sha256(base),
            "new_sha256": sha256(a.new_dem), "threads": a.threads, "rounds": a.rounds,
            "variants": [{"lubrication_every_steps": k, "dt_factor": f} for k, f in pairs],
            "scene_sha256": sha256(a.scene) if a.scene else None,
            "bed_sha256": sha256(os.path.join(BENCH_DIR, BED)) if bed else None,
            "bed_eta_pa_s": a.bed_eta if bed else None, "cpu": cpu_model("unknown")}
    write_atomic(os.path.join(a.out, "provenance.json"), json.dumps(prov, indent=2) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
