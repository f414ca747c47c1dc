//! The committed quick results audit clean: `report audit` on `results/` (as `make audit`
//! runs it) passes, so the committed REPORT.md is the report of the committed stage outputs
//! made by this report code, and every link of their provenance chain holds. Fails when the
//! report code changes without `make report` being rerun, or when a committed output is
//! edited by hand.
use std::path::Path;
use std::process::Command;

#[test]
fn the_committed_quick_report_is_current_and_its_chain_holds() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = Command::new(env!("CARGO_BIN_EXE_report"))
        .current_dir(&repo)
        .args(["audit", "--config", "pipeline.toml", "--preset", "quick"])
        .args(["--results", "results", "--out", "results/REPORT.md"])
        .output()
        .expect("report runs");
    assert!(
        out.status.success(),
        "report audit failed on the committed results (rerun `make report`?):\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Copy the committed quick outputs and the config into `dir` (same relative layout).
fn copy_quick(repo: &Path, dir: &Path) {
    fn copy_tree(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let e = e.unwrap();
            let target = to.join(e.file_name());
            if e.file_type().unwrap().is_dir() {
                copy_tree(&e.path(), &target);
            } else {
                std::fs::copy(e.path(), target).unwrap();
            }
        }
    }
    for stage in ["fine/quick", "fit/quick", "compaction/quick"] {
        copy_tree(
            &repo.join("results").join(stage),
            &dir.join("results").join(stage),
        );
    }
    std::fs::copy(
        repo.join("results/REPORT.md"),
        dir.join("results/REPORT.md"),
    )
    .unwrap();
    std::fs::copy(repo.join("pipeline.toml"), dir.join("pipeline.toml")).unwrap();
}

fn audit_in(dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_report"))
        .current_dir(dir)
        .args(["audit", "--config", "pipeline.toml", "--preset", "quick"])
        .args(["--results", "results", "--out", "results/REPORT.md"])
        .output()
        .expect("report runs")
}

/// Each link of the chain catches a one-character edit of the file it covers: the copy
/// audits clean, and fails, naming the file, once one digit of it is changed.
#[test]
fn the_audit_catches_a_one_digit_edit_of_each_stage_output() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let edited = [
        "results/fine/quick/sweep.csv",
        "results/fine/quick/points/q_r1_km1/row.json",
        "results/fit/quick/closure.toml",
        "results/compaction/quick/gnp_3.0.csv",
        "results/compaction/quick/summary.csv",
        "results/compaction/quick/pairs.csv",
        "results/compaction/quick/viscosity_trend.csv",
    ];
    for file in edited {
        let dir = tempfile::tempdir().unwrap();
        copy_quick(&repo, dir.path());
        let clean = audit_in(dir.path());
        assert!(
            clean.status.success(),
            "the copy does not audit clean: {}",
            String::from_utf8_lossy(&clean.stderr)
        );
        let path = dir.path().join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        // The last digit of the file, one up (9 -> 0): a one-character edit of a value.
        let at = text.rfind(|c: char| c.is_ascii_digit()).unwrap();
        let d = text.as_bytes()[at] - b'0';
        let mut edited_text = text.clone();
        edited_text.replace_range(at..at + 1, &((d + 1) % 10).to_string());
        std::fs::write(&path, edited_text).unwrap();
        let out = audit_in(dir.path());
        let said = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            !out.status.success(),
            "the audit passed after an edit of {file}:\n{said}"
        );
        let name = Path::new(file).file_name().unwrap().to_str().unwrap();
        assert!(
            said.contains("BROKEN") && said.contains(name),
            "the audit did not name {name}:\n{said}"
        );
    }
}
