//! The whole regression: K from the data (fixed a, or a by best collapse), Eqs. 8, 9 and 10,
//! validity ranges, optional seeded bootstrap. Deterministic: the same data and options give
//! bit-identical results (single-threaded, fixed order), which is what `audit` relies on.
use crate::equations::{Eq10, Eq8, Eq9};
use crate::least_squares::{fit, FitResult};
use crate::sweep_data::{DataPoint, SweepData};
use crate::{FitError, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;
use gsr::closure_file::{AMode, Bootstrap, DroppedPoint, FitOptions, Range, Validity};
use gsr::GsrParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Bounds of a when fitted by collapse (log-uniform search).
pub const A_RANGE: (f64, f64) = (1e-4, 10.0);

#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub params: GsrParams,
    pub standard_errors: GsrParams,
    pub eq8: FitResult,
    pub eq9: FitResult,
    pub eq10: FitResult,
    /// Points dropped from the Eq. 10 fit only (phi >= phi_m).
    pub dropped_eq10: Vec<DroppedPoint>,
    pub validity: Validity,
    pub bootstrap: Option<Bootstrap>,
    /// Combined chi^2 of Eqs. 8 + 9 against a, when a was fitted (for the record).
    pub a_chi2: Option<f64>,
}

fn eq8_of(points: &[DataPoint], a: f64, k_0_held: Option<f64>) -> Eq8 {
    Eq8 {
        obs: points
            .iter()
            .map(|p| (p.k(a), p.mu_eff, p.mu_eff_stderr))
            .collect(),
        k_0_held,
    }
}

/// Eq. 8, with a held K_0 appended to `params` (standard error 0) so every consumer reads
/// (mu_1, mu_2, k_0); `names`, `covariance` and `dof` stay those of the fitted parameters.
fn fit_eq8(points: &[DataPoint], a: f64, k_0_held: Option<f64>) -> Result<FitResult> {
    let mut r = fit(&eq8_of(points, a, k_0_held))?;
    if let Some(k0) = k_0_held {
        r.params.push(k0);
        r.standard_errors.push(0.0);
    }
    Ok(r)
}

fn eq9_of(points: &[DataPoint], a: f64) -> Eq9 {
    Eq9 {
        obs: points
            .iter()
            .map(|p| (p.k(a), p.phi, p.phi_stderr))
            .collect(),
    }
}

/// Eq. 10 data: the points below phi_m, and the ones left out with their reason.
fn eq10_of(points: &[DataPoint], a: f64, phi_m: f64) -> (Eq10, Vec<usize>) {
    let mut obs = Vec::new();
    let mut out = Vec::new();
    for (i, p) in points.iter().enumerate() {
        if p.phi < phi_m {
            obs.push((
                p.phi,
                p.phi_stderr,
                p.mu_eff / p.k(a),
                p.mu_eff_stderr / p.mu_eff,
            ));
        } else {
            out.push(i);
        }
    }
    (Eq10 { phi_m, obs }, out)
}

/// The three fits at a given a.
fn fits_at(
    points: &[DataPoint],
    a: f64,
    k_0_held: Option<f64>,
) -> Result<(FitResult, FitResult, FitResult, Vec<usize>)> {
    let eq8 = fit_eq8(points, a, k_0_held)?;
    let eq9 = fit(&eq9_of(points, a))?;
    let (pb10, left_out) = eq10_of(points, a, eq9.params[0]);
    let eq10 = fit(&pb10)?;
    Ok((eq8, eq9, eq10, left_out))
}

struct CollapseCost<'a>(&'a [DataPoint], Option<f64>);

impl CostFunction for CollapseCost<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, ln_a: &f64) -> std::result::Result<f64, argmin::core::Error> {
        let a = ln_a.exp();
        Ok(
            match (fit(&eq8_of(self.0, a, self.1)), fit(&eq9_of(self.0, a))) {
                (Ok(m), Ok(p)) => m.chi2 + p.chi2,
                _ => f64::MAX,
            },
        )
    }
}

/// a by the best collapse: the a minimising chi^2(Eq. 8) + chi^2(Eq. 9), with the standard
/// error from the curvature of that profile (scaled by its residual variance).
fn collapse_a(points: &[DataPoint], k_0_held: Option<f64>) -> Result<(f64, f64, f64)> {
    let cost = CollapseCost(points, k_0_held);
    let (lo, hi) = (A_RANGE.0.ln(), A_RANGE.1.ln());
    let solver = BrentOpt::new(lo, hi).set_tolerance(1e-10, 1e-12);
    let res = Executor::new(CollapseCost(points, k_0_held), solver)
        .configure(|s| s.max_iters(200))
        .run()
        .map_err(|e| FitError::NotConverged {
            equation: "a (collapse)".into(),
            detail: e.to_string(),
        })?;
    let u = *res.state().get_best_param().unwrap_or(&0.03f64.ln());
    let c0 = res.state().get_best_cost();
    if c0 >= f64::MAX || c0.is_nan() || (u - lo).abs() < 1e-6 || (hi - u).abs() < 1e-6 {
        return Err(FitError::NotConverged {
            equation: "a (collapse)".into(),
            detail: format!(
                "best collapse at the search bound a = {:.3e} (allowed {:.0e}..{:.0e})",
                u.exp(),
                A_RANGE.0,
                A_RANGE.1
            ),
        });
    }
    let h = 1e-3;
    let cp = cost.cost(&(u + h)).unwrap_or(f64::MAX);
    let cm = cost.cost(&(u - h)).unwrap_or(f64::MAX);
    let curv = (cp - 2.0 * c0 + cm) / (h * h);
    let dof = (2 * points.len()).saturating_sub(6).max(1) as f64;
    let se_u = if curv > 0.0 {
        (2.0 * (c0 / dof) / curv).sqrt()
    } else {
        f64::INFINITY
    };
    let a = u.exp();
    Ok((a, a * se_u, c0))
}

