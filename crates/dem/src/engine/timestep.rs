//! Stable time step: the Rayleigh-wave limit and the Hertz-collision limit.
//!
//! - Rayleigh: dt_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) for the smallest sphere
//!   (the usual DEM rule; LIGGGHTS' deck uses the same formula).
//! - Hertz: the central-difference limit 2/omega at the stiffest point of the fastest
//!   expected collision between the two smallest spheres: omega^2 = (3/2) k_n sqrt(delta_max)/m*,
//!   delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^{2/5}.
//!
//! - Lubrication (when a fluid is present): the explicit-damper limit of [`lubrication_step`].
//!
//! The stability limit is the smallest of the Rayleigh limit, [`HERTZ_NETWORK_FACTOR`] x
//! the Hertz limit and the lubrication limit; a time step above it is refused, whether given
//! as `dt_s` or as `dt_safety` x min(Rayleigh, Hertz) (what `dt_safety` scales is unchanged,
//! so every scene at dt_safety <= 0.5 keeps its time step).
use crate::geometry::particles::Particles;
use crate::physics::material::{Material, PairConstants};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct TimeStepLimits {
    pub rayleigh_s: f64,
    pub hertz_s: f64,
    /// Explicit lubrication limit ([`lubrication_step`]); infinite when dry.
    pub lubrication_s: f64,
    pub impact_speed_m_s: f64,
    /// The lubrication's shear-rate ceiling the limit was evaluated under, if any
    /// ([`shear_rate_ceiling_for_step`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shear_rate_ceiling_1_s: Option<f64>,
    /// The deepest overlap, over the diameter, of the collision the Hertz limit is
    /// evaluated at (two of the smallest spheres of one material, head-on at the impact
    /// speed), and that diameter; `None` without spheres. Under Hertz's law delta_max / d
    /// does not depend on the size (delta_max scales as r v^{4/5} E*^{-2/5}); a sphere
    /// meeting a plane wall at v would go 2^{1/5} (15%) deeper. Not written out.
    #[serde(skip)]
    pub collision_overlap: Option<(f64, f64)>,
}

/// 2/omega is the limit of one undamped contact. Two things lower it in a packing: the
/// damping (the central-difference limit of a damped oscillator is
/// (2/omega)(sqrt(1 + zeta^2) - zeta): 0.81 at restitution 0.5, 0.57 at 0.1) and a sphere's
/// several contacts acting at once. The stability matrix (`stress-matrix`, results/stress/)
/// measured dense sheared boxes at E = 1 and 10 MPa, where this limit binds, blowing up at
/// 0.8-0.9 x 2/omega and running bounded up to 0.7; 0.5 keeps a margin for lower restitution.
pub const HERTZ_NETWORK_FACTOR: f64 = 0.5;

impl TimeStepLimits {
    pub fn limit_s(&self) -> f64 {
        self.rayleigh_s
            .min(HERTZ_NETWORK_FACTOR * self.hertz_s)
            .min(self.lubrication_s)
    }
}

pub fn rayleigh_step(radius: f64, m: &Material) -> f64 {
    std::f64::consts::PI * radius * (m.density_kg_m3 / m.shear_modulus_pa()).sqrt()
        / (0.1631 * m.poisson_ratio + 0.8766)
}

/// Reduced radius and mass of two equal spheres of radius r.
fn equal_pair(radius: f64, m: &Material) -> (f64, f64) {
    let mass = m.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
    (0.5 * radius, 0.5 * mass)
}

/// Peak overlap of an undamped head-on Hertz collision of two equal spheres of radius r
/// closing at speed v: delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^{2/5} (Hertz; the energy
/// m* v^2 / 2 stored as (8/15) E* sqrt(R*) delta^{5/2}). Damping only lowers it.
pub fn hertz_peak_overlap(radius: f64, m: &Material, pc: &PairConstants, v: f64) -> f64 {
    let (r_eff, m_eff) = equal_pair(radius, m);
    (15.0 * m_eff * v * v / (16.0 * pc.e_star() * r_eff.sqrt())).powf(0.4)
}

/// Hertz central-difference limit for a pair of equal spheres of radius r at impact speed v.
pub fn hertz_step(radius: f64, m: &Material, pc: &PairConstants, v: f64) -> f64 {
    let (r_eff, m_eff) = equal_pair(radius, m);
    let kn = pc.kn_coef * r_eff.sqrt();
    let delta_max = hertz_peak_overlap(radius, m, pc, v);
    let omega = (1.5 * kn * delta_max.sqrt() / m_eff).sqrt();
    2.0 / omega
}

