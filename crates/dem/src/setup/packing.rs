//! Seeded random packings: random sequential insertion of spheres drawn from a size
//! distribution into a box, largest first, with no overlaps. Loose by construction
//! (a solid fraction up to ~0.3); a scene then settles or compresses it.
use crate::error::{DemError, Result};
use crate::geometry::domain::Domain;
use crate::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "snake_case", deny_unknown_fields)]
pub enum SizeDistribution {
    /// Diameter uniform in [min_m, max_m].
    Uniform { min_m: f64, max_m: f64 },
    /// Diameter normal(mean_m, std_m), redrawn outside mean +- 2 std.
    Normal { mean_m: f64, std_m: f64 },
    /// Sieve-like classes: diameters uniform within each class, classes chosen by number fraction.
    Classes {
        diameters_m: Vec<[f64; 2]>,
        number_fraction: Vec<f64>,
    },
}

impl SizeDistribution {
    pub fn validate(&self, field: &str) -> Result<()> {
        let bad = |f: &str, m: String| Err(DemError::invalid(format!("{field}.{f}"), m));
        match self {
            SizeDistribution::Uniform { min_m, max_m } => {
                if !(*min_m > 0.0 && max_m >= min_m && max_m.is_finite()) {
                    return bad(
                        "min_m",
                        format!("need 0 < min_m <= max_m, got {min_m}, {max_m}"),
                    );
                }
            }
            SizeDistribution::Normal { mean_m, std_m } => {
                if !(*mean_m > 0.0 && *std_m >= 0.0 && mean_m - 2.0 * std_m > 0.0) {
                    return bad(
                        "mean_m",
                        format!("need mean_m - 2 std_m > 0, got {mean_m}, {std_m}"),
                    );
                }
            }
            SizeDistribution::Classes {
                diameters_m,
                number_fraction,
            } => {
                if diameters_m.is_empty() || diameters_m.len() != number_fraction.len() {
                    return bad(
                        "number_fraction",
                        "needs one entry per class, at least one class".into(),
                    );
                }
                for (k, d) in diameters_m.iter().enumerate() {
                    if !(d[0] > 0.0 && d[1] >= d[0] && d[1].is_finite()) {
                        return bad(
                            &format!("diameters_m[{k}]"),
                            format!("need 0 < lo <= hi, got {d:?}"),
                        );
                    }
                }
                if number_fraction.iter().any(|f| f.is_nan() || *f < 0.0)
                    || number_fraction.iter().sum::<f64>() <= 0.0
                {
                    return bad("number_fraction", "must be >= 0 with a positive sum".into());
                }
            }
        }
        Ok(())
    }

    /// The smallest diameter the distribution can draw.
    pub fn min_diameter(&self) -> f64 {
        match self {
            SizeDistribution::Uniform { min_m, .. } => *min_m,
            SizeDistribution::Normal { mean_m, std_m } => mean_m - 2.0 * std_m,
            SizeDistribution::Classes { diameters_m, .. } => diameters_m
                .iter()
                .map(|d| d[0])
                .fold(f64::INFINITY, f64::min),
        }
    }

    pub fn max_diameter(&self) -> f64 {
        match self {
            SizeDistribution::Uniform { max_m, .. } => *max_m,
            SizeDistribution::Normal { mean_m, std_m } => mean_m + 2.0 * std_m,
            SizeDistribution::Classes { diameters_m, .. } => {
                diameters_m.iter().map(|d| d[1]).fold(0.0, f64::max)
            }
        }
    }

    pub fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        match self {
            SizeDistribution::Uniform { min_m, max_m } => {
                min_m + (max_m - min_m) * rng.random::<f64>()
            }
            SizeDistribution::Normal { mean_m, std_m } => loop {
                // Box-Muller; redraw outside +-2 sigma.
                let u1: f64 = rng.random::<f64>().max(1e-300);
                let u2: f64 = rng.random();
                let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                if z.abs() <= 2.0 {
                    return mean_m + std_m * z;
                }
            },
            SizeDistribution::Classes {
                diameters_m,
                number_fraction,
            } => {
                let total: f64 = number_fraction.iter().sum();
                let mut u = rng.random::<f64>() * total;
                let mut k = 0;
                while k + 1 < number_fraction.len() && u >= number_fraction[k] {
                    u -= number_fraction[k];
                    k += 1;
                }
                let d = diameters_m[k];
                d[0] + (d[1] - d[0]) * rng.random::<f64>()
            }
        }
    }
}

/// E[d^k] for d uniform in [a, b] (a at a = b): mean volumes and surfaces of sieve-like
/// classes.
pub fn uniform_moment(a: f64, b: f64, k: i32) -> f64 {
    if b > a {
        (b.powi(k + 1) - a.powi(k + 1)) / ((k + 1) as f64 * (b - a))
    } else {
        a.powi(k)
    }
}

