//! Lubrication forces of the binder coating (paper Eqs. 3-5, corrected as in DESIGN.md).
//!
//! For a pair whose surface gap h is below h_max:
//!   F_n = 6 pi eta_N R*^2 v_n / h                                  (Eq. 3)
//!   F_t = 6 pi eta_T R* v_t [ c ln(R*/h) + 0.9588 ]                (Eq. 4, R*^2 -> R*)
//! with h clamped below at h_min (roughness) and no force beyond h_max (coating; between a
//! sphere and a wall, beyond `wall_h_max_m`, by default h_max). The log
//! coefficient c is the paper's sphere-near-a-plane 8/15 by default, or the exact two-sphere
//! value (4/15)(2 + l + 2 l^2)/(1 + l)^2, l = R_j/R_i (Jeffrey & Onishi 1984; 1/3 for equal
//! spheres). The bracket is clamped at >= 0: for h above ~e^{1.8} R* the near-field
//! expansion would turn negative, i.e. anti-dissipative, which is not physics. Walls use
//! the sphere-plane limit R* = R. Torque on each sphere is R n x F_t, as for friction.
//!
//! Viscosities come from a [`ViscositySource`]: a constant (fine scale, eta_N = eta_T =
//! eta_fl) or the GSR closure (coarse scale, Eqs. 12-13 at gamma_dot = |v_t| / h).
//!
//! Shear-rate ceiling (`max_shear_rate_1_s`, off unless set): the closure's viscosity grows
//! with gamma_dot (its inertial term a rho d^2 gamma_dot), so the explicit limit below,
//! evaluated at the fastest expected pair (impact speed / h_min), can sit 10-100x under the
//! contact time step while the pairs of a slowly sheared packing run at a small fraction of
//! that rate. With a ceiling the viscosity source is evaluated at min(gamma_dot, ceiling):
//! the coefficients are then bounded by their value at the ceiling, so the limit evaluated
//! there holds at any pair speed. Pairs faster than the ceiling get less viscous force than
//! Eqs. 12-13 give: a model change, which is why it is a recorded lever with a measured
//! share of pairs above it (compactor), never silent.
//!
//! Integration is explicit (velocity Verlet with the half-step velocity), exact to the
//! formula at every step. It is stable while dt sum_j lambda_ij < 2 for every sphere, with
//! lambda_ij = c_n (1/m_i + 1/m_j) + c_t (1/m_i + 1/m_j + R_i^2/I_i + R_j^2/I_j); the scene
//! builder evaluates that bound on the initial packing and refuses a dt above it (see
//! [`crate::engine::timestep`]). For FAM spheres (d = 1.25 mm) at eta = 10 Pa s and h_min = d/10
//! the bound is ~2x above the contact time step, so the contact step governs.
use crate::Vec3;
use gsr::{Closure, EtaMapping};
use serde::{Deserialize, Serialize};

/// Effective viscosities (eta_N, eta_T) of a lubricated pair at its shear rate.
pub trait ViscositySource {
    fn viscosities(&self, shear_rate_1_s: f64) -> (f64, f64);
}

/// eta_N = eta_T = eta_fl: the interstitial fluid of the fine-scale shear cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConstantViscosity {
    pub eta_pa_s: f64,
}

impl ViscositySource for ConstantViscosity {
    #[inline(always)]
    fn viscosities(&self, _shear_rate_1_s: f64) -> (f64, f64) {
        (self.eta_pa_s, self.eta_pa_s)
    }
}

/// The FAM coating of the coarse scale: eta_1, eta_2 from the closure, mapped to N and T.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClosureViscosity {
    pub closure: Closure,
    pub mapping: EtaMapping,
}

impl ViscositySource for ClosureViscosity {
    #[inline(always)]
    fn viscosities(&self, shear_rate_1_s: f64) -> (f64, f64) {
        self.closure
            .lubrication_viscosities(shear_rate_1_s, self.mapping)
    }
}

