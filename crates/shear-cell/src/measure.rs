//! Measurements in the sheared cell: wall stresses, bulk solid fraction, velocity profile.
use dem::engine::simulation::Simulation;
use dem::geometry::particles::FREE;
use std::f64::consts::PI;

/// Volume of a sphere (centre zc, radius r) between the planes z = a and z = b.
pub fn sphere_slab_volume(zc: f64, r: f64, a: f64, b: f64) -> f64 {
    let lo = (a - zc).max(-r);
    let hi = (b - zc).min(r);
    if hi <= lo {
        return 0.0;
    }
    let prim = |u: f64| r * r * u - u * u * u / 3.0;
    PI * (prim(hi) - prim(lo))
}

/// Inner surfaces of the two rough walls: mean centre height of each layer -/+ mean radius.
pub fn wall_surfaces(sim: &Simulation) -> (f64, f64) {
    let p = &sim.particles;
    let layer = |g: usize| {
        let m = &sim.groups[g].members;
        let (z, r) = m.iter().fold((0.0, 0.0), |(z, r), &k| {
            (z + p.pos[k as usize].z, r + p.radius[k as usize])
        });
        (z / m.len() as f64, r / m.len() as f64)
    };
    let (zb, rb) = layer(0);
    let (zt, rt) = layer(1);
    (zb + rb, zt - rt)
}

/// One sample of the cell's state.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Sample {
    pub strain: f64,
    pub time_s: f64,
    pub tau_pa: f64,
    pub sigma_pa: f64,
    pub phi: f64,
    pub shear_rate_1_s: f64,
    pub gap_m: f64,
    /// Cross-check from the bulk stress tensor (contact + lubrication + kinetic).
    pub tau_bulk_pa: f64,
    pub sigma_bulk_pa: f64,
    /// Top minus bottom wall stress: zero on average in a steady state (momentum balance of
    /// the packing), so its mean over a window is the packing's momentum change rate / area.
    pub tau_wall_diff_pa: f64,
    pub sigma_wall_diff_pa: f64,
}

/// Stresses the packing exerts on the two walls at the last force evaluation, as
/// (tau_top, tau_bottom, sigma_top, sigma_bottom), each positive in the sheared state.
pub fn wall_stresses(sim: &Simulation, area: f64) -> (f64, f64, f64, f64) {
    let (fb, ft) = (sim.groups[0].body.force, sim.groups[1].body.force);
    (-ft.x / area, fb.x / area, ft.z / area, -fb.z / area)
}

/// Solid fraction of the free spheres in the bulk slab (more than `margin` from each wall).
pub fn bulk_phi(sim: &Simulation, area: f64, margin: f64) -> f64 {
    let (z_lo, z_hi) = wall_surfaces(sim);
    let (a, b) = (z_lo + margin, z_hi - margin);
    let p = &sim.particles;
    let solid: f64 = (0..p.len())
        .filter(|&k| p.group[k] == FREE)
        .map(|k| sphere_slab_volume(p.pos[k].z, p.radius[k], a, b))
        .sum();
    solid / (area * (b - a))
}

