//! What a gyration measures about its own regime (issue 6: "print per gyration the measured
//! inertial number, the mean overlap / d, and the ratio of lubrication to contact forces"):
//! the bulk shear rate from the velocity field, the contacts' overlaps, and how much of the
//! pair forces the coating's lubrication carries. Every sum runs in a fixed order (by
//! particle id, or over sorted values), so a resumed or multi-threaded run gives the same
//! bits: the engine re-sorts its particles at neighbour rebuilds.
use dem::engine::simulation::Simulation;
use dem::geometry::particles::FREE;

/// Sum in ascending order of the values (order-independent result).
pub fn sorted_sum(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.iter().sum()
}

/// Shear rate of the gyration: the magnitude of d v_h / dz, the least-squares gradient of the
/// free spheres' horizontal velocity (v_x, v_y) against height. In the tilted, precessing
/// mould the velocity of a cross-section at height z is z x angle x rate along the
/// precession, so this is the nominal angle x rate when the specimen follows the mould.
pub fn shear_rate(sim: &Simulation) -> f64 {
    let p = &sim.particles;
    let order = p.index_of_id();
    let free: Vec<usize> = order
        .iter()
        .map(|&k| k as usize)
        .filter(|&k| p.group[k] == FREE)
        .collect();
    let n = free.len() as f64;
    if n < 2.0 {
        return 0.0;
    }
    let zm = free.iter().map(|&k| p.pos[k].z).sum::<f64>() / n;
    let (mut szz, mut szx, mut szy) = (0.0, 0.0, 0.0);
    for &k in &free {
        let dz = p.pos[k].z - zm;
        szz += dz * dz;
        szx += dz * p.vel[k].x;
        szy += dz * p.vel[k].y;
    }
    if szz <= 0.0 {
        return 0.0;
    }
    (szx / szz).hypot(szy / szz)
}

/// Mean overlap / (r_i + r_j) over the pairs in contact, and contacts per particle.
pub fn overlaps(sim: &Simulation) -> (f64, f64) {
    let r = &sim.particles.radius;
    let fractions: Vec<f64> = sim
        .pair_overlaps()
        .map(|(i, j, ov)| ov / (r[i] + r[j]))
        .collect();
    let n = fractions.len();
    let mean = if n > 0 {
        sorted_sum(fractions) / n as f64
    } else {
        0.0
    };
    (mean, 2.0 * n as f64 / r.len().max(1) as f64)
}

/// One pair-force split (`Simulation::pair_force_split`): (i, j, contact, lubrication).
type Split = [(usize, usize, dem::Vec3, dem::Vec3)];

/// Sum over pairs of |lubrication force| / sum of |contact force|; None without contacts.
pub fn lubrication_to_contact(sim: &Simulation) -> Option<f64> {
    lubrication_to_contact_of(&sim.pair_force_split())
}

fn contact_sum(split: &Split) -> f64 {
    sorted_sum(split.iter().map(|s| s.2.norm()).collect())
}

fn lubrication_to_contact_of(split: &Split) -> Option<f64> {
    let contact = contact_sum(split);
    let lubrication = sorted_sum(split.iter().map(|s| s.3.norm()).collect());
    (contact > 0.0).then(|| lubrication / contact)
}

/// What the lubrication's shear-rate ceiling changes now: the share of the lubricated pairs
/// whose shear rate |v_t| / h is above it (they feel the viscosity at the ceiling, not at
/// their own rate), and sum over pairs of |F_lub without ceiling - F_lub with it| over the
/// sum of |contact force|. None without a ceiling, lubricated pairs or contacts. (Pairs
/// only: the plates and the mould wall are left out.)
/// `with` is the state's force split under the scene's law.
fn ceiling_effect(
    sim: &Simulation,
    with: &Split,
    rates: &[(usize, usize, f64)],
) -> Option<(f64, f64)> {
    let law = sim.lubrication?;
    let ceiling = law.max_shear_rate_1_s?;
    let above = rates.iter().filter(|&&(_, _, r)| r > ceiling).count();
    let without = sim.pair_force_split_under(Some(dem::physics::lubrication::LubricationLaw {
        max_shear_rate_1_s: None,
        ..law
    }));
    let contact = contact_sum(with);
    let change = sorted_sum(
        with.iter()
            .zip(&without)
            .map(|(a, b)| (a.3 - b.3).norm())
            .collect(),
    );
    (!rates.is_empty() && contact > 0.0)
        .then(|| (above as f64 / rates.len() as f64, change / contact))
}

/// Median of `v` (None when empty); sorted with a total order, so the result does not
/// depend on the pairs' order.
fn median(mut v: Vec<f64>) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(v[n / 2]),
        _ => Some(0.5 * (v[n / 2 - 1] + v[n / 2])),
    }
}

