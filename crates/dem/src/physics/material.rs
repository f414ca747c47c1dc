//! Materials (paper Table 1) and the per-pair constants of the Hertz-Mindlin-Tsuji law.
//!
//! Pair moduli for unlike materials: 1/E* = (1-nu_a^2)/E_a + (1-nu_b^2)/E_b and
//! 1/G* = 2(2-nu_a)(1+nu_a)/E_a + 2(2-nu_b)(1+nu_b)/E_b, which reduce to DESIGN.md's
//! E* = E/(2(1-nu^2)), G* = G/(2(2-nu)) for like materials. Restitution and friction of an
//! unlike pair are the smaller of the two (the weaker surface governs); documented in README.
use serde::{Deserialize, Serialize};

/// A particle or wall material, SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    pub name: String,
    #[serde(default = "granite_density")]
    pub density_kg_m3: f64,
    #[serde(default = "granite_modulus")]
    pub youngs_modulus_pa: f64,
    #[serde(default = "granite_poisson")]
    pub poisson_ratio: f64,
    /// Normal coefficient of restitution e in (0, 1].
    #[serde(default = "default_restitution")]
    pub restitution: f64,
    /// Coulomb sliding friction mu_p (paper: 0.1).
    #[serde(default = "default_friction")]
    pub friction: f64,
}

fn granite_density() -> f64 {
    2650.0
}
fn granite_modulus() -> f64 {
    29.0e9
}
fn granite_poisson() -> f64 {
    0.2
}
fn default_restitution() -> f64 {
    0.5
}
fn default_friction() -> f64 {
    0.1
}

impl Material {
    /// Granite, paper Table 1, with mu_p = 0.1 and e = 0.5.
    pub fn granite() -> Self {
        Material {
            name: "granite".into(),
            density_kg_m3: granite_density(),
            youngs_modulus_pa: granite_modulus(),
            poisson_ratio: granite_poisson(),
            restitution: default_restitution(),
            friction: default_friction(),
        }
    }

    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Check every field against its physical range; `path` is the TOML path for messages.
    pub fn validate(&self, path: &str) -> crate::error::Result<()> {
        use crate::error::DemError;
        let positive = |v: f64, f: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DemError::invalid(
                    format!("{path}.{f}"),
                    format!("must be finite and > 0, got {v}"),
                ))
            }
        };
        positive(self.density_kg_m3, "density_kg_m3")?;
        positive(self.youngs_modulus_pa, "youngs_modulus_pa")?;
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(DemError::invalid(
                format!("{path}.poisson_ratio"),
                format!("must be in (-1, 0.5), got {}", self.poisson_ratio),
            ));
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return Err(DemError::invalid(
                format!("{path}.restitution"),
                format!("must be in (0, 1], got {}", self.restitution),
            ));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(DemError::invalid(
                format!("{path}.friction"),
                format!("must be finite and >= 0, got {}", self.friction),
            ));
        }
        Ok(())
    }
}

/// How the Tsuji damping coefficient alpha is derived from the restitution e.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DampingModel {
    /// Normal force clamped at >= 0 (no attraction at separation, DESIGN.md section 2);
    /// alpha solved numerically from the clamped collision so that e is reproduced.
    #[default]
    TsujiClamped,
    /// LIGGGHTS' map alpha = -sqrt(5) ln e / sqrt(ln^2 e + pi^2), dashpot may pull:
    /// used to run the peer benchmark with identical physics.
    Liggghts,
}

/// Constants of one material pair, pre-multiplied for the contact kernel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairConstants {
    /// (4/3) E*: k_n = kn_coef sqrt(R*).
    pub kn_coef: f64,
    /// 8 G*: k_t = kt_coef sqrt(R*).
    pub kt_coef: f64,
    /// alpha(e): eta_n = alpha_n sqrt(m* k_n).
    pub alpha_n: f64,
    /// alpha(e) sqrt(2/3): eta_t = alpha_t sqrt(m* k_t) (LIGGGHTS' tangential factor).
    pub alpha_t: f64,
    pub friction: f64,
    /// Clamp the normal force at zero.
    pub clamp_normal: bool,
    /// kt_coef / kn_coef, and alpha_t sqrt(kt_coef / kn_coef): let the kernel derive the
    /// tangential constants from the normal ones without another sqrt.
    pub kt_over_kn: f64,
    pub alpha_t_sqrt_ratio: f64,
}

impl PairConstants {
    pub fn new(a: &Material, b: &Material, model: DampingModel) -> Self {
        let e_star = 1.0
            / ((1.0 - a.poisson_ratio.powi(2)) / a.youngs_modulus_pa
                + (1.0 - b.poisson_ratio.powi(2)) / b.youngs_modulus_pa);
        let g_star = 1.0
            / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus_pa
                + 2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus_pa);
        let e = a.restitution.min(b.restitution);
        let alpha = match model {
            DampingModel::TsujiClamped => alpha_clamped(e),
            DampingModel::Liggghts => alpha_liggghts(e),
        };
        let (kn_coef, kt_coef) = (4.0 / 3.0 * e_star, 8.0 * g_star);
        let alpha_t = alpha * (2.0f64 / 3.0).sqrt();
        PairConstants {
            kn_coef,
            kt_coef,
            alpha_n: alpha,
            alpha_t,
            friction: a.friction.min(b.friction),
            clamp_normal: model == DampingModel::TsujiClamped,
            kt_over_kn: kt_coef / kn_coef,
            alpha_t_sqrt_ratio: alpha_t * (kt_coef / kn_coef).sqrt(),
        }
    }

    /// k_n = (4/3) E* sqrt(R*) and sqrt(m* k_n) of a pair.
    #[inline]
    pub fn stiffness(&self, r_eff: f64, m_eff: f64) -> (f64, f64) {
        let kn = self.kn_coef * r_eff.sqrt();
        (kn, (m_eff * kn).sqrt())
    }

    pub fn e_star(&self) -> f64 {
        self.kn_coef * 0.75
    }
}