/// Least-squares line v_x = vm + rate (z - zm) through the bulk velocity profile: the mean
/// v_x of the free spheres in bins of width about `bin` between `a` and `b`, weighted by
/// the bin counts. Returns (rate, zm, vm).
fn velocity_fit(sim: &Simulation, a: f64, b: f64, bin: f64) -> (f64, f64, f64) {
    let p = &sim.particles;
    let nbins = (((b - a) / bin).floor() as usize).max(2);
    let w = (b - a) / nbins as f64;
    let mut sum_v = vec![0.0; nbins];
    let mut count = vec![0.0; nbins];
    for k in 0..p.len() {
        if p.group[k] != FREE {
            continue;
        }
        let z = p.pos[k].z;
        if z >= a && z < b {
            let i = (((z - a) / w) as usize).min(nbins - 1);
            sum_v[i] += p.vel[k].x;
            count[i] += 1.0;
        }
    }
    let (mut sw, mut sz, mut sv, mut szz, mut szv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..nbins {
        if count[i] > 0.0 {
            let z = a + (i as f64 + 0.5) * w;
            let v = sum_v[i] / count[i];
            let c = count[i];
            sw += c;
            sz += c * z;
            sv += c * v;
            szz += c * z * z;
            szv += c * z * v;
        }
    }
    let denom = sw * szz - sz * sz;
    let rate = if denom > 0.0 {
        (sw * szv - sz * sv) / denom
    } else {
        0.0
    };
    let (zm, vm) = if sw > 0.0 {
        (sz / sw, sv / sw)
    } else {
        (0.5 * (a + b), 0.0)
    };
    (rate, zm, vm)
}

/// The bulk shear rate of [`sample`] alone (more than `margin` from either wall, bins of
/// width `bin`): what the slip control needs, without the bulk stress tensor's pass over
/// every pair.
pub fn bulk_shear_rate(sim: &Simulation, margin: f64, bin: f64) -> f64 {
    let (z_lo, z_hi) = wall_surfaces(sim);
    velocity_fit(sim, z_lo + margin, z_hi - margin, bin).0
}

/// Shear and normal stress from the forces the two walls receive (averaged over both),
/// solid fraction of the bulk (more than `margin` from either wall) and the shear rate from
/// a least-squares line through the bulk velocity profile (bins of width `bin`).
pub fn sample(sim: &Simulation, area: f64, margin: f64, bin: f64, strain: f64) -> Sample {
    let (tau_top, tau_bot, sigma_top, sigma_bot) = wall_stresses(sim, area);
    let (z_lo, z_hi) = wall_surfaces(sim);
    let (a, b) = (z_lo + margin, z_hi - margin);
    let (rate, zm, vm) = velocity_fit(sim, a, b, bin);
    let bulk = dem::diagnostics::bulk_stress::slab_stress(sim, a, b, area, &|z| {
        dem::Vec3::new(vm + rate * (z - zm), 0.0, 0.0)
    });
    Sample {
        strain,
        time_s: sim.time,
        tau_pa: 0.5 * (tau_top + tau_bot),
        sigma_pa: 0.5 * (sigma_top + sigma_bot),
        phi: bulk_phi(sim, area, margin),
        shear_rate_1_s: rate,
        gap_m: z_hi - z_lo,
        // Compression-positive tensor; the top wall drives +x at +z, so the shear stress
        // the packing carries is -sigma_xz in this convention.
        tau_bulk_pa: -bulk[(0, 2)],
        sigma_bulk_pa: bulk[(2, 2)],
        tau_wall_diff_pa: tau_top - tau_bot,
        sigma_wall_diff_pa: sigma_top - sigma_bot,
    }
}

/// Accumulated profiles across the whole gap: mean v_x and solid fraction per bin.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Profile {
    pub z0: f64,
    /// Cross-section of the cell (for the solid fraction per bin).
    pub cell_area: f64,
    pub bin: f64,
    pub vx_sum: Vec<f64>,
    pub count: Vec<f64>,
    pub solid: Vec<f64>,
    pub samples: usize,
}

impl Profile {
    pub fn new(z0: f64, z1: f64, bin: f64, cell_area: f64) -> Self {
        let n = (((z1 - z0) / bin).ceil() as usize).max(1);
        Profile {
            z0,
            cell_area,
            bin,
            vx_sum: vec![0.0; n],
            count: vec![0.0; n],
            solid: vec![0.0; n],
            samples: 0,
        }
    }

    /// The same bins, emptied (a new measurement window).
    pub fn cleared(&self) -> Self {
        let n = self.count.len();
        Profile {
            vx_sum: vec![0.0; n],
            count: vec![0.0; n],
            solid: vec![0.0; n],
            samples: 0,
            ..self.clone()
        }
    }

