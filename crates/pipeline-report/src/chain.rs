//! The provenance chain, link by link: sweep -> its points, closure -> the sweep it was
//! fitted to, each curve -> its closure, the summary -> the curves, the trend and pairs ->
//! the summary. Every file is read through the type its stage writes it with
//! (`stage::provenance::read`, which refuses another provenance schema); a file that does
//! not read is a broken link, named, not a crash.
use crate::layout::{sha256_or_missing, Layout, TREND_FILES};
use crate::tables::Table;
use compactor::provenance::{BinderProvenance, SummaryProvenance, TrendProvenance};
use gsr::ClosureFile;
use shear_cell::run::SweepRow;
use shear_cell::sweep::SweepProvenance;
use stage::provenance::read;
use std::path::Path;

/// One link: what it says, and whether it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub what: String,
    pub holds: bool,
}

fn link(what: impl Into<String>, holds: bool) -> Link {
    Link {
        what: what.into(),
        holds,
    }
}

fn sha(path: &Path) -> Option<String> {
    stage::files::sha256_file(path).ok()
}

fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}

/// Every link of the chain of `layout`, in a fixed order.
pub fn links(layout: &Layout) -> Vec<Link> {
    let mut out = Vec::new();
    let sweep_sha = sha256_or_missing(&layout.sweep_csv);
    match read::<SweepProvenance>(&layout.sweep_provenance()) {
        Ok(p) => out.push(link(
            format!(
                "sweep.csv sha256 {} = its provenance.json",
                short(&sweep_sha)
            ),
            p.sweep_csv_sha256 == sweep_sha,
        )),
        Err(e) => out.push(link(format!("sweep provenance: {e:#}"), false)),
    }
    match Table::read(&layout.sweep_csv) {
        Ok(sweep) => {
            for i in 0..sweep.rows() {
                let id = sweep.raw(i, "point_id");
                let rec = layout.fine.join("points").join(&id).join("row.json");
                let recorded = std::fs::read_to_string(&rec)
                    .ok()
                    .and_then(|t| serde_json::from_str::<SweepRow>(&t).ok());
                out.push(link(
                    format!("sweep row {id} = points/{id}/row.json"),
                    recorded.is_some_and(|r| Some(r.input_sha256) == sweep.text(i, "input_sha256")),
                ));
            }
        }
        Err(e) => out.push(link(format!("sweep.csv: {e:#}"), false)),
    }
    let closure = match ClosureFile::load(&layout.closure) {
        Ok(c) => c,
        Err(e) => {
            out.push(link(format!("closure file loads: {e}"), false));
            return out;
        }
    };
    let cdir = layout.closure.parent().unwrap_or(Path::new("."));
    let mut fitted_to_this_sweep = false;
    for (rel, h) in &closure.provenance.data_sha256 {
        let p = cdir.join(rel);
        fitted_to_this_sweep |= same_file(&p, &layout.sweep_csv);
        out.push(link(
            format!("closure data {rel}: recorded {} = file", short(h)),
            sha(&p).as_deref() == Some(h.as_str()),
        ));
    }
    out.push(link(
        "closure was fitted to this preset's sweep.csv",
        fitted_to_this_sweep,
    ));
    let closure_file_sha = sha(&layout.closure).unwrap_or_default();
    for b in &layout.binders {
        let (prov, curve) = (layout.coarse_provenance(b), layout.coarse_csv(b));
        if !prov.exists() || !curve.exists() {
            out.push(link(format!("{b}: curve and provenance exist"), false));
            continue;
        }
        match read::<BinderProvenance>(&prov) {
            Ok(p) => {
                out.push(link(
                    format!("{b}.csv sha256 = its provenance"),
                    Some(&p.csv_sha256) == sha(&curve).as_ref(),
                ));
                out.push(link(
                    format!(
                        "{b}: closure content sha256 = {}",
                        short(&closure.content_sha256)
                    ),
                    p.identity.closure_content_sha256 == closure.content_sha256,
                ));
                out.push(link(
                    format!("{b}: closure file sha256 = {}", short(&closure_file_sha)),
                    p.closure_file_sha256 == closure_file_sha,
                ));
            }
            Err(e) => out.push(link(format!("{b}: {e:#}"), false)),
        }
    }
    let summary = match read::<SummaryProvenance>(&layout.coarse_provenance("summary")) {
        Ok(s) => s,
        Err(e) => {
            out.push(link(format!("summary provenance: {e:#}"), false));
            return out;
        }
    };
    for (name, h) in &summary.curves_sha256 {
        out.push(link(
            format!("summary: {name} sha256 {} = file", short(h)),
            sha(&layout.coarse.join(name)).as_deref() == Some(h.as_str()),
        ));
    }
    out.push(link(
        "summary.csv sha256 = its provenance",
        sha(&layout.coarse_csv("summary")).as_deref() == Some(summary.summary_csv_sha256.as_str()),
    ));
    for name in TREND_FILES {
        let prov = layout.coarse_provenance(name);
        if !prov.exists() {
            continue;
        }
        match read::<TrendProvenance>(&prov) {
            Ok(t) => {
                out.push(link(
                    format!("{name}.csv sha256 = its provenance"),
                    sha(&layout.coarse_csv(name)).as_deref() == Some(t.csv_sha256.as_str()),
                ));
                out.push(link(
                    format!("{name}: made from this summary.csv"),
                    t.summary_csv_sha256 == summary.summary_csv_sha256,
                ));
            }
            Err(e) => out.push(link(format!("{name}: {e:#}"), false)),
        }
    }
    out
}

/// Whether two paths name one existing file (Python's `os.path.samefile`).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}
