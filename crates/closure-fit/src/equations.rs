//! The three regressions of the paper's rheology as least-squares problems.
//!
//! - Eq. 8, mu_eff(K) = mu_1 + (mu_2 - mu_1) / (1 + sqrt(K_0 / K)), weights 1/mu_se^2;
//!   bounds 0 < mu_1 < mu_2, K_0 > 0 via mu_1 = e^t0, mu_2 = mu_1 + e^t1, K_0 = e^t2.
//! - Eq. 9, phi(K) = phi_m / (1 + b sqrt(K)), weights 1/phi_se^2; 0 < phi_m < 1 (logistic),
//!   b > 0.
//! - Eq. 10, mu_eff / K = (phi_m - phi)^(-n) / A, fitted in logs (the data span decades):
//!   ln(mu/K) = -n ln(phi_m - phi) - ln A with phi_m from Eq. 9 held fixed, and the
//!   effective variance (mu_se/mu)^2 + (n phi_se / (phi_m - phi))^2 (the error of phi
//!   enters through the slope). A, n > 0. The errors of I and J (hence K) are not reported
//!   by the shear cell and are not propagated.
use crate::least_squares::Problem;

/// (x, y, standard error of y).
pub type Obs = Vec<(f64, f64, f64)>;

fn logistic(t: f64) -> f64 {
    1.0 / (1.0 + (-t).exp())
}

fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

/// Median of a non-empty slice (copied and sorted).
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

pub struct Eq8 {
    /// (K, mu_eff, mu_eff_stderr)
    pub obs: Obs,
    /// K_0 held at this value (then only mu_1 and mu_2 are parameters).
    pub k_0_held: Option<f64>,
}

impl Eq8 {
    /// (mu_1, mu_2, K_0) from the parameter vector, held or not.
    fn full(&self, p: &[f64]) -> (f64, f64, f64) {
        (p[0], p[1], self.k_0_held.unwrap_or_else(|| p[2]))
    }
}

impl Problem for Eq8 {
    fn equation(&self) -> &'static str {
        "eq8"
    }
    fn names(&self) -> Vec<&'static str> {
        match self.k_0_held {
            None => vec!["mu_1", "mu_2", "k_0"],
            Some(_) => vec!["mu_1", "mu_2"],
        }
    }
    fn points(&self) -> usize {
        self.obs.len()
    }
    fn physical(&self, t: &[f64]) -> Vec<f64> {
        let mu_1 = t[0].exp();
        let mut p = vec![mu_1, mu_1 + t[1].exp()];
        if self.k_0_held.is_none() {
            p.push(t[2].exp());
        }
        p
    }
    fn theta(&self, p: &[f64]) -> Vec<f64> {
        let mut t = vec![p[0].ln(), (p[1] - p[0]).ln()];
        if self.k_0_held.is_none() {
            t.push(p[2].ln());
        }
        t
    }
    fn point(&self, i: usize, p: &[f64]) -> (f64, f64, f64) {
        let (k, y, s) = self.obs[i];
        let (mu_1, mu_2, k_0) = self.full(p);
        (y, mu_1 + (mu_2 - mu_1) / (1.0 + (k_0 / k).sqrt()), s)
    }
    /// mu_1 from the low-K quarter, mu_2 above the largest mu, K_0 where mu crosses the
    /// midpoint (the largest K if it never does).
    fn start(&self) -> Vec<f64> {
        let mut o = self.obs.clone();
        o.sort_by(|a, b| a.0.total_cmp(&b.0));
        let q = (o.len() / 4).max(1);
        let mu_1 = (0.95 * o[..q].iter().map(|p| p.1).sum::<f64>() / q as f64).max(1e-3);
        let mu_max = o.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let mu_2 = (1.2 * mu_max).max(mu_1 + 0.05);
        let mid = 0.5 * (mu_1 + mu_2);
        let k_0 = o
            .iter()
            .find(|p| p.1 >= mid)
            .map_or(o[o.len() - 1].0, |p| p.0);
        match self.k_0_held {
            None => vec![mu_1, mu_2, k_0],
            // Held K_0: mu_2 from the highest point, mu(K) = mu_1 + (mu_2 - mu_1) x,
            // x = 1 / (1 + sqrt(K_0 / K)).
            Some(k0) => {
                let top = o[o.len() - 1];
                let x = 1.0 / (1.0 + (k0 / top.0).sqrt());
                vec![mu_1, (mu_1 + (top.1 - mu_1) / x).max(mu_1 + 0.05)]
            }
        }
    }
}