    pub fn add(&mut self, sim: &Simulation) {
        let p = &sim.particles;
        let n = self.count.len();
        for k in 0..p.len() {
            if p.group[k] != FREE {
                continue;
            }
            let (z, r) = (p.pos[k].z, p.radius[k]);
            let i = ((z - self.z0) / self.bin).floor();
            if i >= 0.0 && (i as usize) < n {
                self.vx_sum[i as usize] += p.vel[k].x;
                self.count[i as usize] += 1.0;
            }
            let first = (((z - r - self.z0) / self.bin).floor().max(0.0)) as usize;
            let last = (((z + r - self.z0) / self.bin).floor().max(0.0) as usize).min(n - 1);
            for b in first..=last {
                let a = self.z0 + b as f64 * self.bin;
                self.solid[b] += sphere_slab_volume(z, r, a, a + self.bin);
            }
        }
        self.samples += 1;
    }
}

/// Mean and standard error over consecutive blocks of a series.
pub fn block_stats(values: &[f64], blocks: usize) -> (f64, f64, Vec<f64>) {
    let n = values.len();
    let b = blocks.min(n).max(1);
    let means: Vec<f64> = (0..b)
        .map(|k| {
            let s = &values[k * n / b..(k + 1) * n / b];
            s.iter().sum::<f64>() / s.len().max(1) as f64
        })
        .collect();
    let mean = means.iter().sum::<f64>() / b as f64;
    let var = if b > 1 {
        means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (b - 1) as f64
    } else {
        0.0
    };
    (mean, (var / b as f64).sqrt(), means)
}

/// The two-sided 95 % Student t quantile (shared with the compactor's trend test).
pub use stage::stats::t975;

/// No drift between windows: the least-squares slope of the block means is not
/// significantly different from zero (two-sided t-test at 95 %, the slope's error from the
/// blocks' scatter about the line, b - 2 degrees of freedom). A steady series is flagged
/// with a 5 % chance per quantity. (The first version compared the fitted change with twice
/// the standard error of the mean, which flags about half of truly steady series.)
pub fn is_steady(block_means: &[f64]) -> bool {
    if block_means.len() < 3 {
        return false;
    }
    let (slope, se_slope, ym) = block_slope(block_means);
    let t_crit = t975(block_means.len() - 2);
    if se_slope > 1e-12 * ym.abs() {
        slope.abs() <= t_crit * se_slope
    } else {
        slope.abs() <= 1e-12 * ym.abs()
    }
}

/// Least-squares slope of the block means per block (the shared [`stage::stats::line_fit`] on
/// the block index), its standard error, and their mean. Callers pass at least two blocks;
/// two give the difference and no error.
fn block_slope(block_means: &[f64]) -> (f64, f64, f64) {
    let b = block_means.len();
    let ym = block_means.iter().sum::<f64>() / b as f64;
    let x: Vec<f64> = (0..b).map(|k| k as f64).collect();
    match stage::stats::line_fit(&x, block_means) {
        Some(f) => (f.slope, f.slope_stderr, ym),
        None => (block_means[1] - block_means[0], 0.0, ym),
    }
}

/// Fitted change across the whole window (slope per block x number of blocks).
pub fn window_drift(block_means: &[f64]) -> f64 {
    if block_means.len() < 2 {
        return 0.0;
    }
    block_slope(block_means).0 * block_means.len() as f64
}

/// A drift that matters: significant ([`is_steady`] fails) and larger across the window
/// than `tolerance`. At high I the packing creeps slowly for long after the transient
/// (phi by 2.5e-3 per unit strain at I = 0.3, J = 0.1, a strain of 8 in; measured), which the
/// t-test resolves; the tolerances in `run` say how much creep a steady point may carry.
pub fn drifts(block_means: &[f64], tolerance: f64) -> bool {
    !is_steady(block_means) && window_drift(block_means).abs() > tolerance
}

/// Largest wall imbalance (relative to the mean stress) the steady flag ignores even when
/// it is statistically significant: 5 %, the size of the block error of mu_eff at high I.
pub const WALL_BALANCE_TOLERANCE: f64 = 0.05;

