//! Compaction-curve summaries (issue 6): the compaction slope, a least-squares line of
//! %Gmm against log10 N with its standard error, and the gyrations to reach given densities.
/// (slope per decade of N, its standard error, intercept at N = 1); None below 3 points.
pub fn slope(gyrations: &[f64], gmm: &[f64]) -> Option<(f64, f64, f64)> {
    let x: Vec<f64> = gyrations.iter().map(|g| g.log10()).collect();
    dem::stats::line_fit(&x, gmm).map(|f| (f.slope, f.slope_stderr, f.intercept))
}

/// First gyration count at which the curve reaches `target` %Gmm, interpolated linearly in
/// log10 N between logged gyrations; None if never reached (or reached at the first row).
pub fn gyrations_to(gyrations: &[f64], gmm: &[f64], target: f64) -> Option<f64> {
    for k in 1..gyrations.len() {
        let (g0, g1, y0, y1) = (gyrations[k - 1], gyrations[k], gmm[k - 1], gmm[k]);
        if y0 < target && y1 >= target {
            let t = (target - y0) / (y1 - y0);
            return Some(10f64.powf(g0.log10() + t * (g1.log10() - g0.log10())));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An exact line in log10 N: slope and intercept back with zero error.
    #[test]
    fn exact_log_line_is_recovered() {
        let g: Vec<f64> = (1..=100).map(|k| k as f64).collect();
        let y: Vec<f64> = g.iter().map(|n| 85.0 + 5.5 * n.log10()).collect();
        let (b, se, a) = slope(&g, &y).unwrap();
        assert!((b - 5.5).abs() < 1e-12 && se < 1e-10 && (a - 85.0).abs() < 1e-11);
        // 96 % at 10^(11/5.5) = 100 gyrations; 89 % at 10^(4/5.5) = 5.34.
        assert!((gyrations_to(&g, &y, 96.0).unwrap() - 100.0).abs() < 1e-9);
        assert!((gyrations_to(&g, &y, 89.0).unwrap() - 10f64.powf(4.0 / 5.5)).abs() < 0.1);
        assert!(gyrations_to(&g, &y, 99.0).is_none());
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