pub struct Eq9 {
    /// (K, phi, phi_stderr)
    pub obs: Obs,
}

impl Problem for Eq9 {
    fn equation(&self) -> &'static str {
        "eq9"
    }
    fn names(&self) -> Vec<&'static str> {
        vec!["phi_m", "b"]
    }
    fn points(&self) -> usize {
        self.obs.len()
    }
    fn physical(&self, t: &[f64]) -> Vec<f64> {
        vec![logistic(t[0]), t[1].exp()]
    }
    fn theta(&self, p: &[f64]) -> Vec<f64> {
        vec![logit(p[0]), p[1].ln()]
    }
    fn point(&self, i: usize, p: &[f64]) -> (f64, f64, f64) {
        let (k, y, s) = self.obs[i];
        (y, p[0] / (1.0 + p[1] * k.sqrt()), s)
    }
    fn start(&self) -> Vec<f64> {
        let phi_max = self.obs.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let phi_m = (1.01 * phi_max).min(0.99);
        let bs: Vec<f64> = self
            .obs
            .iter()
            .filter(|p| p.0 > 0.0 && p.1 < phi_m)
            .map(|p| (phi_m / p.1 - 1.0) / p.0.sqrt())
            .collect();
        let b = if bs.is_empty() {
            0.4
        } else {
            median(&bs).max(1e-3)
        };
        vec![phi_m, b]
    }
}

pub struct Eq10 {
    /// phi_m from Eq. 9, held fixed.
    pub phi_m: f64,
    /// Per point: (phi, phi_stderr, mu_eff / K, relative error of mu_eff).
    pub obs: Vec<(f64, f64, f64, f64)>,
}

impl Problem for Eq10 {
    fn equation(&self) -> &'static str {
        "eq10"
    }
    fn names(&self) -> Vec<&'static str> {
        vec!["a_prefactor", "n"]
    }
    fn points(&self) -> usize {
        self.obs.len()
    }
    fn physical(&self, t: &[f64]) -> Vec<f64> {
        vec![t[0].exp(), t[1].exp()]
    }
    fn theta(&self, p: &[f64]) -> Vec<f64> {
        vec![p[0].ln(), p[1].ln()]
    }
    fn point(&self, i: usize, p: &[f64]) -> (f64, f64, f64) {
        let (phi, phi_se, f, rel) = self.obs[i];
        let gap = self.phi_m - phi;
        let s = (rel * rel + (p[1] * phi_se / gap).powi(2)).sqrt();
        (f.ln(), -p[1] * gap.ln() - p[0].ln(), s)
    }
    /// Unweighted straight line of ln(mu/K) against ln(phi_m - phi).
    fn start(&self) -> Vec<f64> {
        let xs: Vec<f64> = self.obs.iter().map(|o| (self.phi_m - o.0).ln()).collect();
        let ys: Vec<f64> = self.obs.iter().map(|o| o.2.ln()).collect();
        let n = xs.len() as f64;
        let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
        // The shared line fit; none (fewer than 3 points, or one phi) starts at n = 2.5.
        let slope = stage::stats::line_fit(&xs, &ys).map_or(-2.5, |f| f.slope);
        let n_exp = if slope < -1e-3 { -slope } else { 2.5 };
        let ln_a = -(my + n_exp * mx);
        vec![ln_a.exp(), n_exp]
    }
}