/// Momentum balance of the window: the mean of (top - bottom) wall stress is zero within
/// its block error (two-sided 95 %) or within [`WALL_BALANCE_TOLERANCE`] of `scale`.
pub fn walls_balanced(diff_block_means: &[f64], scale: f64) -> bool {
    let b = diff_block_means.len();
    if b < 2 {
        return false;
    }
    let m = diff_block_means.iter().sum::<f64>() / b as f64;
    let var = diff_block_means
        .iter()
        .map(|x| (x - m).powi(2))
        .sum::<f64>()
        / (b - 1) as f64;
    let t_crit = t975(b - 1);
    m.abs() <= (t_crit * (var / b as f64).sqrt()).max(WALL_BALANCE_TOLERANCE * scale.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_volumes_add_up_to_the_sphere() {
        let (zc, r): (f64, f64) = (0.3, 0.25);
        let whole = 4.0 / 3.0 * PI * r.powi(3);
        let parts: f64 = (0..10)
            .map(|k| sphere_slab_volume(zc, r, k as f64 * 0.06, (k + 1) as f64 * 0.06))
            .sum();
        assert!((parts / whole - 1.0).abs() < 1e-12);
        assert!((sphere_slab_volume(zc, r, zc, 10.0) / (0.5 * whole) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn block_stats_of_constant_series() {
        let (m, se, _) = block_stats(&[2.0; 100], 5);
        assert_eq!((m, se), (2.0, 0.0));
        assert!(is_steady(&[1.0, 1.01, 0.99, 1.0, 1.0]));
        assert!(!is_steady(&[1.0, 1.1, 1.2, 1.3, 1.4]));
        // A trend of 0.05 per block under scatter of 0.01 is found; the same scatter alone is not.
        assert!(!is_steady(&[1.0, 1.06, 1.09, 1.16, 1.2]));
        assert!(is_steady(&[1.0, 1.01, 0.99, 1.01, 0.995]));
        // 0.05 per block over 5 blocks: a change of 0.25 across the window.
        assert!((window_drift(&[1.0, 1.05, 1.1, 1.15, 1.2]) - 0.25).abs() < 1e-12);
        assert!(drifts(&[1.0, 1.06, 1.09, 1.16, 1.2], 0.1));
        assert!(!drifts(&[1.0, 1.06, 1.09, 1.16, 1.2], 0.3));
        assert!(!drifts(&[1.0, 1.01, 0.99, 1.01, 0.995], 0.0));
    }

    #[test]
    fn wall_balance_test() {
        // Noise about zero: balanced. A 10 % offset well outside the noise: not.
        assert!(walls_balanced(&[1.0, -2.0, 0.5, 1.5, -1.0], 100.0));
        assert!(!walls_balanced(&[10.0, 11.0, 9.0, 10.5, 9.5], 100.0));
        // Significant but within the 5 % tolerance: ignored.
        assert!(walls_balanced(&[4.0, 4.1, 3.9, 4.0, 4.0], 100.0));
        // Large but not significant (scatter 30 about a mean of 8): balanced.
        assert!(walls_balanced(&[40.0, -30.0, 35.0, -25.0, 20.0], 100.0));
    }

    #[test]
    fn steady_noise_is_flagged_at_the_nominal_five_percent() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut normal = || {
            let (u, v): (f64, f64) = (rng.random(), rng.random());
            (-2.0 * (1.0 - u).ln()).sqrt() * (2.0 * PI * v).cos()
        };
        let trials = 4000;
        let flagged = (0..trials)
            .filter(|_| !is_steady(&(0..5).map(|_| 1.0 + 0.01 * normal()).collect::<Vec<_>>()))
            .count();
        // Binomial(4000, 0.05): standard deviation 0.0034; the band is +-4 of it.
        let rate = flagged as f64 / trials as f64;
        assert!((rate - 0.05).abs() < 0.014, "false-flag rate {rate}");
    }
}