/// A cylinder (any axis) that inserted spheres must lie inside entirely: the distance of a
/// centre from the axis line is at most `radius_m` minus the sphere's radius. (The gyratory
/// mould fills its tilted cylinder with it: a vertical box loses the corners and, tilted,
/// the top of the column.)
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderRegion {
    /// A point of the axis.
    pub point_m: [f64; 3],
    /// Axis direction (normalised here).
    pub axis: [f64; 3],
    pub radius_m: f64,
}

impl CylinderRegion {
    /// Whether a sphere at `x` of radius `r` lies inside.
    pub fn holds(&self, x: &Vec3, r: f64) -> bool {
        let a = Vec3::from(self.axis).normalize();
        let d = x - Vec3::from(self.point_m);
        (d - d.dot(&a) * a).norm() <= self.radius_m - r
    }
}

/// Place `count` spheres (centres and radii) without overlap inside the box (lo, hi) (a sphere
/// stays inside on open axes; on the domain's periodic axes it may straddle the boundary).
pub fn random_packing(
    count: usize,
    dist: &SizeDistribution,
    (lo, hi): (Vec3, Vec3),
    domain: &Domain,
    seed: u64,
    max_attempts: u64,
    field: &str,
) -> Result<Vec<(Vec3, f64)>> {
    random_packing_in(
        count,
        dist,
        (lo, hi),
        None,
        domain,
        seed,
        max_attempts,
        field,
    )
}

/// Most spheres one packing may ask for. Beyond this the radii alone take gigabytes before
/// the first placement, and a scene of 10^8 spheres is past any run this engine targets
/// (about 1 KiB per particle: 100 GB); such a count is a typo, not a request.
pub const MAX_PACKING_COUNT: usize = 100_000_000;

/// Refuse, before drawing anything, a count that cannot fit: even at the smallest diameter
/// the spheres' own volume would exceed the box's (on a periodic axis a sphere may
/// straddle the box by up to its diameter). A necessary condition only: random placement
/// jams far below it (~0.38 solid fraction for equal spheres), and the attempts bound
/// catches those; this one turns a count off by orders of magnitude (the parser fuzzer's
/// 200 x 10^6, which took minutes to fail) into an immediate error.
fn check_can_fit(
    count: usize,
    dist: &SizeDistribution,
    (lo, hi): (Vec3, Vec3),
    domain: &Domain,
    field: &str,
) -> Result<()> {
    if count > MAX_PACKING_COUNT {
        return Err(DemError::invalid(
            format!("{field}.count"),
            format!("must be <= {MAX_PACKING_COUNT}, got {count}"),
        ));
    }
    let dmin = dist.min_diameter();
    let pad = dist.max_diameter();
    // A box too thin for one sphere gets the placement's own error, naming box_hi_m.
    if (0..3).any(|a| !domain.periodic[a] && hi[a] - lo[a] < pad) {
        return Ok(());
    }
    let box_volume: f64 = (0..3)
        .map(|a| (hi[a] - lo[a]).max(0.0) + if domain.periodic[a] { pad } else { 0.0 })
        .product();
    let spheres = count as f64 * std::f64::consts::PI / 6.0 * dmin.powi(3);
    if spheres > box_volume {
        return Err(DemError::invalid(
            format!("{field}.count"),
            format!(
                "{count} spheres of diameter at least {dmin:.4e} m have a volume of {spheres:.4e} \
                 m^3, more than the box's {box_volume:.4e} m^3: lower count or enlarge the box"
            ),
        ));
    }
    Ok(())
}

