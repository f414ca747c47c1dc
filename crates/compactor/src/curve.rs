//! Compaction-curve summaries (issue 6): the compaction slope, a least-squares line of the
//! density measure (phi_coarse) against log10 N with its standard error.
use crate::record::GyrationRow;

/// (slope per decade of N, its standard error, intercept at N = 1); None below 3 points.
pub fn slope(gyrations: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let x: Vec<f64> = gyrations.iter().map(|g| g.log10()).collect();
    stage::stats::line_fit(&x, y).map(|f| (f.slope, f.slope_stderr, f.intercept))
}

/// Paired difference of phi_coarse, this binder minus the filling binder, over the
/// gyrations both have logged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedDifference {
    pub common_gyrations: u32,
    pub last: f64,
    pub min: f64,
    pub max: f64,
    /// How often the difference changed sign between consecutive common gyrations (zeros
    /// skipped): a chaotic divergence crosses zero, a binder effect settles on one side.
    pub sign_changes: u32,
}

/// phi_coarse of `rows` minus `reference`'s at each gyration both have.
pub fn paired(rows: &[GyrationRow], reference: &[GyrationRow]) -> Option<PairedDifference> {
    let diffs: Vec<f64> = rows
        .iter()
        .filter_map(|r| {
            reference
                .iter()
                .find(|q| q.gyration == r.gyration)
                .map(|q| r.phi_coarse - q.phi_coarse)
        })
        .collect();
    let last = *diffs.last()?;
    let signs: Vec<bool> = diffs
        .iter()
        .filter(|d| **d != 0.0)
        .map(|d| *d > 0.0)
        .collect();
    Some(PairedDifference {
        sign_changes: signs.windows(2).filter(|w| w[0] != w[1]).count() as u32,
        common_gyrations: diffs.len() as u32,
        last,
        min: diffs.iter().copied().fold(f64::INFINITY, f64::min),
        max: diffs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An exact line in log10 N: slope and intercept back with zero error.
    #[test]
    fn exact_log_line_is_recovered() {
        let g: Vec<f64> = (1..=100).map(|k| k as f64).collect();
        let y: Vec<f64> = g.iter().map(|n| 0.60 + 0.011 * n.log10()).collect();
        let (b, se, a) = slope(&g, &y).unwrap();
        assert!((b - 0.011).abs() < 1e-14 && se < 1e-12 && (a - 0.60).abs() < 1e-13);
    }

    /// Noise of known size: the standard error matches sigma / sqrt(Sxx) on average.
    #[test]
    fn standard_error_of_a_noisy_line() {
        let g: Vec<f64> = (1..=200).map(|k| k as f64).collect();
        // Deterministic +-0.1 alternating noise: residual variance 0.01 (about).
        let y: Vec<f64> = g
            .iter()
            .enumerate()
            .map(|(k, n)| 90.0 + 4.0 * n.log10() + if k % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let (b, se, _) = slope(&g, &y).unwrap();
        let x: Vec<f64> = g.iter().map(|n| n.log10()).collect();
        let xm = x.iter().sum::<f64>() / x.len() as f64;
        let sxx: f64 = x.iter().map(|v| (v - xm).powi(2)).sum();
        assert!((b - 4.0).abs() < 3.0 * se, "{b} +- {se}");
        assert!((se / (0.1 / sxx.sqrt()) - 1.0).abs() < 0.05, "{se}");
    }
}
