//! `compactor summary`: what is read across the finished binders of one folder:
//! `summary.csv` (slopes, final values, gyrations to given densities), the figures, and the
//! trend with eta_fl ([`crate::viscosity_trend`]). Nothing is simulated; files are rewritten
//! only when what they are made from changed.
use crate::record::{holds, parse_rows, RunOptions};
use anyhow::{Context, Result};
use stage::{atomic_write, sha256_bytes};
use std::path::Path;

/// `compactor summary`: `DIR/summary.csv` and the figures from the curves already in `DIR`
/// (nothing is simulated; rewritten only when a curve changed).
pub fn summarise(config: &Path, opts: &RunOptions) -> Result<()> {
    let c = crate::config::load_file(config, opts.preset.as_deref(), opts.closure.as_deref())?;
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("creating {}", opts.out.display()))?;
    for t in write_summary(&c.coarse, &c.binders, &opts.out)? {
        println!("{}", trend_line(&t));
    }
    Ok(())
}

/// One trend for the terminal.
fn trend_line(t: &crate::viscosity_trend::Trend) -> String {
    let line = if t.coefficient_per_pa_s.is_finite() {
        format!(
            "{:+.4} +- {:.4} per Pa s ({} dof, t_975 {:.3}; {:+.4} over eta_fl {}..{} Pa s): ",
            t.coefficient_per_pa_s,
            t.stderr_per_pa_s,
            t.dof,
            t.t_975,
            t.change_over_range(),
            t.eta_fl_min_pa_s,
            t.eta_fl_max_pa_s
        )
    } else {
        String::new()
    };
    format!(
        "trend of {} with eta_fl over {} binders: {line}{} (the paper: {}; agrees: {})",
        t.quantity,
        t.binders,
        t.verdict.label(),
        crate::viscosity_trend::PAPER_FINDING,
        t.verdict.agrees_with_paper()
    )
}

/// `DIR/summary.csv` over every binder of the config that has a curve: the compaction
/// slope (phi_coarse per decade of N, least squares, standard error), phi_coarse at the
/// first and last gyration and its rise between them, and the height at the last; with
/// `summary.provenance.json` (each curve's SHA-256); the figures of the curves
/// ([`crate::figure`]) and the slopes, and the trend with eta_fl
/// ([`crate::viscosity_trend`]), which it returns.
pub(crate) fn write_summary(
    cfg: &crate::config::CoarseConfig,
    binders: &[crate::config::Binder],
    out: &Path,
) -> Result<Vec<crate::viscosity_trend::Trend>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "binder",
        "eta_fl_pa_s",
        "gyrations",
        "phi_coarse_slope_per_decade",
        "phi_coarse_slope_stderr",
        "first_phi_coarse",
        "final_phi_coarse",
        "phi_coarse_rise",
        "final_height_m",
    ])?;
    let mut hashes = crate::provenance::Hashes::new();
    let mut curves: Vec<crate::figure::Curve> = Vec::new();
    let mut finished: Vec<crate::viscosity_trend::BinderCurve> = Vec::new();
    for b in binders {
        let path = out.join(format!("{}.csv", b.name));
        let Ok(bytes) = std::fs::read(&path) else {
            continue;
        };
        hashes.insert(format!("{}.csv", b.name), sha256_bytes(&bytes));
        let rows = parse_rows(&bytes, &path)?;
        let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
            continue;
        };
        let n: Vec<f64> = rows.iter().map(|r| r.gyration as f64).collect();
        let phi: Vec<f64> = rows.iter().map(|r| r.phi_coarse).collect();
        curves.push((
            b.name.clone(),
            n.iter().copied().zip(phi.iter().copied()).collect(),
        ));
        let f = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        let sp = crate::curve::slope(&n, &phi);
        w.write_record([
            b.name.clone(),
            b.eta_fl_pa_s.to_string(),
            rows.len().to_string(),
            f(sp.map(|s| s.0)),
            f(sp.map(|s| s.1)),
            first.phi_coarse.to_string(),
            last.phi_coarse.to_string(),
            (last.phi_coarse - first.phi_coarse).to_string(),
            last.height_m.to_string(),
        ])?;
        finished.push(crate::viscosity_trend::BinderCurve {
            name: b.name.clone(),
            eta_fl_pa_s: b.eta_fl_pa_s,
            rows,
            slope: sp.map(|s| (s.0, s.1)),
        });
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    let summary_sha = sha256_bytes(&bytes);
    let reference = cfg.levers.filling_binder.as_deref();
    let trends = crate::viscosity_trend::write(out, &finished, reference, &summary_sha)?;
    crate::figure::write_curves(out, &curves, &hashes)?;
    let line = trends
        .first()
        .filter(|t| t.coefficient_per_pa_s.is_finite())
        .map(|t| (t.intercept, t.coefficient_per_pa_s, t.stderr_per_pa_s));
    let slopes: Vec<crate::slope_figure::SlopePoint> = finished
        .iter()
        .filter_map(|c| {
            c.slope
                .map(|(s, se)| (c.name.clone(), c.eta_fl_pa_s, s, se))
        })
        .collect();
    crate::slope_figure::write_slopes(out, &slopes, line, &summary_sha)?;
    // Unchanged curves: nothing is rewritten. A curve rewritten with new bytes but the same
    // summary (a rerun that changes only `wall_s`) still gets its new hash recorded.
    let prov_path = out.join("summary.provenance.json");
    if holds(&out.join("summary.csv"), &bytes, &prov_path, |r| {
        r.curves_sha256.as_ref() == Some(&hashes)
    }) {
        return Ok(trends);
    }
    atomic_write(&out.join("summary.csv"), &bytes)?;
    let prov = crate::provenance::SummaryProvenance {
        origin: stage::provenance::Origin::now(crate::CODE_VERSION),
        curves_sha256: hashes,
        summary_csv_sha256: summary_sha,
        slope: "least squares of the column against log10 N over every logged gyration; stderr from the residuals (n - 2 dof)".to_string(),
    };
    stage::provenance::write(&prov_path, &prov)?;
    Ok(trends)
}
