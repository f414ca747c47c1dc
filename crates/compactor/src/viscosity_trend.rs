//! Issue 6's validation question, answered from the finished curves of one folder: does a
//! more viscous binder compact faster per gyration, as the paper found (Sec. 3, Fig. 7)?
//!
//! `DIR/viscosity_trend.csv`: ordinary least squares of each binder's compaction rate on its
//! eta_fl, one row per measure of the rate (the compaction slope in phi_coarse per decade of
//! N, and the phi_coarse at the last gyration), with the coefficient's standard error from the
//! binders' scatter about the line (n - 2 degrees of freedom) and a two-sided 95 % t test.
//! That error is the honest one: each binder's curve is one realisation of a chaotic run, and
//! its scatter about the line carries that realisation noise, which a curve's own fit
//! residuals (the `phi_coarse_slope_stderr` of `summary.csv`) do not.
//!
//! `DIR/pairs.csv`, with a common filling (`levers.filling_binder`): each binder against the
//! filling binder, gyration by gyration on the same specimen: the phi_coarse difference
//! (last, min, max, sign changes) and the slope difference. Its slope error is the two
//! curves' residual errors combined, so it is a lower bound: it does not carry the
//! divergence of two chaotic runs, which only repeated pairs measure
//! (`compactor study`: the same pair over several seeds' fillings).
use crate::record::GyrationRow;
use anyhow::Result;
use stage::stats::{line_fit, t975};
use stage::{atomic_write, sha256_bytes};
use std::path::Path;

/// The paper's finding the trend is compared with.
pub const PAPER_FINDING: &str = "higher eta_fl compacts faster per gyration";

/// One finished binder curve as the summary read it.
#[derive(Debug, Clone)]
pub struct BinderCurve {
    pub name: String,
    pub eta_fl_pa_s: f64,
    pub rows: Vec<GyrationRow>,
    /// (phi_coarse slope per decade, its residual standard error), when the curve has 3+ rows.
    pub slope: Option<(f64, f64)>,
}

/// What the trend test says about the sign of d(rate)/d(eta_fl).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The coefficient is positive and beyond t_975 standard errors from zero.
    Faster,
    /// Negative and beyond t_975 standard errors.
    Slower,
    /// Within t_975 standard errors of zero.
    NotResolved,
    /// Fewer than three binders with distinct eta_fl: no line with an error.
    TooFewBinders,
}

impl Verdict {
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Faster => "higher eta_fl compacts faster",
            Verdict::Slower => "higher eta_fl compacts slower",
            Verdict::NotResolved => "not resolved at 95 %",
            Verdict::TooFewBinders => "too few binders (3 with distinct eta_fl needed)",
        }
    }

    /// Agreement with [`PAPER_FINDING`]: yes, no, or undecided.
    pub fn agrees_with_paper(self) -> &'static str {
        match self {
            Verdict::Faster => "yes",
            Verdict::Slower => "no",
            Verdict::NotResolved | Verdict::TooFewBinders => "undecided",
        }
    }
}

/// The line of one rate measure against eta_fl.
#[derive(Debug, Clone, PartialEq)]
pub struct Trend {
    /// The `summary.csv` column regressed.
    pub quantity: &'static str,
    pub binders: usize,
    pub eta_fl_min_pa_s: f64,
    pub eta_fl_max_pa_s: f64,
    /// d(quantity)/d(eta_fl), per Pa s; NaN without a line.
    pub coefficient_per_pa_s: f64,
    pub stderr_per_pa_s: f64,
    /// The line's value at eta_fl = 0 (quantity units; NaN without a line).
    pub intercept: f64,
    pub dof: usize,
    pub t_975: f64,
    pub verdict: Verdict,
}

impl Trend {
    /// The line's change over the binders' eta_fl range (quantity units).
    pub fn change_over_range(&self) -> f64 {
        self.coefficient_per_pa_s * (self.eta_fl_max_pa_s - self.eta_fl_min_pa_s)
    }
}

