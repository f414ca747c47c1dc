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
