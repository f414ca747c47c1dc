//! Hertz-Mindlin contact with Tsuji damping: paper Eqs. 1-2 as corrected in DESIGN.md section 2.
//!
//! Normal (Eq. 1, damping exponent corrected to 1/4):
//!   F_n = k_n delta^{3/2} + eta_n delta^{1/4} d(delta)/dt,  k_n = (4/3) E* sqrt(R*),
//!   eta_n = alpha(e) sqrt(m* k_n), clamped at F_n >= 0 unless the LIGGGHTS map is chosen.
//! Tangential (Eq. 2): spring k_t delta^{1/2} xi + damping eta_t delta^{1/4} d(xi)/dt, with
//!   k_t = 8 G* sqrt(R*), eta_t = alpha(e) sqrt(2/3) sqrt(m* k_t), capped at mu_p F_n.
//!   The history xi is kept per contact, rotated into the current tangent plane every step
//!   (magnitude preserved) and truncated on sliding so the spring holds exactly mu_p F_n.
//! One kernel serves particle-particle and particle-wall contacts (wall: R* = R, m* = m).
use crate::physics::material::PairConstants;
use crate::Vec3;

/// Geometry and kinematics of one contact, from the point of view of body i.
#[derive(Debug, Clone, Copy)]
pub struct ContactState {
    /// Unit normal from i towards the other body.
    pub n: Vec3,
    /// Overlap delta_n > 0.
    pub overlap: f64,
    /// Velocity of i's contact point minus the other body's.
    pub v_rel: Vec3,
    /// Pair stiffness k_n = (4/3) E* sqrt(R*) and sqrt(m* k_n), from [`PairConstants::stiffness`]
    /// (precomputed per listed pair at neighbour rebuilds: radii and masses do not change).
    pub kn: f64,
    pub sqrt_mk: f64,
}

/// Force on body i, its tangential part (for the torque r_i n x F_t) and the advanced
/// tangential history.
#[derive(Debug, Clone, Copy)]
pub struct ContactForce {
    pub force: Vec3,
    pub tangential: Vec3,
    pub history: Vec3,
}

/// The per-pair constants the step needs (from [`PairConstants::law`]): five numbers, so the
/// batched pair kernel can hold them in lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    pub alpha_n: f64,
    pub kt_over_kn: f64,
    pub alpha_t_sqrt_ratio: f64,
    pub friction: f64,
    pub clamp_normal: bool,
}

impl PairConstants {
    pub fn law(&self) -> ContactLaw {
        ContactLaw {
            alpha_n: self.alpha_n,
            kt_over_kn: self.kt_over_kn,
            alpha_t_sqrt_ratio: self.alpha_t_sqrt_ratio,
            friction: self.friction,
            clamp_normal: self.clamp_normal,
        }
    }
}

/// Evaluate the law with tangential history `xi` and advance it by one step of length `dt`.
///
/// Written without branches: every alternative (clamped or not, history rotated or not,
/// sticking or sliding, frictional or not) is computed and the right one selected, so that
/// the pair kernel's loop over a block of contacts vectorises (`crate::engine::pair_kernel`). The
/// arithmetic of each alternative is the same as a branchy version's, so the result is too,
/// bit for bit; the values a select discards may be NaN (0/0 for an empty history), which
/// is harmless.
#[inline(always)]
pub fn hertz_mindlin(law: &ContactLaw, c: &ContactState, xi: Vec3, dt: f64) -> ContactForce {
    let sd = c.overlap.sqrt(); // delta^{1/2}
    let qd = sd.sqrt(); // delta^{1/4}
    let kn = c.kn;
    let vn = c.v_rel.dot(&c.n); // d(delta)/dt, > 0 approaching
    let fn_raw = kn * c.overlap * sd + law.alpha_n * c.sqrt_mk * qd * vn;
    let fn_mag = if law.clamp_normal && fn_raw < 0.0 {
        0.0
    } else {
        fn_raw
    };
    let normal = -fn_mag * c.n;
    let vt = c.v_rel - vn * c.n;
    // Rotate the history into the current tangent plane, keeping its length: project,
    // then rescale by 1/sqrt(1 - x), x = (xi.n)^2/|xi|^2. The normal turns by ~omega dt
    // per step, so x is tiny and the series 1 + x/2 + 3x^2/8 is exact to < 1e-12 for
    // x < 1e-4 (error 5x^3/16); larger x takes the exact root; x = 1 (a purely normal
    // history) leaves nothing tangential. An empty history stays as it is.
    let h2_old = xi.norm_squared();
    let along = xi.dot(&c.n);
    let x = along * along / h2_old;
    let series = 1.0 + x * (0.5 + 0.375 * x);
    let exact = 1.0 / (1.0 - x).sqrt();
    let scale = if x < 1e-4 {
        series
    } else if x < 1.0 {
        exact
    } else {
        0.0
    };
    let rotated = (xi - along * c.n) * scale;
    let xi_turned = if h2_old > 0.0 { rotated } else { xi };
    let xi_new = xi_turned + vt * dt;
    // k_t = k_n (kt_coef/kn_coef); sqrt(m* k_t) = sqrt(m* k_n) sqrt(kt_coef/kn_coef).
    let spring = kn * law.kt_over_kn * sd;
    let eta_t = law.alpha_t_sqrt_ratio * c.sqrt_mk * qd;
    let ft_stick = -spring * xi_new - eta_t * vt;
    let cap = law.friction * fn_mag.abs();
    let ft2 = ft_stick.norm_squared();
    // Sliding: scale to the Coulomb limit and truncate the spring to match.
    let ft_slide = ft_stick * (cap / ft2.sqrt());
    let xi_slide = -(ft_slide + eta_t * vt) / spring;
    let sliding = ft2 > cap * cap;
    let ft = if sliding { ft_slide } else { ft_stick };
    let xi_out = if sliding { xi_slide } else { xi_new };
    let frictional = law.friction > 0.0;
    ContactForce {
        force: if frictional { normal + ft } else { normal },
        tangential: if frictional { ft } else { Vec3::zeros() },
        history: if frictional { xi_out } else { Vec3::zeros() },
    }
}

