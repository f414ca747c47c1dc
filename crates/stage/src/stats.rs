//! Small statistics shared by the analysis code of every stage: the one straight-line
//! least-squares fit (with the slope's standard error) and Student's t quantile for a 95 %
//! two-sided test. The quantile comes from statrs (the inverse of the t distribution's
//! CDF, exact at every degree of freedom); the line fit is a dozen lines, written here so
//! that every stage fits lines the same way.
use statrs::distribution::{ContinuousCDF, StudentsT};

/// The two-sided 95 % Student t quantile (the 0.975 point of the t distribution) for `dof`
/// degrees of freedom; dof 0 has none, and gets the dof 1 value.
pub fn t975(dof: usize) -> f64 {
    StudentsT::new(0.0, 1.0, dof.max(1) as f64)
        .expect("a t distribution with location 0, scale 1 and dof >= 1")
        .inverse_cdf(0.975)
}

/// A least-squares line y = intercept + slope x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    pub slope: f64,
    /// Standard error of the slope from the residuals (n - 2 degrees of freedom).
    pub slope_stderr: f64,
    pub intercept: f64,
    /// Degrees of freedom of the residuals, n - 2.
    pub dof: usize,
}

/// Ordinary least squares of `y` on `x`; None below 3 points, for unequal lengths, or when
/// the x values are all equal.
pub fn line_fit(x: &[f64], y: &[f64]) -> Option<LineFit> {
    let n = x.len();
    if n < 3 || n != y.len() {
        return None;
    }
    let xm = x.iter().sum::<f64>() / n as f64;
    let ym = y.iter().sum::<f64>() / n as f64;
    let sxx: f64 = x.iter().map(|v| (v - xm).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = x
        .iter()
        .zip(y)
        .map(|(a, v)| (a - xm) * (v - ym))
        .sum::<f64>()
        / sxx;
    let a = ym - b * xm;
    let rss: f64 = x.iter().zip(y).map(|(u, v)| (v - a - b * u).powi(2)).sum();
    Some(LineFit {
        slope: b,
        slope_stderr: (rss / (n - 2) as f64 / sxx).sqrt(),
        intercept: a,
        dof: n - 2,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the printed table (e.g. NIST/SEMATECH e-Handbook, Table 1.3.6.7.2), 4
    /// decimals: the table's own precision. Past 10 dof, where an earlier table stopped
    /// and returned 1.96 (intervals 5-12 % too narrow).
    #[test]
    fn t_quantiles_match_the_printed_table() {
        for (dof, t) in [
            (1, 12.7062),
            (2, 4.3027),
            (7, 2.3646),
            (10, 2.2281),
            (11, 2.2010),
            (20, 2.0860),
            (100, 1.9840),
        ] {
            assert!(
                (t975(dof) - t).abs() < 6e-5,
                "dof {dof}: {} vs {t}",
                t975(dof)
            );
        }
        assert_eq!(t975(0), t975(1));
    }

    #[test]
    fn exact_line_is_recovered_with_zero_error() {
        let x = [0.1, 0.5, 0.7, 2.0];
        let y: Vec<f64> = x.iter().map(|v| 3.0 - 2.0 * v).collect();
        let f = line_fit(&x, &y).unwrap();
        assert!((f.slope + 2.0).abs() < 1e-12 && (f.intercept - 3.0).abs() < 1e-12);
        assert!(f.slope_stderr < 1e-12);
        assert_eq!(f.dof, 2);
    }

    /// Three points off the line y = x by +e, -2e, +e: slope 1 exactly (the residuals are
    /// orthogonal to x - mean), and se^2 = (6 e^2 / 1) / sxx with sxx = 2.
    #[test]
    fn standard_error_from_the_residuals() {
        let e = 0.01;
        let f = line_fit(&[0.0, 1.0, 2.0], &[e, 1.0 - 2.0 * e, 2.0 + e]).unwrap();
        assert!((f.slope - 1.0).abs() < 1e-12);
        assert!((f.slope_stderr - (6.0 * e * e / 2.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn degenerate_inputs_give_none() {
        assert!(line_fit(&[1.0, 2.0], &[1.0, 2.0]).is_none());
        assert!(line_fit(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_none());
        assert!(line_fit(&[1.0, 2.0, 3.0], &[1.0, 2.0]).is_none());
    }
}