fn to_params(
    eq8: &FitResult,
    eq9: &FitResult,
    eq10: &FitResult,
    a: f64,
    pick: impl Fn(&FitResult, usize) -> f64,
) -> GsrParams {
    GsrParams {
        mu_1: pick(eq8, 0),
        mu_2: pick(eq8, 1),
        k_0: pick(eq8, 2),
        phi_m: pick(eq9, 0),
        b: pick(eq9, 1),
        big_a: pick(eq10, 0),
        n: pick(eq10, 1),
        a,
    }
}

/// Point estimates only (used by the bootstrap).
fn estimate(points: &[DataPoint], opts: &FitOptions) -> Result<GsrParams> {
    let a = match opts.a_mode {
        AMode::Fixed => opts.a_fixed,
        AMode::Collapse => collapse_a(points, opts.k_0_held)?.0,
    };
    let (e8, e9, e10, _) = fits_at(points, a, opts.k_0_held)?;
    Ok(to_params(&e8, &e9, &e10, a, |f, k| f.params[k]))
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

fn bootstrap(points: &[DataPoint], opts: &FitOptions) -> Option<Bootstrap> {
    if opts.bootstrap_samples == 0 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut draws: Vec<[f64; 8]> = Vec::new();
    let mut failed = 0;
    for _ in 0..opts.bootstrap_samples {
        let sample: Vec<DataPoint> = (0..points.len())
            .map(|_| points[rng.random_range(0..points.len())].clone())
            .collect();
        match estimate(&sample, opts) {
            Ok(p) => draws.push(p.named().map(|(v, _)| v)),
            Err(_) => failed += 1,
        }
    }
    if draws.len() < 2 {
        return None;
    }
    let column = |k: usize| {
        let mut c: Vec<f64> = draws.iter().map(|d| d[k]).collect();
        c.sort_by(f64::total_cmp);
        c
    };
    let pct = |q: f64| {
        let v: Vec<f64> = (0..8).map(|k| percentile(&column(k), q)).collect();
        GsrParams {
            mu_1: v[0],
            mu_2: v[1],
            k_0: v[2],
            phi_m: v[3],
            b: v[4],
            n: v[5],
            big_a: v[6],
            a: v[7],
        }
    };
    Some(Bootstrap {
        samples: opts.bootstrap_samples,
        failed,
        ci95_low: pct(0.025),
        ci95_high: pct(0.975),
    })
}

fn range(points: &[DataPoint], f: impl Fn(&DataPoint) -> f64) -> Range {
    points.iter().fold(
        Range {
            min: f64::MAX,
            max: f64::MIN,
        },
        |r, p| Range {
            min: r.min.min(f(p)),
            max: r.max.max(f(p)),
        },
    )
}

/// Fit everything, or refuse with the reason.
pub fn run(data: &SweepData, opts: &FitOptions) -> Result<Outcome> {
    let points = &data.points;
    let eq8_parameters = if opts.k_0_held.is_some() { 2 } else { 3 };
    if points.len() <= eq8_parameters {
        return Err(FitError::Refused(format!(
            "{} usable points ({} dropped: not steady or failed); Eq. 8 has {eq8_parameters} parameters and needs at least {}",
            points.len(),
            data.dropped.len(),
            eq8_parameters + 1
        )));
    }
    if !(opts.a_fixed.is_finite() && opts.a_fixed >= 0.0) {
        return Err(FitError::Refused(format!(
            "a = {} must be finite and >= 0",
            opts.a_fixed
        )));
    }
    let Range {
        min: k_lo,
        max: k_hi,
    } = range(points, |p| p.k(opts.a_fixed));
    if !(k_lo > 0.0 && k_hi / k_lo >= 10.0) {
        return Err(FitError::Refused(format!(
            "the data span K = {k_lo:.3e}..{k_hi:.3e}, less than a decade; Eqs. 8-10 cannot be fitted on it"
        )));
    }
    let (a, se_a, a_chi2) = match opts.a_mode {
        AMode::Fixed => (opts.a_fixed, 0.0, None),
        AMode::Collapse => {
            let (a, se, c) = collapse_a(points, opts.k_0_held)?;
            (a, se, Some(c))
        }
    };
    let (eq8, eq9, eq10, left_out) = fits_at(points, a, opts.k_0_held)?;
    let params = to_params(&eq8, &eq9, &eq10, a, |f, k| f.params[k]);
    params
        .validate("fit")
        .map_err(|e| FitError::Refused(format!("fitted parameters are not admissible: {e}")))?;
    let standard_errors = to_params(&eq8, &eq9, &eq10, se_a, |f, k| f.standard_errors[k]);
    let dropped_eq10 = left_out
        .iter()
        .map(|&i| DroppedPoint {
            file: data.files[points[i].file].path.display().to_string(),
            point_id: points[i].point_id.clone(),
            fits: "eq10".into(),
            reason: format!(
                "phi = {:.5} >= phi_m = {:.5}: (phi_m - phi)^(-n) undefined",
                points[i].phi, eq9.params[0]
            ),
        })
        .collect();
    let validity = Validity {
        k: range(points, |p| p.k(a)),
        phi: range(points, |p| p.phi),
        inertial_number: range(points, |p| p.inertial_number),
        viscous_number: range(points, |p| p.viscous_number),
        basis: format!(
            "min and max over the {} data points used in the fit",
            points.len()
        ),
    };
    Ok(Outcome {
        params,
        standard_errors,
        eq8,
        eq9,
        eq10,
        dropped_eq10,
        validity,
        bootstrap: bootstrap(points, opts),
        a_chi2,
    })
}