/// The coating's regime over the lubricated pairs now, as medians: the binder's share of
/// eta_1 (`gsr::Closure::binder_share`) and the coating's Stokes number rho D^2 gamma_dot /
/// eta_1 (D = r_i + r_j, the pair's mean diameter; gamma_dot = |v_t| / h), both at the rate
/// the viscosity is evaluated at (the ceiling applied) and in the run's (time-compressed)
/// terms. None without a closure coating or lubricated pairs.
fn coating_regime(sim: &Simulation, rates: &[(usize, usize, f64)]) -> Option<(f64, f64)> {
    let law = sim.lubrication?;
    let dem::physics::lubrication::Viscosity::Closure(c) = law.viscosity else {
        return None;
    };
    let p = &sim.particles;
    let (shares, stokes): (Vec<f64>, Vec<f64>) = rates
        .iter()
        .map(|&(i, j, rate)| {
            let g = law.ceiled_shear_rate(rate);
            let eta_1 = c.closure.viscosities(g).0;
            let d = p.radius[i] + p.radius[j];
            let volume = |k: usize| 4.0 / 3.0 * std::f64::consts::PI * p.radius[k].powi(3);
            let density = (p.mass[i] + p.mass[j]) / (volume(i) + volume(j));
            (c.closure.binder_share(g), density * d * d * rate / eta_1)
        })
        .unzip();
    Some((median(shares)?, median(stokes)?))
}

/// Accumulates the probes over one gyration (sampled at fixed steps), in sample order.
#[derive(Debug, Clone, Default)]
pub struct GyrationProbes {
    shear_rate_sum: f64,
    ratio_sum: f64,
    ratio_count: u32,
    above_ceiling_sum: f64,
    ceiling_change_sum: f64,
    above_ceiling_count: u32,
    binder_share_sum: f64,
    stokes_sum: f64,
    coating_count: u32,
    count: u32,
}

impl GyrationProbes {
    pub fn sample(&mut self, sim: &Simulation) {
        self.shear_rate_sum += shear_rate(sim);
        // One split serves both probes (it is a pass over every listed pair).
        let split = sim.pair_force_split();
        if let Some(r) = lubrication_to_contact_of(&split) {
            self.ratio_sum += r;
            self.ratio_count += 1;
        }
        let rates = sim.lubrication_shear_rates();
        if let Some((f, c)) = ceiling_effect(sim, &split, &rates) {
            self.above_ceiling_sum += f;
            self.ceiling_change_sum += c;
            self.above_ceiling_count += 1;
        }
        if let Some((share, stokes)) = coating_regime(sim, &rates) {
            self.binder_share_sum += share;
            self.stokes_sum += stokes;
            self.coating_count += 1;
        }
        self.count += 1;
    }

    /// Means over the samples of [`ceiling_effect`]'s two numbers.
    pub fn ceiling_effect(&self) -> Option<(f64, f64)> {
        let n = self.above_ceiling_count as f64;
        (n > 0.0).then(|| (self.above_ceiling_sum / n, self.ceiling_change_sum / n))
    }

    /// Means over the samples of [`coating_regime`]'s two medians.
    pub fn coating_regime(&self) -> Option<(f64, f64)> {
        let n = self.coating_count as f64;
        (n > 0.0).then(|| (self.binder_share_sum / n, self.stokes_sum / n))
    }

    /// Mean shear rate over the samples (1/s).
    pub fn shear_rate_1_s(&self) -> f64 {
        self.shear_rate_sum / self.count.max(1) as f64
    }

    /// Mean lubrication / contact force ratio over the samples that had contacts.
    pub fn lubrication_to_contact(&self) -> Option<f64> {
        (self.ratio_count > 0).then(|| self.ratio_sum / self.ratio_count as f64)
    }
}

/// Inertial number of the bulk: shear rate x <d> sqrt(rho / p).
pub fn inertial_number(shear_rate_1_s: f64, d_mean_m: f64, density: f64, pressure_pa: f64) -> f64 {
    if pressure_pa > 0.0 {
        shear_rate_1_s * d_mean_m * (density / pressure_pa).sqrt()
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem::geometry::particles::{Particles, Sphere};
    use dem::Vec3;

    fn column(vel: impl Fn(f64) -> Vec3) -> Simulation {
        let mut p = Particles::default();
        for k in 0..20 {
            let z = 0.001 * k as f64;
            p.push(
                Sphere {
                    pos: Vec3::new(0.01 * (k % 3) as f64, 0.0, z),
                    vel: vel(z),
                    omega: Vec3::zeros(),
                    radius: 1e-4,
                    material: 0,
                    group: FREE,
                },
                2650.0,
            );
        }
        let dom = dem::geometry::domain::Domain {
            lo: Vec3::repeat(-0.1),
            hi: Vec3::repeat(0.1),
            periodic: [false; 3],
        };
        let mut sim = Simulation::new(
            p,
            dom,
            vec![dem::physics::material::Material::granite()],
            dem::physics::material::DampingModel::TsujiClamped,
            vec![],
            vec![],
            Vec3::zeros(),
            1e-8,
            1e-5,
            10.0,
        );
        sim.initialize();
        sim
    }

    /// A linear field v = (a z + c, b z, 0) gives back |(a, b)| exactly; a uniform
    /// translation gives zero.
    #[test]
    fn shear_rate_is_the_velocity_gradient() {
        let sim = column(|z| Vec3::new(3.0 * z + 0.2, -4.0 * z, 0.7));
        assert!((shear_rate(&sim) - 5.0).abs() < 1e-9);
        let sim = column(|_| Vec3::new(0.3, 0.1, 0.0));
        assert!(shear_rate(&sim).abs() < 1e-12);
    }

    #[test]
    fn median_of_odd_even_and_empty() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(vec![]), None);
    }

    #[test]
    fn apart_spheres_have_no_contacts() {
        let sim = column(|_| Vec3::zeros());
        assert_eq!(overlaps(&sim), (0.0, 0.0));
        assert_eq!(lubrication_to_contact(&sim), None);
    }
}
