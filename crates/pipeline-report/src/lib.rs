//! The pipeline's report and audit: `report write` turns one preset's stage outputs (the
//! shear-cell sweep, the fitted closure, the compactor's curves, summary, trend and pairs)
//! into REPORT.md; `report audit` walks the provenance chain back from the report and fails
//! on any broken link. `make report` and `make audit` call them (`make audit` also runs
//! `closure-fit audit`, which re-hashes the sweep and refits the closure).
//!
//! Modules: [`layout`] (where the outputs are, the report's inputs and its input hash),
//! [`tables`] (the CSVs as polars frames and the report's grouping and joins), [`chain`]
//! (the links, read through each stage's provenance types), [`render`] (the text),
//! [`pyformat`] (the number formats the report has always printed).
pub mod chain;
pub mod layout;
pub mod pyformat;
pub mod render;
pub mod tables;

use anyhow::Result;
use layout::{input_hash, Layout};
use std::path::Path;

/// This crate's name and version, in the report's header and input hash.
pub const CODE_VERSION: &str = concat!("pipeline-report ", env!("CARGO_PKG_VERSION"));

const HASH_LINE: &str = "<!-- report input sha256: ";

/// The input hash a report file records (None: no file, or no hash line).
pub fn recorded_hash(report: &Path) -> Option<String> {
    let text = std::fs::read_to_string(report).ok()?;
    text.lines().find_map(|l| {
        l.strip_prefix(HASH_LINE)
            .map(|rest| rest.trim().trim_end_matches("-->").trim().to_string())
    })
}

/// Refuse a layout whose stage outputs are missing, naming each.
fn require_inputs(layout: &Layout) -> Result<()> {
    let missing = layout.missing();
    if missing.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = missing
        .iter()
        .map(|p| format!("  {}", p.display()))
        .collect();
    anyhow::bail!(
        "missing stage outputs (run the stages first, e.g. `make pipeline`):\n{}",
        list.join("\n")
    )
}

/// What `write` did.
#[derive(Debug, Clone, PartialEq)]
pub enum Written {
    /// The report was (re)written.
    Wrote,
    /// Its recorded input hash matched: nothing rewritten.
    Unchanged(String),
}

/// Write the report of `layout` to `layout.out` (atomically), unless the report there was
/// made from the same inputs.
pub fn write(layout: &Layout) -> Result<Written> {
    require_inputs(layout)?;
    let hash = input_hash(layout);
    if recorded_hash(&layout.out).as_deref() == Some(hash.as_str()) {
        return Ok(Written::Unchanged(hash));
    }
    let links = chain::links(layout);
    let text = render::report(layout, &hash, &links)?;
    stage::files::atomic_write(&layout.out, text.as_bytes())?;
    Ok(Written::Wrote)
}

/// The audit's verdict: every link, and the breaks (links that do not hold, and a report
/// that is not the report of the current outputs).
#[derive(Debug, Clone)]
pub struct Audit {
    pub links: Vec<chain::Link>,
    pub failures: Vec<String>,
}

pub fn audit(layout: &Layout) -> Result<Audit> {
    require_inputs(layout)?;
    let links = chain::links(layout);
    let mut failures: Vec<String> = links
        .iter()
        .filter(|k| !k.holds)
        .map(|k| k.what.clone())
        .collect();
    if recorded_hash(&layout.out) != Some(input_hash(layout)) {
        failures.push(format!(
            "{} is not the report of the current outputs (its recorded input sha256 differs: rerun `make report`)",
            layout.out.display()
        ));
    }
    Ok(Audit { links, failures })
}
