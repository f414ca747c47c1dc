//! The parsers under bad input (issue 9): `fuzz` edits valid documents at random
//! (proptest), `bad_inputs` is the checked list of hand-written ones with their exact
//! errors. One test binary: each links the whole pipeline (polars included), which costs
//! minutes per binary in a release build.
use std::path::{Path, PathBuf};

mod bad_inputs;
mod fuzz;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// A `sweep.csv` text read as `closure-fit fit` reads it, from a file in a temporary
/// folder; the error names the file `sweep.csv` (the folder's name changes per run).
pub fn read_sweep_text(text: &str) -> Result<(), String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let path = dir.path().join("sweep.csv");
    std::fs::write(&path, text).map_err(|e| e.to_string())?;
    closure_fit::sweep_data::read_sweeps(std::slice::from_ref(&path), &Default::default())
        .map(|_| ())
        .map_err(|e| {
            e.to_string()
                .replace(&path.display().to_string(), "sweep.csv")
        })
}
