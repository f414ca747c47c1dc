//! `make pipeline` end to end on the `tiny` preset (issue 7, "Tests"): sweep -> fit ->
//! compactor per binder -> report through the Makefile, then the incremental rules (a second
//! run rewrites nothing; editing one binder's viscosity reruns only that binder's compactor
//! run, the summary and the report; adding a binder runs only it; editing one sweep point
//! reruns that point, the fit and every binder), then `make audit`: it passes, and fails
//! after a one-byte edit of the sweep CSV. A second pipeline started on the same results
//! folder while another holds its lock is refused and changes nothing.
//!
//! Uses the workspace's release binaries next to this test's `compactor` (built by `cargo
//! test --release --workspace`, which `make test` runs), `make` and `flock`.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bin_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_BIN_EXE_compactor"))
        .parent()
        .unwrap()
        .to_path_buf();
    for b in ["shear-cell", "closure-fit", "report"] {
        assert!(
            dir.join(b).exists(),
            "{} is missing: build the whole workspace (make test: cargo test --profile ci --workspace)",
            dir.join(b).display()
        );
    }
    dir
}

fn make_args(target: &str, config: &Path, results: &Path) -> Vec<String> {
    vec![
        "--no-print-directory".into(),
        target.into(),
        format!("CONFIG={}", config.display()),
        "PRESET=tiny".into(),
        format!("RESULTS={}", results.display()),
        format!("BIN={}", bin_dir().display()),
        "BUILD=".into(),
        "JOBS=2".into(),
    ]
}

fn make(target: &str, config: &Path, results: &Path) -> std::process::Output {
    Command::new("make")
        .current_dir(repo())
        .args(make_args(target, config, results))
        .output()
        .expect("make runs")
}

fn make_ok(target: &str, config: &Path, results: &Path) -> String {
    let out = make(target, config, results);
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "make {target} failed:\n{text}");
    text
}

/// Whether some process holds a `flock` on `lock`, read from /proc/locks (Linux) by the
/// file's inode, without taking the lock.
fn flock_held(lock: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    let Ok(meta) = std::fs::metadata(lock) else {
        return false;
    };
    let table = std::fs::read_to_string("/proc/locks")
        .expect("/proc/locks is readable (the lock test reads who holds the lock there)");
    let inode = format!(":{}", meta.ino());
    table.lines().any(|l| {
        let f: Vec<&str> = l.split_whitespace().collect();
        f.get(1) == Some(&"FLOCK") && f.get(5).is_some_and(|id| id.ends_with(&inode))
    })
}

/// Every file under `dir`: (modification time, bytes).
fn snapshot(dir: &Path) -> Snapshot {
    let mut m = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let t = std::fs::metadata(&p).unwrap().modified().unwrap();
                let rel = p.strip_prefix(dir).unwrap().to_path_buf();
                m.insert(rel, (t, std::fs::read(&p).unwrap()));
            }
        }
    }
    m
}

/// Files added, removed or rewritten (new bytes or a new modification time).
fn changed(a: &Snapshot, b: &Snapshot) -> Vec<String> {
    let mut keys: Vec<&PathBuf> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| k.display().to_string())
        .collect()
}

type Snapshot = BTreeMap<PathBuf, (SystemTime, Vec<u8>)>;

/// Write `text` as the config, run `make pipeline`, and return the new snapshot with the
/// files changed since `before`.
fn rerun_with(
    text: &str,
    config: &Path,
    results: &Path,
    before: &Snapshot,
) -> (Snapshot, Vec<String>) {
    std::fs::write(config, text).unwrap();
    make_ok("pipeline", config, results);
    let now = snapshot(results);
    let diff = changed(before, &now);
    (now, diff)
}

/// Every file in `diff` starts with one of `allowed` (the outputs `what` may rewrite).
fn only_under(diff: &[String], allowed: &[String], what: &str) {
    for d in diff {
        assert!(
            allowed.iter().any(|a| d.starts_with(a)),
            "{d} was rewritten by {what} (all: {diff:?})"
        );
    }
}

/// A binder's own outputs plus what summarises every binder.
fn binder_outputs(name: &str) -> Vec<String> {
    let mut v = vec![format!("compaction/tiny/{name}")];
    for f in [
        "summary",
        "compaction_curves",
        "slope_vs_viscosity",
        "viscosity_trend",
        "pairs",
    ] {
        v.push(format!("compaction/tiny/{f}"));
    }
    v.push("REPORT-tiny.md".into());
    v
}