/// The trend of `y` against `eta` (one value per binder).
pub fn trend(quantity: &'static str, eta: &[f64], y: &[f64]) -> Trend {
    let lo = eta.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = eta.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let base = Trend {
        quantity,
        binders: eta.len(),
        eta_fl_min_pa_s: lo,
        eta_fl_max_pa_s: hi,
        coefficient_per_pa_s: f64::NAN,
        stderr_per_pa_s: f64::NAN,
        intercept: f64::NAN,
        dof: 0,
        t_975: f64::NAN,
        verdict: Verdict::TooFewBinders,
    };
    let Some(f) = line_fit(eta, y) else {
        return base;
    };
    let t = t975(f.dof);
    let verdict = if f.slope.abs() <= t * f.slope_stderr {
        Verdict::NotResolved
    } else if f.slope > 0.0 {
        Verdict::Faster
    } else {
        Verdict::Slower
    };
    Trend {
        coefficient_per_pa_s: f.slope,
        stderr_per_pa_s: f.slope_stderr,
        intercept: f.intercept,
        dof: f.dof,
        t_975: t,
        verdict,
        ..base
    }
}

/// The trends of the compaction slope and of the last gyration's phi_coarse over `curves`.
pub fn trends(curves: &[BinderCurve]) -> Vec<Trend> {
    let (eta, slope): (Vec<f64>, Vec<f64>) = curves
        .iter()
        .filter_map(|c| c.slope.map(|s| (c.eta_fl_pa_s, s.0)))
        .unzip();
    let (eta_last, phi_last): (Vec<f64>, Vec<f64>) = curves
        .iter()
        .filter_map(|c| c.rows.last().map(|r| (c.eta_fl_pa_s, r.phi_coarse)))
        .unzip();
    vec![
        trend("phi_coarse_slope_per_decade", &eta, &slope),
        trend("final_phi_coarse", &eta_last, &phi_last),
    ]
}

/// A number for a CSV cell: empty when not finite.
fn cell(v: f64) -> String {
    if v.is_finite() {
        v.to_string()
    } else {
        String::new()
    }
}

/// `viscosity_trend.csv` (and `pairs.csv` when `reference` names a curve of `curves`),
/// each with its provenance; returns the trends for the terminal. Files are rewritten only
/// when their bytes change.
pub fn write(
    out: &Path,
    curves: &[BinderCurve],
    reference: Option<&str>,
    summary_sha256: &str,
) -> Result<Vec<Trend>> {
    let all = trends(curves);
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "quantity",
        "binders",
        "eta_fl_min_pa_s",
        "eta_fl_max_pa_s",
        "coefficient_per_pa_s",
        "stderr_per_pa_s",
        "dof",
        "t_975",
        "change_over_eta_fl_range",
        "verdict",
        "paper_finding",
        "agrees_with_paper",
    ])?;
    for t in &all {
        w.write_record([
            t.quantity.to_string(),
            t.binders.to_string(),
            cell(t.eta_fl_min_pa_s),
            cell(t.eta_fl_max_pa_s),
            cell(t.coefficient_per_pa_s),
            cell(t.stderr_per_pa_s),
            t.dof.to_string(),
            cell(t.t_975),
            cell(t.change_over_range()),
            t.verdict.label().to_string(),
            PAPER_FINDING.to_string(),
            t.verdict.agrees_with_paper().to_string(),
        ])?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    write_with_provenance(
        &out.join("viscosity_trend.csv"),
        &bytes,
        summary_sha256,
        "ordinary least squares of each quantity (summary.csv's column) on eta_fl over the \
         finished binders; stderr from the binders' scatter about the line (n - 2 dof), so it \
         carries each run's realisation noise; verdict: |coefficient| > t_975(dof) x stderr",
    )?;
    if let Some(r) = reference.and_then(|r| curves.iter().find(|c| c.name == r)) {
        let bytes = pairs_csv(curves, r)?;
        write_with_provenance(
            &out.join("pairs.csv"),
            &bytes,
            summary_sha256,
            "each binder minus the filling binder (levers.filling_binder) on the same \
             specimen: phi_coarse at the gyrations both logged; the slope difference's stderr \
             combines the two curves' residual errors and is a lower bound (it does not carry \
             the divergence of two chaotic runs)",
        )?;
    }
    Ok(all)
}