/// LIGGGHTS' restitution map (exact for an unclamped Tsuji dashpot).
pub fn alpha_liggghts(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let l = e.ln();
    -(5.0f64).sqrt() * l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
}

/// Restitution of the dimensionless clamped collision x'' = -max(0, x^{3/2} + alpha x^{1/4} x'),
/// x(0) = 0, x'(0) = 1. With delta^{1/4} damping e does not depend on the impact speed or the
/// scale, so this one curve serves every pair. RK4 with step 2e-4 (contact lasts ~3.2).
pub fn restitution_clamped(alpha: f64) -> f64 {
    let acc = |x: f64, v: f64| -> f64 {
        if x <= 0.0 {
            0.0
        } else {
            let f = x * x.sqrt() + alpha * x.sqrt().sqrt() * v;
            -(f.max(0.0))
        }
    };
    let h = 2e-4;
    let (mut x, mut v) = (0.0f64, 1.0f64);
    for _ in 0..2_000_000 {
        let (k1x, k1v) = (v, acc(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if x <= 0.0 && v < 0.0 {
            return -v;
        }
        if v <= 0.0 && x > 0.0 && acc(x, v) == 0.0 {
            // Coasting out at constant speed: the force is clamped to zero from here on.
            return -v;
        }
    }
    0.0
}

/// alpha(e) for the clamped dashpot, by bisection on [`restitution_clamped`] (monotone in alpha).
///
/// Memoised per process by the bits of e: one solve costs ~20 ms (about 25 collision
/// integrations) and every material pair of every scene build asked for it again, which was
/// 98% of building the example scenes (`perf` on `dem check examples/mini_gyratory.toml`).
/// The function is pure, so the cache returns the very bits a solve would.
pub fn alpha_clamped(e: f64) -> f64 {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static SOLVED: OnceLock<Mutex<HashMap<u64, f64>>> = OnceLock::new();
    // A poisoned lock still holds only finished solves.
    let cache = || {
        SOLVED
            .get_or_init(|| Mutex::new(HashMap::new()))
            .lock()
            .unwrap_or_else(|p| p.into_inner())
    };
    if let Some(&a) = cache().get(&e.to_bits()) {
        return a;
    }
    // Solved outside the lock: two threads may both solve one e, to the same bits.
    let a = solve_alpha_clamped(e);
    cache().insert(e.to_bits(), a);
    a
}

fn solve_alpha_clamped(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while restitution_clamped(hi) > e {
        hi *= 2.0;
        if hi > 1e6 {
            break;
        }
    }
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if restitution_clamped(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-7 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamped_alpha_matches_design_check_values() {
        // DESIGN.md section 2: alpha = 0.571 for e = 0.5, 0.273 for e = 0.7 (3 digits given).
        assert!(
            (alpha_clamped(0.5) - 0.571).abs() < 1.5e-3,
            "{}",
            alpha_clamped(0.5)
        );
        assert!(
            (alpha_clamped(0.7) - 0.273).abs() < 1.5e-3,
            "{}",
            alpha_clamped(0.7)
        );
    }

    #[test]
    fn memoised_alpha_is_the_solved_one() {
        for e in [0.1, 0.5, 0.9, 1.0] {
            let solved = solve_alpha_clamped(e);
            assert_eq!(alpha_clamped(e).to_bits(), solved.to_bits());
            assert_eq!(alpha_clamped(e).to_bits(), solved.to_bits(), "cached");
        }
    }

    #[test]
    fn liggghts_map_overshoots_when_clamped() {
        // DESIGN.md: LIGGGHTS' alpha with the clamp gives e = 0.55 for a target of 0.5.
        let e = restitution_clamped(alpha_liggghts(0.5));
        assert!((e - 0.55).abs() < 0.01, "{e}");
    }

    #[test]
    fn like_material_moduli_reduce_to_design_formulas() {
        let g = Material::granite();
        let pc = PairConstants::new(&g, &g, DampingModel::TsujiClamped);
        let e_star = g.youngs_modulus_pa / (2.0 * (1.0 - 0.04));
        let g_star = g.shear_modulus_pa() / (2.0 * (2.0 - 0.2));
        assert!((pc.e_star() / e_star - 1.0).abs() < 1e-14);
        assert!((pc.kt_coef / (8.0 * g_star) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn validation_names_the_field() {
        let mut m = Material::granite();
        m.restitution = 1.5;
        let err = m.validate("material[0]").unwrap_err().to_string();
        assert!(
            err.contains("material[0].restitution") && err.contains("(0, 1]"),
            "{err}"
        );
    }
}