/// Smallest sphere radius of material k, if it has any sphere.
fn smallest_radius(p: &Particles, k: usize) -> Option<f64> {
    let r = p
        .radius
        .iter()
        .zip(&p.material)
        .filter(|(_, &mm)| mm as usize == k)
        .map(|(&r, _)| r)
        .fold(f64::INFINITY, f64::min);
    r.is_finite().then_some(r)
}

/// Limits for the smallest sphere of each material in the scene, at impact speed `v`.
pub fn limits(
    p: &Particles,
    materials: &[Material],
    table: &[PairConstants],
    v: f64,
) -> TimeStepLimits {
    let nm = materials.len();
    let mut rayleigh_s = f64::INFINITY;
    let mut hertz_s = f64::INFINITY;
    let mut collision_overlap: Option<(f64, f64)> = None;
    for (k, m) in materials.iter().enumerate() {
        if let Some(r) = smallest_radius(p, k) {
            let pc = &table[k * nm + k];
            rayleigh_s = rayleigh_s.min(rayleigh_step(r, m));
            hertz_s = hertz_s.min(hertz_step(r, m, pc, v));
            let fraction = hertz_peak_overlap(r, m, pc, v) / (2.0 * r);
            if collision_overlap.is_none_or(|(f, _)| fraction > f) {
                collision_overlap = Some((fraction, 2.0 * r));
            }
        }
    }
    TimeStepLimits {
        rayleigh_s,
        hertz_s,
        lubrication_s: f64::INFINITY,
        impact_speed_m_s: v,
        shear_rate_ceiling_1_s: None,
        collision_overlap,
    }
}

/// Explicit-lubrication limit 2 / max_i sum_j lambda_ij on the current neighbour list and
/// walls, with every lubricated neighbour taken at h_min (conservative for this packing):
/// lambda_ij = c_n (1/m_i + 1/m_j) + c_t (1/m_i + 1/m_j + R_i^2/I_i + R_j^2/I_j).
/// Closure viscosities are taken at gamma_dot = v / h_min. Infinite for a dry scene.
///
/// With the coating applied every k steps ([`Simulation::lubrication_every_steps`]) the
/// sphere-sphere damping acts as one kick of k dt, so that part of the rate counts k times
/// (the walls' coating acts every step and counts once).
///
/// [`Simulation::lubrication_every_steps`]: crate::engine::simulation::Simulation::lubrication_every_steps
pub fn lubrication_step(sim: &crate::engine::simulation::Simulation, v: f64) -> f64 {
    match sim.lubrication {
        Some(law) => lubrication_step_of(sim, &law, v),
        None => f64::INFINITY,
    }
}

/// [`lubrication_step`] for the packing of `sim` under `law` instead of its own.
fn lubrication_step_of(
    sim: &crate::engine::simulation::Simulation,
    law: &crate::physics::lubrication::LubricationLaw,
    v: f64,
) -> f64 {
    use crate::geometry::particles::FREE;
    let p = &sim.particles;
    let n = p.len();
    let inv = |i: usize| {
        if p.group[i] == FREE {
            (1.0 / p.mass[i], p.radius[i].powi(2) / p.inertia[i])
        } else {
            (0.0, 0.0)
        }
    };
    let shifts = sim.domain.shift_table();
    let reach = law.h_max_m + sim.neighbours.skin;
    let every = sim.lubrication_every_steps() as f64;
    let mut rate = vec![0.0f64; n];
    let pl = &sim.pairs;
    for i in 0..n {
        for q in pl.row(i) {
            let j = pl.partner[q] as usize;
            let (ri, rj) = (p.radius[i], p.radius[j]);
            let d = (p.pos[j] + shifts[pl.shift[q] as usize] - p.pos[i]).norm();
            if d - ri - rj > reach {
                continue;
            }
            let (cn, ct) = law.coefficients(
                law.h_min_m,
                ri * rj / (ri + rj),
                law.log_coefficient(ri, rj),
                v,
            );
            let ((mi, ii), (mj, ij)) = (inv(i), inv(j));
            let lam = every * (cn * (mi + mj) + ct * (mi + mj + ii + ij));
            rate[i] += lam;
            rate[j] += lam;
        }
    }
    let placed: Vec<_> = sim.walls.iter().map(|w| w.placed(sim.time)).collect();
    let wall_reach = law.wall_h_max_m + sim.neighbours.skin;
    for (i, r) in rate.iter_mut().enumerate() {
        if p.group[i] != FREE {
            continue;
        }
        for pw in &placed {
            if pw.near(&p.pos[i], p.radius[i], wall_reach).is_some() {
                let (cn, ct) = law.coefficients(
                    law.h_min_m,
                    p.radius[i],
                    law.log_coefficient(p.radius[i], f64::INFINITY),
                    v,
                );
                let (mi, ii) = inv(i);
                *r += cn * mi + ct * (mi + ii);
            }
        }
    }
    let worst = rate.iter().cloned().fold(0.0, f64::max);
    if worst > 0.0 {
        2.0 / worst
    } else {
        f64::INFINITY
    }
}