/// The viscosity sources a scene can use (an enum so that state checkpoints serialise).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Viscosity {
    Constant(ConstantViscosity),
    Closure(ClosureViscosity),
}

impl ViscositySource for Viscosity {
    #[inline(always)]
    fn viscosities(&self, shear_rate_1_s: f64) -> (f64, f64) {
        match self {
            Viscosity::Constant(c) => c.viscosities(shear_rate_1_s),
            Viscosity::Closure(c) => c.viscosities(shear_rate_1_s),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LogCoefficient {
    /// 8/15, the sphere-plane value printed in Eq. 4.
    #[default]
    PaperPlane,
    /// (4/15)(2 + l + 2 l^2)/(1 + l)^2 for radius ratio l (Jeffrey & Onishi 1984).
    JeffreyOnishi,
}

/// How a scene sets the shear-rate ceiling (`[fluid] max_shear_rate_1_s`): a rate in 1/s,
/// or `"contact_step"`, the highest ceiling at which the explicit lubrication limit is not
/// below the contact time step (dt_safety x min(Rayleigh, Hertz), or `time.dt_s`), found on
/// the initial packing ([`crate::engine::timestep::shear_rate_ceiling_for_step`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "a shear rate in 1/s (> 0) or \"contact_step\"")]
pub enum ShearRateCeiling {
    Rate(f64),
    Rule(CeilingRule),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CeilingRule {
    ContactStep,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LubricationLaw {
    pub viscosity: Viscosity,
    pub h_min_m: f64,
    pub h_max_m: f64,
    /// Reach between a sphere and a wall (the walls carry no coating of their own).
    pub wall_h_max_m: f64,
    pub log_coefficient: LogCoefficient,
    /// Shear rate above which the viscosity source is evaluated at this rate (None: no
    /// ceiling). See the module notes.
    pub max_shear_rate_1_s: Option<f64>,
}

/// Force on sphere i from lubrication, and its tangential part (for the torque).
#[derive(Debug, Clone, Copy)]
pub struct LubricationForce {
    pub force: Vec3,
    pub tangential: Vec3,
}

impl LubricationLaw {
    /// The log coefficient for radii (r_i, r_j); r_j = infinity is the plane.
    #[inline(always)]
    pub fn log_coefficient(&self, r_i: f64, r_j: f64) -> f64 {
        match self.log_coefficient {
            LogCoefficient::PaperPlane => 8.0 / 15.0,
            LogCoefficient::JeffreyOnishi => {
                if r_j.is_infinite() {
                    8.0 / 15.0
                } else {
                    let l = r_j / r_i;
                    4.0 / 15.0 * (2.0 + l + 2.0 * l * l) / ((1.0 + l) * (1.0 + l))
                }
            }
        }
    }

    /// Damping coefficients (c_n, c_t) = (6 pi eta_N R*^2 / h, 6 pi eta_T R* [..]) at gap
    /// `gap` (clamped at h_min) and shear rate |v_t|/h.
    #[inline(always)]
    pub fn coefficients(&self, gap: f64, r_eff: f64, log_c: f64, vt_mag: f64) -> (f64, f64) {
        let h = self.clamped_gap(gap);
        let eta = self
            .viscosity
            .viscosities(self.ceiled_shear_rate(vt_mag / h));
        self.coefficients_at(h, r_eff, log_c, (r_eff / h).ln(), eta)
    }

    /// The shear rate the viscosity source is evaluated at: gamma_dot, or the ceiling if
    /// gamma_dot is above it.
    #[inline(always)]
    pub fn ceiled_shear_rate(&self, shear_rate_1_s: f64) -> f64 {
        match self.max_shear_rate_1_s {
            Some(c) => shear_rate_1_s.min(c),
            None => shear_rate_1_s,
        }
    }

    /// The gap the law uses: h clamped below at h_min.
    #[inline(always)]
    pub fn clamped_gap(&self, gap: f64) -> f64 {
        gap.max(self.h_min_m)
    }

    /// (c_n, c_t) at clamped gap `h`, given ln(R*/h) and (eta_N, eta_T): the part of
    /// [`Self::coefficients`] after the two calls a vector loop cannot make (the logarithm and
    /// the viscosity source), so the pair kernel can batch them (`crate::engine::pair_kernel`).
    #[inline(always)]
    pub fn coefficients_at(
        &self,
        h: f64,
        r_eff: f64,
        log_c: f64,
        ln_ratio: f64,
        (eta_n, eta_t): (f64, f64),
    ) -> (f64, f64) {
        let six_pi = 6.0 * std::f64::consts::PI;
        let bracket = (log_c * ln_ratio + 0.9588).max(0.0);
        (
            six_pi * eta_n * r_eff * r_eff / h,
            six_pi * eta_t * r_eff * bracket,
        )
    }

    /// Force on i for unit normal `n` (i towards the other body), surface gap `gap`
    /// (negative when touching) and contact-point relative velocity `v_rel` (i minus other).
    #[inline(always)]
    pub fn force(
        &self,
        n: &Vec3,
        gap: f64,
        v_rel: &Vec3,
        r_eff: f64,
        log_c: f64,
    ) -> LubricationForce {
        let (vn, vt) = normal_and_tangential(n, v_rel);
        let (cn, ct) = self.coefficients(gap, r_eff, log_c, vt.norm());
        force_from(n, vn, vt, cn, ct)
    }
}

/// v_n = v.n and v_t = v - v_n n.
#[inline(always)]
pub fn normal_and_tangential(n: &Vec3, v_rel: &Vec3) -> (f64, Vec3) {
    let vn = v_rel.dot(n);
    (vn, v_rel - vn * n)
}

/// F = -c_n v_n n - c_t v_t (Eqs. 3-4 with their coefficients).
#[inline(always)]
pub fn force_from(n: &Vec3, vn: f64, vt: Vec3, cn: f64, ct: f64) -> LubricationForce {
    let tangential = -ct * vt;
    LubricationForce {
        force: -cn * vn * n + tangential,
        tangential,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(eta_pa_s: f64, log_coefficient: LogCoefficient) -> LubricationLaw {
        LubricationLaw {
            viscosity: Viscosity::Constant(ConstantViscosity { eta_pa_s }),
            h_min_m: 1e-4,
            h_max_m: 1e-3,
            wall_h_max_m: 1e-3,
            log_coefficient,
            max_shear_rate_1_s: None,
        }
    }

    #[test]
    fn jeffrey_onishi_limits() {
        let law = law(1.0, LogCoefficient::JeffreyOnishi);
        assert!((law.log_coefficient(1.0, 1.0) - 1.0 / 3.0).abs() < 1e-15);
        assert!((law.log_coefficient(1.0, 1e12) - 8.0 / 15.0).abs() < 1e-9);
    }

    #[test]
    fn normal_force_is_reynolds_and_clamped_at_h_min() {
        let law = law(0.25, LogCoefficient::PaperPlane);
        let n = Vec3::z();
        let v = Vec3::new(0.0, 0.0, 0.01);
        let f = law.force(&n, 5e-4, &v, 5e-4, 8.0 / 15.0);
        let expect = 6.0 * std::f64::consts::PI * 0.25 * 25e-8 * 0.01 / 5e-4;
        assert!((-f.force.z / expect - 1.0).abs() < 1e-14);
        let f_touch = law.force(&n, -1e-6, &v, 5e-4, 8.0 / 15.0);
        let f_min = law.force(&n, 1e-4, &v, 5e-4, 8.0 / 15.0);
        assert_eq!(f_touch.force, f_min.force);
    }

    /// The time-compression lever is a similarity (issue 39): a lubricated pair moving at
    /// S v under time compression S feels the force the physical pair feels at v, to
    /// rounding, for Table 3's two end binders and both eta mappings, at a gap inside the
    /// clamp and at one below h_min.
    #[test]
    fn time_compressed_pair_feels_the_physical_force() {
        let s = 50.0;
        let n = Vec3::new(0.0, 0.6, 0.8);
        let v = Vec3::new(3e-3, -4e-3, 1e-3);
        for eta_fl in [0.24, 0.33] {
            for mapping in [
                gsr::EtaMapping::Eq3Normal1Tangential2,
                gsr::EtaMapping::Eq11Normal2Tangential1,
            ] {
                let law_at = |time_compression: f64| {
                    let closure = gsr::Closure::new(
                        gsr::GsrParams::paper_table2(),
                        gsr::Coating {
                            time_compression,
                            ..gsr::Coating::physical(eta_fl, 1.08e-3, 2650.0, 0.556)
                        },
                    )
                    .unwrap();
                    LubricationLaw {
                        viscosity: Viscosity::Closure(ClosureViscosity { closure, mapping }),
                        ..law(1.0, LogCoefficient::PaperPlane)
                    }
                };
                let (physical, compressed) = (law_at(1.0), law_at(s));
                for gap in [3e-4, 5e-5] {
                    let f = physical.force(&n, gap, &v, 1.5e-3, 8.0 / 15.0).force;
                    let g = compressed
                        .force(&n, gap, &(s * v), 1.5e-3, 8.0 / 15.0)
                        .force;
                    assert!(
                        (f - g).norm() <= 1e-13 * f.norm(),
                        "eta_fl {eta_fl}, {mapping:?}, gap {gap}: {f:?} vs {g:?}"
                    );
                }
                // The diluted lever (eta_fl / S alone) does not keep it.
                let old = LubricationLaw {
                    viscosity: Viscosity::Closure(ClosureViscosity {
                        closure: gsr::Closure::new(
                            gsr::GsrParams::paper_table2(),
                            gsr::Coating::physical(eta_fl / s, 1.08e-3, 2650.0, 0.556),
                        )
                        .unwrap(),
                        mapping,
                    }),
                    ..law(1.0, LogCoefficient::PaperPlane)
                };
                let f = physical.force(&n, 1e-4, &v, 1.5e-3, 8.0 / 15.0).force;
                let g = old.force(&n, 1e-4, &(s * v), 1.5e-3, 8.0 / 15.0).force;
                assert!((f - g).norm() > 0.01 * f.norm());
            }
        }
    }

    /// The ceiling: a pair sheared above it feels the viscosity at the ceiling (so its
    /// coefficients, hence the explicit limit, are bounded), one below it is untouched, and
    /// without a ceiling nothing changes.
    #[test]
    fn shear_rate_ceiling_bounds_the_closure_viscosity() {
        let closure = gsr::Closure::new(
            gsr::GsrParams::paper_table2(),
            gsr::Coating::physical(0.24, 1.0e-3, 2650.0, 0.55),
        )
        .unwrap();
        let open = LubricationLaw {
            viscosity: Viscosity::Closure(ClosureViscosity {
                closure,
                mapping: gsr::EtaMapping::default(),
            }),
            ..law(1.0, LogCoefficient::PaperPlane)
        };
        let ceiled = LubricationLaw {
            max_shear_rate_1_s: Some(1e3),
            ..open
        };
        let n = Vec3::z();
        let gap = 2e-4;
        let f = |law: &LubricationLaw, vt: f64| {
            law.force(&n, gap, &Vec3::new(vt, 0.0, 0.01), 5e-4, 8.0 / 15.0)
                .force
        };
        // vt / h = 100 1/s: below the ceiling, identical bits.
        assert_eq!(f(&open, 0.02), f(&ceiled, 0.02));
        // vt / h = 1e4 1/s: the ceiled law's coefficients are those at 1e3 1/s.
        let (cn, ct) = open.coefficients(gap, 5e-4, 8.0 / 15.0, 1e3 * gap);
        let expect = force_from(&n, 0.01, Vec3::new(2.0, 0.0, 0.0), cn, ct).force;
        assert_eq!(f(&ceiled, 2.0), expect);
        assert!(f(&open, 2.0).norm() > 2.0 * expect.norm());
    }
}