fn pairs_csv(curves: &[BinderCurve], r: &BinderCurve) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "binder",
        "eta_fl_pa_s",
        "reference_binder",
        "reference_eta_fl_pa_s",
        "common_gyrations",
        "d_phi_coarse_last",
        "d_phi_coarse_min",
        "d_phi_coarse_max",
        "d_phi_coarse_sign_changes",
        "d_phi_coarse_slope_per_decade",
        "d_phi_coarse_slope_stderr_residuals",
    ])?;
    for c in curves.iter().filter(|c| c.name != r.name) {
        let Some(p) = crate::curve::paired(&c.rows, &r.rows) else {
            continue;
        };
        let (ds, dse) = match (c.slope, r.slope) {
            (Some((a, sa)), Some((b, sb))) => (a - b, (sa * sa + sb * sb).sqrt()),
            _ => (f64::NAN, f64::NAN),
        };
        w.write_record([
            c.name.clone(),
            c.eta_fl_pa_s.to_string(),
            r.name.clone(),
            r.eta_fl_pa_s.to_string(),
            p.common_gyrations.to_string(),
            cell(p.last),
            cell(p.min),
            cell(p.max),
            p.sign_changes.to_string(),
            cell(ds),
            cell(dse),
        ])?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// `path` and `<stem>.provenance.json` beside it, unless `path` already holds `bytes` and
/// its provenance names this summary.
fn write_with_provenance(
    path: &Path,
    bytes: &[u8],
    summary_sha256: &str,
    method: &str,
) -> Result<()> {
    let prov_path = path.with_extension("provenance.json");
    if crate::record::holds(path, bytes, &prov_path, |r| {
        r.summary_csv_sha256.as_deref() == Some(summary_sha256)
    }) {
        return Ok(());
    }
    atomic_write(path, bytes)?;
    let prov = crate::provenance::TrendProvenance {
        origin: stage::provenance::Origin::now(crate::CODE_VERSION),
        summary_csv_sha256: summary_sha256.to_string(),
        csv_sha256: sha256_bytes(bytes),
        paper_finding: PAPER_FINDING.to_string(),
        method: method.to_string(),
    };
    stage::provenance::write(&prov_path, &prov)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(name: &str, eta: f64, phis: &[f64], slope: Option<(f64, f64)>) -> BinderCurve {
        BinderCurve {
            name: name.into(),
            eta_fl_pa_s: eta,
            rows: phis
                .iter()
                .enumerate()
                .map(|(k, &p)| GyrationRow {
                    gyration: k as u32 + 1,
                    phi_coarse: p,
                    ..GyrationRow::default()
                })
                .collect(),
            slope,
        }
    }

    /// Slopes rising with eta_fl by 10 per Pa s, scatter +-0.01: resolved, faster.
    #[test]
    fn a_clear_rise_is_faster_and_agrees_with_the_paper() {
        let eta = [0.24, 0.25, 0.27, 0.29, 0.33];
        let y: Vec<f64> = eta
            .iter()
            .enumerate()
            .map(|(k, e)| 1.0 + 10.0 * e + if k % 2 == 0 { 0.01 } else { -0.01 })
            .collect();
        let t = trend("q", &eta, &y);
        assert_eq!(t.verdict, Verdict::Faster);
        assert_eq!(t.verdict.agrees_with_paper(), "yes");
        assert!((t.coefficient_per_pa_s - 10.0).abs() < 3.0 * t.stderr_per_pa_s);
        assert_eq!(t.dof, 3);
        assert!((t.t_975 - 3.1824).abs() < 1e-4, "t_975(3) = {}", t.t_975);
        let falling: Vec<f64> = y.iter().map(|v| -v).collect();
        assert_eq!(trend("q", &eta, &falling).verdict, Verdict::Slower);
    }

    /// Scatter as large as the rise: within t_975 standard errors, so not resolved.
    #[test]
    fn scatter_larger_than_the_rise_is_not_resolved() {
        let eta = [0.24, 0.25, 0.27, 0.29, 0.33];
        let y = [2.0, 1.6, 2.3, 1.7, 2.1];
        let t = trend("q", &eta, &y);
        assert!(t.coefficient_per_pa_s.abs() <= t.t_975 * t.stderr_per_pa_s);
        assert_eq!(t.verdict, Verdict::NotResolved);
        assert_eq!(t.verdict.agrees_with_paper(), "undecided");
    }

    #[test]
    fn two_binders_or_one_viscosity_give_no_line() {
        assert_eq!(
            trend("q", &[0.24, 0.25], &[2.0, 1.9]).verdict,
            Verdict::TooFewBinders
        );
        let same = trend("q", &[0.24, 0.24, 0.24], &[2.0, 1.9, 2.1]);
        assert_eq!(same.verdict, Verdict::TooFewBinders);
        assert!(same.coefficient_per_pa_s.is_nan());
    }

    /// The files: one trend row per quantity, one pair row per non-reference binder with
    /// the reference's rows subtracted at common gyrations; rewriting the same bytes is a
    /// no-op (the provenance keeps its time-free content).
    #[test]
    fn files_hold_the_trends_and_the_pairs() {
        let dir = tempfile::tempdir().unwrap();
        let curves = vec![
            curve("a", 0.24, &[0.60, 0.61, 0.62], Some((2.0, 0.03))),
            curve("b", 0.25, &[0.601, 0.609, 0.6205], Some((1.9, 0.04))),
            curve("c", 0.33, &[0.60, 0.612], Some((2.2, 0.05))),
        ];
        let t = write(dir.path(), &curves, Some("a"), "abc").unwrap();
        assert_eq!(t.len(), 2);
        let trend_csv = std::fs::read_to_string(dir.path().join("viscosity_trend.csv")).unwrap();
        assert_eq!(trend_csv.lines().count(), 3, "{trend_csv}");
        assert!(trend_csv.contains("phi_coarse_slope_per_decade,3,0.24,0.33,"));
        let pairs = std::fs::read_to_string(dir.path().join("pairs.csv")).unwrap();
        let rows: Vec<&str> = pairs.lines().collect();
        assert_eq!(rows.len(), 3, "{pairs}");
        // b - a: +0.001, -0.001, +0.0005 -> two sign changes; slope -0.1 +- 0.05.
        let b: Vec<&str> = rows[1].split(',').collect();
        assert_eq!((b[0], b[2], b[4], b[8]), ("b", "a", "3", "2"));
        assert!((b[5].parse::<f64>().unwrap() - 0.0005).abs() < 1e-12);
        assert!((b[9].parse::<f64>().unwrap() + 0.1).abs() < 1e-12);
        assert!((b[10].parse::<f64>().unwrap() - 0.05).abs() < 1e-12);
        // c has two gyrations in common with a.
        assert!(rows[2].starts_with("c,0.33,a,0.24,2,"));
        let prov = dir.path().join("pairs.provenance.json");
        assert!(std::fs::read_to_string(&prov)
            .unwrap()
            .contains("\"summary_csv_sha256\": \"abc\""));
        // The same trend from another summary: the provenance names the new one.
        write(dir.path(), &curves, Some("a"), "def").unwrap();
        let again = std::fs::read_to_string(&prov).unwrap();
        assert!(again.contains("\"summary_csv_sha256\": \"def\""), "{again}");
        // No reference curve: no pairs file is written.
        let other = tempfile::tempdir().unwrap();
        write(other.path(), &curves, Some("zz"), "abc").unwrap();
        assert!(!other.path().join("pairs.csv").exists());
    }
}