/// The highest shear-rate ceiling ([`crate::physics::lubrication::LubricationLaw::max_shear_rate_1_s`])
/// at which the explicit lubrication limit of `sim`'s packing at speed `v` is at least `dt`,
/// the law's own ceiling set aside: `None` when the law without a ceiling is already stable
/// at `dt` (or there is no fluid), `Some(0.0)` when even the zero-rate viscosity is not
/// (the caller must then lower dt to [`lubrication_step`] at that ceiling).
///
/// The limit falls monotonically as the ceiling rises (the closure's viscosities grow with
/// the rate) and stops changing at v / h_min, the rate it is evaluated at; bisection on
/// [0, v / h_min] keeps the lower end, where the limit is >= dt, to 1e-9 relative.
pub fn shear_rate_ceiling_for_step(
    sim: &crate::engine::simulation::Simulation,
    v: f64,
    dt: f64,
) -> Option<f64> {
    let open = crate::physics::lubrication::LubricationLaw {
        max_shear_rate_1_s: None,
        ..sim.lubrication?
    };
    if lubrication_step_of(sim, &open, v) >= dt {
        return None;
    }
    let limit_at = |c: f64| {
        let law = crate::physics::lubrication::LubricationLaw {
            max_shear_rate_1_s: Some(c),
            ..open
        };
        lubrication_step_of(sim, &law, v)
    };
    let (mut lo, mut hi) = (0.0, v / open.h_min_m);
    if limit_at(lo) < dt {
        return Some(0.0);
    }
    while hi - lo > 1e-9 * hi {
        let mid = 0.5 * (lo + hi);
        if limit_at(mid) >= dt {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::material::DampingModel;

    #[test]
    fn rayleigh_matches_bench_deck() {
        // shared/bench: dt = 0.2 dt_R(R = 0.5 mm) "about 1.6e-7 s".
        let g = Material::granite();
        let dt = 0.2 * rayleigh_step(0.5e-3, &g);
        assert!((dt / 1.6e-7 - 1.0).abs() < 0.02, "{dt}");
    }

    #[test]
    fn peak_overlap_matches_an_integrated_collision() {
        // Undamped head-on collision of equal spheres, integrated by velocity Verlet at
        // 1e-4 of the contact time: the peak overlap is Hertz's within 1e-4 (the
        // integrator's error at that step is ~1e-8; the peak falls between steps).
        let g = Material {
            youngs_modulus_pa: 1e6,
            ..Material::granite()
        };
        let pc = PairConstants::new(&g, &g, DampingModel::TsujiClamped);
        let (r, v) = (0.625e-3, 2.0);
        let (r_eff, m_eff) = equal_pair(r, &g);
        let kn = pc.kn_coef * r_eff.sqrt();
        let expect = hertz_peak_overlap(r, &g, &pc, v);
        let dt = 1e-4 * 3.0 * expect / v;
        let (mut x, mut u, mut a, mut peak) = (0.0f64, v, 0.0f64, 0.0f64);
        while u > 0.0 || x > peak * 0.5 {
            x += u * dt + 0.5 * a * dt * dt;
            let an = -kn * x.max(0.0).powf(1.5) / m_eff;
            u += 0.5 * (a + an) * dt;
            a = an;
            peak = peak.max(x);
        }
        assert!((peak / expect - 1.0).abs() < 1e-4, "{peak} {expect}");
        // delta/d does not depend on the size.
        let f = |r: f64| hertz_peak_overlap(r, &g, &pc, v) / (2.0 * r);
        assert!((f(0.1e-3) / f(10e-3) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn hertz_limit_is_a_fraction_of_contact_time() {
        // Contact time 2.87 (m*^2/(R* E*^2 v))^{1/5} resolves into several limit steps.
        let g = Material::granite();
        let pc = PairConstants::new(&g, &g, DampingModel::TsujiClamped);
        let r: f64 = 0.5e-3;
        let mass = 2650.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let tc = 2.87 * ((0.5 * mass).powi(2) / (0.5 * r * pc.e_star().powi(2) * 1.0)).powf(0.2);
        let dt = hertz_step(r, &g, &pc, 1.0);
        assert!(dt < tc / 2.0 && dt > tc / 5.0, "dt {dt} tc {tc}");
    }
}