#[test]
fn pipeline_runs_end_to_end_reruns_only_what_changed_and_audits() {
    let tmp = tempfile::tempdir().unwrap();
    let config = tmp.path().join("pipeline.toml");
    let text = include_str!("../../compactor/tests/data/tiny_pipeline.toml");
    std::fs::write(&config, text).unwrap();
    let results = tmp.path().join("results");

    // 1. The whole chain.
    make_ok("pipeline", &config, &results);
    for f in [
        "fine/tiny/sweep.csv",
        "fit/tiny/closure.toml",
        "fit/tiny/plots/fig5_mu_eff_vs_k.png",
        "compaction/tiny/low.csv",
        "compaction/tiny/high.csv",
        "compaction/tiny/summary.csv",
        "compaction/tiny/compaction_curves.png",
        "compaction/tiny/slope_vs_viscosity.png",
        "compaction/tiny/viscosity_trend.csv",
        "REPORT-tiny.md",
    ] {
        assert!(results.join(f).exists(), "{f} missing after make pipeline");
    }
    let report = std::fs::read_to_string(results.join("REPORT-tiny.md")).unwrap();
    assert!(report.contains("| mu_1 |") && report.contains("![Fig. 7 analogue"));
    let trend =
        std::fs::read_to_string(results.join("compaction/tiny/viscosity_trend.csv")).unwrap();
    assert!(
        trend.contains(",2,0.24,0.33,,,0,,,too few binders"),
        "{trend}"
    );
    assert!(
        !report.contains("**NO**"),
        "a broken link in the report:\n{report}"
    );
    // The compaction curves name the closure the fit wrote.
    let closure_text = std::fs::read_to_string(results.join("fit/tiny/closure.toml")).unwrap();
    let prov =
        std::fs::read_to_string(results.join("compaction/tiny/low.provenance.json")).unwrap();
    let content = closure_text
        .lines()
        .find_map(|l| l.strip_prefix("content_sha256 = \""))
        .unwrap()
        .trim_end_matches('"');
    assert!(
        prov.contains(content),
        "low.provenance.json does not name the fitted closure"
    );

    // 2. Nothing changed: nothing is rewritten.
    let before = snapshot(&results);
    make_ok("pipeline", &config, &results);
    let after = snapshot(&results);
    assert_eq!(changed(&before, &after), Vec::<String>::new());

    // The lock. The probes below read /proc/locks and never take the lock themselves: an
    // earlier probe (`flock -n lock true`) could hold it for a moment just as the pipeline
    // under test tried to, and so refuse that pipeline (a flaky failure, seen once in CI).
    let lock = results.join(".pipeline.lock");
    // (a) A pipeline holds the lock while it runs.
    let mut first = Command::new("make")
        .current_dir(repo())
        .args(make_args("pipeline", &config, &results))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut held = false;
    let first_status = loop {
        held |= flock_held(&lock);
        if let Some(status) = first.try_wait().unwrap() {
            break status;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    };
    assert!(first_status.success(), "the no-change pipeline failed");
    assert!(held, "the pipeline never held {}", lock.display());
    // (b) A second pipeline started while another holds the lock is refused and writes
    // nothing. The holder is a `flock` of our own, so it cannot finish before the second
    // pipeline starts (a no-change pipeline can); it lets go when its `cat` reads EOF.
    let mut holder = Command::new("flock")
        .arg(&lock)
        .arg("cat")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !flock_held(&lock) {
        assert!(
            t0.elapsed().as_secs() < 60,
            "the stand-in never took {}",
            lock.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let second = make("pipeline", &config, &results);
    drop(holder.stdin.take());
    assert!(
        holder.wait().unwrap().success(),
        "the stand-in holder failed"
    );
    assert!(
        !second.status.success(),
        "a concurrent pipeline was not refused"
    );
    assert!(String::from_utf8_lossy(&second.stderr).contains("refused, another pipeline"));
    assert_eq!(changed(&after, &snapshot(&results)), Vec::<String>::new());

    // 3. One binder's viscosity: only that binder's run, the summary, figures and report.
    let high = text.replace("eta_fl_pa_s = 0.33", "eta_fl_pa_s = 0.35");
    let (edited, diff) = rerun_with(&high, &config, &results, &after);
    for must in ["compaction/tiny/high.csv", "REPORT-tiny.md"] {
        assert!(diff.iter().any(|d| d == must), "{must} not rerun: {diff:?}");
    }
    only_under(
        &diff,
        &binder_outputs("high"),
        "a change of binder `high` only",
    );

    // 4. A new binder: only its run (and the summary, figures, report).
    let three = high + "\n[[binder]]\nname = \"third\"\neta_fl_pa_s = 0.29\n";
    let (added, diff) = rerun_with(&three, &config, &results, &edited);
    assert!(
        diff.iter().any(|d| d == "compaction/tiny/third.csv"),
        "{diff:?}"
    );
    only_under(&diff, &binder_outputs("third"), "adding binder `third`");
    // Three binders: the trend with eta_fl has a line (two gave none), and the report says it.
    let trend =
        std::fs::read_to_string(results.join("compaction/tiny/viscosity_trend.csv")).unwrap();
    assert!(
        trend.contains("phi_coarse_slope_per_decade,3,0.24,0.35,"),
        "{trend}"
    );
    let report = std::fs::read_to_string(results.join("REPORT-tiny.md")).unwrap();
    assert!(report.contains("Trend with binder viscosity"), "{report}");

    // 5. One sweep point's target: that point, then the fit, then every binder.
    let moved = three.replace("inertial_number = 0.03\n", "inertial_number = 0.032\n");
    let (_, diff) = rerun_with(&moved, &config, &results, &added);
    for must in [
        "fine/tiny/points/t_km3/row.json",
        "fine/tiny/sweep.csv",
        "fit/tiny/closure.toml",
        "compaction/tiny/low.csv",
        "compaction/tiny/high.csv",
        "compaction/tiny/third.csv",
        "REPORT-tiny.md",
    ] {
        assert!(diff.iter().any(|d| d == must), "{must} not rerun: {diff:?}");
    }
    for other in ["t_dry", "t_km4", "t_km2"] {
        assert!(
            !diff
                .iter()
                .any(|d| d.starts_with(&format!("fine/tiny/points/{other}/"))),
            "point {other} rerun by an edit of t_km3: {diff:?}"
        );
    }

    // 6. The audit passes on the chain, and fails after a one-byte edit of the sweep.
    make_ok("audit", &config, &results);
    let sweep = results.join("fine/tiny/sweep.csv");
    let mut bytes = std::fs::read(&sweep).unwrap();
    let k = bytes.len() - 10;
    bytes[k] = if bytes[k] == b'1' { b'2' } else { b'1' };
    std::fs::write(&sweep, bytes).unwrap();
    let out = make("audit", &config, &results);
    assert!(
        !out.status.success(),
        "make audit passed after the sweep CSV was edited:\n{}",
        String::from_utf8_lossy(&out.stdout)
    );
}
