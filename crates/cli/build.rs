//! The commit the binaries were built from, for every output's provenance
//! (`stage::build_commit`, handed over in `stage::run_cli`): the crate versions (`CODE_VERSION`)
//! stay 0.1.0 from commit to commit, so they alone do not say which code made a result. It
//! is stamped here, into this crate's thin mains only, so that a commit recompiles them and
//! relinks, and no library.
use std::path::Path;
use std::process::{Command, Output};

fn git(args: &[&str]) -> Option<Output> {
    Command::new("git").args(args).output().ok()
}

/// What git printed, trimmed; None if it failed or printed nothing.
fn git_text(args: &[&str]) -> Option<String> {
    let out = git(args)?;
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !s.is_empty()).then_some(s)
}

/// Whether tracked files outside `results/` differ from HEAD (None: git could not tell).
/// `results/` is left out: it holds outputs, and a long run's checkpoint there changes
/// while the code it is built from does not.
fn dirty() -> Option<bool> {
    let diff = [
        "diff",
        "--quiet",
        "HEAD",
        "--",
        ":(top)",
        ":(top,exclude)results",
    ];
    match git(&diff)?.status.code() {
        Some(0) => Some(false),
        Some(1) => Some(true),
        _ => None,
    }
}

fn main() {
    // HEAD's commit (12 hex digits), "-dirty" when tracked files outside results/ differed
    // from it as this crate was built. Outside a git checkout (a source tarball): "unknown".
    let commit = match (git_text(&["rev-parse", "--short=12", "HEAD"]), dirty()) {
        (Some(c), Some(true)) => format!("{c}-dirty"),
        (Some(c), _) => c,
        (None, _) => "unknown".into(),
    };
    println!("cargo:rustc-env=BUILD_COMMIT={commit}");
    // Again when HEAD moves or the index changes (a commit, an add), or a source of this
    // crate does. A change elsewhere in the workspace does not rerun it, so "-dirty" can be
    // stale there; the commit itself cannot.
    println!("cargo:rerun-if-changed=src");
    if let Some(dir) = git_text(&["rev-parse", "--git-dir"]) {
        // HEAD, the index, and the branch file HEAD names (which a commit moves).
        let branch = git_text(&["symbolic-ref", "-q", "HEAD"]);
        for f in ["HEAD".to_string(), "index".to_string()]
            .into_iter()
            .chain(branch)
        {
            let p = Path::new(&dir).join(f);
            if p.exists() {
                println!("cargo:rerun-if-changed={}", p.display());
            }
        }
    }
}
