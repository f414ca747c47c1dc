//! `closure-fit audit`: re-hash a closure file's data and refit it with its recorded options.
//!
//! Passes only if the closure's content hash holds, every data file's SHA-256 matches, the
//! recorded options hash matches, and the refit reproduces every parameter and standard
//! error (and bootstrap bound) to [`AUDIT_RTOL`] relative. A transcribed closure has no data:
//! only its content hash is checked, and the report says so.
use crate::closure_out::{closure_dir, options_sha256};
use crate::sweep_data::read_sweeps;
use crate::{fit, Result, CODE_VERSION};
use gsr::closure_file::Source;
use gsr::{ClosureFile, GsrParams};
use std::path::Path;

pub const AUDIT_RTOL: f64 = 1e-9;

#[derive(Debug, Default)]
pub struct AuditReport {
    /// What was checked and held.
    pub checked: Vec<String>,
    /// Every break found.
    pub mismatches: Vec<String>,
}

impl AuditReport {
    pub fn passed(&self) -> bool {
        self.mismatches.is_empty()
    }
}

fn differs(a: f64, b: f64) -> bool {
    !((a - b).abs() <= AUDIT_RTOL * a.abs().max(b.abs()) || (a == 0.0 && b == 0.0))
}

fn compare(what: &str, recorded: &GsrParams, refit: &GsrParams, r: &mut AuditReport) {
    let mut bad = 0;
    for ((x, n), (y, _)) in recorded.named().iter().zip(refit.named().iter()) {
        if differs(*x, *y) {
            r.mismatches
                .push(format!("{what}.{n}: recorded {x:e}, refit {y:e}"));
            bad += 1;
        }
    }
    if bad == 0 {
        r.checked.push(format!(
            "{what}: all 8 reproduce to {AUDIT_RTOL:.0e} relative"
        ));
    }
}

/// Audit the closure file at `path`. `Err` only for an unreadable file; a tampered or
/// irreproducible one is a report with mismatches.
pub fn audit(path: &Path) -> Result<AuditReport> {
    let mut r = AuditReport::default();
    let c = match ClosureFile::load(path) {
        Ok(c) => c,
        Err(e) => {
            r.mismatches.push(format!("closure file: {e}"));
            return Ok(r);
        }
    };
    r.checked.push(format!(
        "content_sha256 {} matches the file's content",
        c.content_sha256
    ));
    if c.provenance.source == Source::Transcribed {
        r.checked.push(
            "transcribed closure (no data): only its content hash can be checked; nothing to re-hash or refit"
                .into(),
        );
        return Ok(r);
    }
    let Some(record) = c.fit.as_ref() else {
        r.mismatches
            .push("fitted closure without a [fit] record".into());
        return Ok(r);
    };
    if c.provenance.code_version != CODE_VERSION {
        r.checked.push(format!(
            "note: written by {}, audited by {CODE_VERSION}",
            c.provenance.code_version
        ));
    }
    let opts_hash = options_sha256(&record.options);
    if c.provenance.config_sha256.as_deref() != Some(opts_hash.as_str()) {
        r.mismatches.push(format!(
            "config_sha256: recorded {:?}, hash of the recorded [fit.options] {opts_hash}",
            c.provenance.config_sha256
        ));
    }
    let base = closure_dir(path);
    let mut paths = Vec::new();
    for (rel, recorded) in &c.provenance.data_sha256 {
        let p = base.join(rel);
        match std::fs::read(&p) {
            Ok(bytes) => {
                let now = stage::sha256_bytes(&bytes);
                if &now == recorded {
                    r.checked
                        .push(format!("{}: sha256 {now} matches", p.display()));
                } else {
                    r.mismatches.push(format!(
                        "{}: sha256 {now}, recorded {recorded} (the data changed)",
                        p.display()
                    ));
                }
                paths.push(p);
            }
            Err(e) => r
                .mismatches
                .push(format!("{}: cannot read ({e})", p.display())),
        }
    }
    if paths.len() != c.provenance.data_sha256.len() {
        return Ok(r);
    }
    let refit = read_sweeps(&paths, &record.options)
        .and_then(|d| fit::run(&d, &record.options).map(|o| (d, o)));
    match refit {
        Err(e) => r.mismatches.push(format!("refit failed: {e}")),
        Ok((data, o)) => {
            compare("parameters", &c.parameters, &o.params, &mut r);
            match &c.standard_errors {
                Some(se) => compare("standard_errors", se, &o.standard_errors, &mut r),
                None => r.mismatches.push("standard_errors missing".into()),
            }
            match (&record.bootstrap, &o.bootstrap) {
                (Some(b), Some(n)) => {
                    compare("bootstrap.ci95_low", &b.ci95_low, &n.ci95_low, &mut r);
                    compare("bootstrap.ci95_high", &b.ci95_high, &n.ci95_high, &mut r);
                }
                (None, None) => {}
                _ => r
                    .mismatches
                    .push("bootstrap: recorded and refit disagree on its presence".into()),
            }
            let mut dropped = data.dropped.clone();
            dropped.extend(o.dropped_eq10.iter().cloned());
            let ids = |v: &[gsr::closure_file::DroppedPoint]| {
                v.iter()
                    .map(|d| format!("{}:{}", d.fits, d.point_id))
                    .collect::<Vec<_>>()
            };
            if ids(&dropped) != ids(&record.dropped) {
                r.mismatches.push(format!(
                    "dropped points: recorded {:?}, refit {:?}",
                    ids(&record.dropped),
                    ids(&dropped)
                ));
            } else {
                r.checked
                    .push(format!("the same {} points dropped", dropped.len()));
            }
        }
    }
    Ok(r)
}