/// [`random_packing`], with every sphere also inside `region` when given (candidates
/// outside it count as attempts).
#[allow(clippy::too_many_arguments)]
pub fn random_packing_in(
    count: usize,
    dist: &SizeDistribution,
    (lo, hi): (Vec3, Vec3),
    region: Option<&CylinderRegion>,
    domain: &Domain,
    seed: u64,
    max_attempts: u64,
    field: &str,
) -> Result<Vec<(Vec3, f64)>> {
    check_can_fit(count, dist, (lo, hi), domain, field)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut radii: Vec<f64> = (0..count).map(|_| 0.5 * dist.sample(&mut rng)).collect();
    radii.sort_by(|a, b| b.total_cmp(a));
    let cell = dist.max_diameter();
    let key = |x: &Vec3| -> (i64, i64, i64) {
        (
            ((x.x - lo.x) / cell).floor() as i64,
            ((x.y - lo.y) / cell).floor() as i64,
            ((x.z - lo.z) / cell).floor() as i64,
        )
    };
    let shifts = domain.shift_table();
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    let mut placed: Vec<(Vec3, f64)> = Vec::with_capacity(count);
    let ncell = |a: usize| ((domain.hi[a] - domain.lo[a]) / cell).floor().max(1.0) as i64;
    // Wrap a cell key on periodic axes so neighbours straddling the boundary are seen.
    let wrap = |c: (i64, i64, i64)| {
        let w = |v: i64, a: usize| {
            if domain.periodic[a] {
                v.rem_euclid(ncell(a))
            } else {
                v
            }
        };
        (w(c.0, 0), w(c.1, 1), w(c.2, 2))
    };
    let mut attempts = 0u64;
    for &r in &radii {
        loop {
            attempts += 1;
            if attempts > max_attempts {
                return Err(DemError::invalid(
                    format!("{field}.count"),
                    format!(
                        "placed only {} of {count} spheres in {max_attempts} attempts: the box is too small \
                         for a loose random packing (enlarge the box or raise max_attempts)",
                        placed.len()
                    ),
                ));
            }
            let mut x = Vec3::zeros();
            for a in 0..3 {
                let (l, h) = if domain.periodic[a] {
                    (lo[a], hi[a])
                } else {
                    (lo[a] + r, hi[a] - r)
                };
                if h < l {
                    return Err(DemError::invalid(
                        format!("{field}.box_hi_m"),
                        format!(
                            "box narrower than a sphere diameter {} along axis {a}",
                            2.0 * r
                        ),
                    ));
                }
                x[a] = l + (h - l) * rng.random::<f64>();
            }
            if region.is_some_and(|c| !c.holds(&x, r)) {
                continue;
            }
            let k = key(&x);
            let mut ok = true;
            'search: for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let c = wrap((k.0 + dx, k.1 + dy, k.2 + dz));
                        if let Some(list) = grid.get(&c) {
                            for &q in list {
                                let (y, ry) = placed[q];
                                let s = domain.min_image_shift(&x, &y);
                                if (y + shifts[s as usize] - x).norm() < r + ry {
                                    ok = false;
                                    break 'search;
                                }
                            }
                        }
                    }
                }
            }
            if ok {
                grid.entry(wrap(key(&x))).or_default().push(placed.len());
                placed.push((x, r));
                break;
            }
        }
    }
    Ok(placed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_count_that_cannot_fit_is_refused_before_drawing() {
        let domain = Domain {
            lo: Vec3::zeros(),
            hi: Vec3::new(0.01, 0.01, 0.01),
            periodic: [true, true, false],
        };
        let dist = SizeDistribution::Uniform {
            min_m: 1e-3,
            max_m: 1.5e-3,
        };
        let b = (Vec3::zeros(), Vec3::new(0.01, 0.01, 0.006));
        // 200 x 10^6 spheres (the fuzzer's case) and 2 x 10^6 (more than the box holds):
        // refused at once, naming the count.
        let t = std::time::Instant::now();
        for (count, why) in [
            (200_000_000, "must be <="),
            (2_000_000, "more than the box"),
        ] {
            let e = random_packing(count, &dist, b, &domain, 1, 10_000_000, "packing[1]")
                .unwrap_err()
                .to_string();
            assert!(e.contains("`packing[1].count`") && e.contains(why), "{e}");
        }
        assert!(t.elapsed().as_secs_f64() < 30.0, "took {:?}", t.elapsed());
        // 1.0 mm spheres: the box (0.01 + 0.0015)^2 x 0.006 m^3 holds 1,515.5 by volume; one
        // more is refused, the bound itself is not (placement fails later, by attempts).
        assert!(check_can_fit(1_515, &dist, b, &domain, "p").is_ok());
        assert!(check_can_fit(1_516, &dist, b, &domain, "p").is_err());
        let ok = random_packing(200, &dist, b, &domain, 1, 10_000_000, "packing[1]").unwrap();
        assert_eq!(ok.len(), 200);
    }

    /// Spheres packed into a tilted cylinder lie inside it entirely and do not overlap.
    #[test]
    fn packing_within_a_tilted_cylinder_stays_inside() {
        let domain = Domain {
            lo: Vec3::new(-0.05, -0.05, -0.01),
            hi: Vec3::new(0.05, 0.05, 0.2),
            periodic: [false; 3],
        };
        let t = 0.1f64;
        let c = CylinderRegion {
            point_m: [0.0; 3],
            axis: [t.sin(), 0.0, t.cos()],
            radius_m: 0.02,
        };
        let dist = SizeDistribution::Uniform {
            min_m: 2e-3,
            max_m: 4e-3,
        };
        let box_ = (Vec3::new(-0.02, -0.02, 0.0), Vec3::new(0.04, 0.02, 0.1));
        let p = random_packing_in(300, &dist, box_, Some(&c), &domain, 7, 10_000_000, "t").unwrap();
        assert_eq!(p.len(), 300);
        let a = Vec3::from(c.axis).normalize();
        for (k, (x, r)) in p.iter().enumerate() {
            let off = (x - x.dot(&a) * a).norm();
            assert!(off + r <= 0.02 + 1e-15, "sphere {k} pokes out: {off} + {r}");
            for (y, s) in &p[..k] {
                assert!((x - y).norm() >= r + s, "overlap");
            }
        }
        // Without the region the same box puts spheres outside the cylinder.
        let q = random_packing(300, &dist, box_, &domain, 7, 10_000_000, "t").unwrap();
        assert!(q.iter().any(|(x, r)| !c.holds(x, *r)));
    }
}