/// Elastic energy stored in a contact: (2/5) k_n delta^{5/2} + (1/2) k_t delta^{1/2} |xi|^2.
pub fn elastic_energy(pc: &PairConstants, r_eff: f64, overlap: f64, xi: &Vec3) -> f64 {
    let sqrt_r = r_eff.sqrt();
    let sd = overlap.sqrt();
    0.4 * pc.kn_coef * sqrt_r * overlap * overlap * sd
        + 0.5 * pc.kt_coef * sqrt_r * sd * xi.norm_squared()
}

/// Zero a tangential history that is not zero already (no store where it is: most pairs of a
/// list are apart, and their histories stay untouched in cache).
#[inline(always)]
pub(crate) fn clear(xi: &mut Vec3) {
    if xi.x != 0.0 || xi.y != 0.0 || xi.z != 0.0 {
        *xi = Vec3::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::material::{DampingModel, Material};

    fn pc() -> PairConstants {
        let g = Material::granite();
        PairConstants::new(&g, &g, DampingModel::TsujiClamped)
    }

    fn state(overlap: f64, v_rel: Vec3) -> ContactState {
        ContactState {
            n: Vec3::new(0.0, 0.0, 1.0),
            overlap,
            v_rel,
            kn: pc().stiffness(0.5e-3, 1e-6).0,
            sqrt_mk: pc().stiffness(0.5e-3, 1e-6).1,
        }
    }

    #[test]
    fn static_normal_force_is_hertz() {
        let g = Material::granite();
        let pc = PairConstants::new(&g, &g, DampingModel::TsujiClamped);
        let xi = Vec3::zeros();
        let f = hertz_mindlin(&pc.law(), &state(1e-6, Vec3::zeros()), xi, 1e-7);
        let expect = pc.kn_coef * (0.5e-3f64).sqrt() * 1e-6f64.powf(1.5);
        assert!((-f.force.z / expect - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sliding_force_sits_on_coulomb_cap_and_history_matches() {
        let g = Material::granite();
        let pc = PairConstants::new(&g, &g, DampingModel::TsujiClamped);
        let mut xi = Vec3::new(1e-3, 0.0, 0.0); // far beyond the cap
        let f = hertz_mindlin(&pc.law(), &state(1e-6, Vec3::new(0.1, 0.0, 0.0)), xi, 1e-7);
        xi = f.history;
        let fn_mag = -f.force.z;
        assert!((f.tangential.norm() / (0.1 * fn_mag) - 1.0).abs() < 1e-12);
        // Re-evaluating with the truncated history and zero dt reproduces the capped force.
        let f2 = hertz_mindlin(&pc.law(), &state(1e-6, Vec3::new(0.1, 0.0, 0.0)), xi, 0.0);
        assert!((f2.tangential - f.tangential).norm() < 1e-12 * f.tangential.norm());
    }

    #[test]
    fn history_rotation_keeps_length() {
        let g = Material::granite();
        let pc = PairConstants::new(&g, &g, DampingModel::TsujiClamped);
        let xi0 = Vec3::new(1e-9, 0.0, 1e-9);
        let len = xi0.norm();
        let xi = hertz_mindlin(&pc.law(), &state(1e-6, Vec3::zeros()), xi0, 0.0).history;
        assert!(xi.z.abs() < 1e-24 && (xi.norm() / len - 1.0).abs() < 1e-12);
    }
}
