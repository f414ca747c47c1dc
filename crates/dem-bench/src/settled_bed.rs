//! Settled beds for `dem bench` beyond the reference one (issue 8's polydisperse target):
//! spheres of any size distribution poured into a box periodic in x and y onto a floor and
//! settled under gravity, then written in the reference bed's format, so `dem bench --from`
//! times them exactly as it times the reference.
//!
//! Settling at granite's modulus would take about 10^5 steps (dt = 0.2 Rayleigh steps of a
//! 1.2 mm sphere is 0.4 us; the pour lasts 0.2 s), so a bed may be settled at a reduced
//! modulus. That scale is written into the file (`# young_scale`) and `dem bench` runs the
//! bed at the same modulus: switching to the full modulus would turn the overlaps into a
//! blast. Cost per step does not depend on the modulus (no branch does), only on the pair
//! counts, which the bench reports.
use crate::reference_bed::PackedBed;
use dem::engine::timestep::rayleigh_step;
use dem::error::{DemError, Result};
use dem::geometry::domain::Domain;
use dem::geometry::particles::{Particles, Sphere, FREE};
use dem::physics::material::{DampingModel, Material};
use dem::setup::packing::{random_packing, SizeDistribution};
use dem::Vec3;
use std::fmt::Write as _;
use std::path::Path;

/// What to pour.
#[derive(Debug, Clone)]
pub struct BedSpec {
    pub sizes: SizeDistribution,
    pub count: usize,
    /// Side of the square periodic box, m.
    pub side_m: f64,
    /// Young's modulus as a fraction of granite's, in (0, 1].
    pub young_scale: f64,
    pub seed: u64,
    /// Settled when the mean speed sqrt(2 KE / M), 500 steps after a quench, is below this.
    pub rest_speed_m_s: f64,
    pub max_steps: u64,
}

/// How the settling went.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SettleReport {
    pub steps: u64,
    pub mean_speed_m_s: f64,
    pub max_speed_m_s: f64,
    pub dt_s: f64,
    pub bed_height_m: f64,
    pub loose_height_m: f64,
    pub solid_fraction_loose: f64,
}

/// Loose solid fraction the pour starts from (random sequential insertion stalls near 0.3).
const LOOSE_PHI: f64 = 0.2;

impl BedSpec {
    pub fn validate(&self) -> Result<()> {
        self.sizes.validate("sizes")?;
        let check = |ok: bool, field: &str, m: String| {
            if ok {
                Ok(())
            } else {
                Err(DemError::invalid(field, m))
            }
        };
        check(
            self.count >= 2,
            "count",
            format!("must be >= 2, got {}", self.count),
        )?;
        check(
            self.side_m >= 4.0 * self.sizes.max_diameter(),
            "side_m",
            format!(
                "must be at least 4 of the largest diameter ({} m), got {}",
                4.0 * self.sizes.max_diameter(),
                self.side_m
            ),
        )?;
        check(
            self.young_scale > 0.0 && self.young_scale <= 1.0,
            "young_scale",
            format!("must be in (0, 1], got {}", self.young_scale),
        )?;
        check(
            self.rest_speed_m_s > 0.0,
            "rest_speed_m_s",
            format!("must be > 0, got {}", self.rest_speed_m_s),
        )
    }
}

/// The bench's material: granite (Table 1), e = 0.5, mu = `friction`, modulus scaled.
pub fn bench_material(friction: f64, young_scale: f64) -> Material {
    let g = Material::granite();
    Material {
        friction,
        youngs_modulus_pa: g.youngs_modulus_pa * young_scale,
        ..g
    }
}

/// Pour and settle; `progress(step, mean_speed, max_speed)` is called at every check.
pub fn settle_bed(
    spec: &BedSpec,
    mut progress: impl FnMut(u64, f64, f64),
) -> Result<(PackedBed, SettleReport)> {
    spec.validate()?;
    let l = spec.side_m;
    // Height of the loose column from the expected solid volume; the packing draws the
    // radii itself, so estimate the mean volume from the same distribution and seed.
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(spec.seed);
    let v_solid: f64 = (0..spec.count)
        .map(|_| std::f64::consts::PI / 6.0 * spec.sizes.sample(&mut rng).powi(3))
        .sum();
    let h = v_solid / (l * l * LOOSE_PHI) + spec.sizes.max_diameter();
    let domain = Domain {
        lo: Vec3::zeros(),
        hi: Vec3::new(l, l, 1.5 * h),
        periodic: [true, true, false],
    };
    let placed = random_packing(
        spec.count,
        &spec.sizes,
        (Vec3::zeros(), Vec3::new(l, l, h)),
        &domain,
        spec.seed,
        200 * spec.count as u64,
        "sizes",
    )?;
    let m = bench_material(0.1, spec.young_scale);
    let mut p = Particles::default();
    for (x, r) in &placed {
        p.push(
            Sphere {
                pos: *x,
                radius: *r,
                vel: Vec3::zeros(),
                omega: Vec3::zeros(),
                material: 0,
                group: FREE,
            },
            m.density_kg_m3,
        );
    }
    let r_min = p.radius.iter().copied().fold(f64::INFINITY, f64::min);
    let dt = 0.2 * rayleigh_step(r_min, &m);
    let mut sim = crate::reference_bed::on_floor(p, domain, m, DampingModel::Liggghts, dt);
    sim.initialize();
    let total_mass: f64 = sim.particles.mass.iter().sum();
    // Why a mean speed and not "no sphere moves half the skin while benched": spheres
    // rolling on the floor or down their cage (nothing resists rolling) and small ones
    // sifting through the voids of large ones keep a few spheres moving for 10^5 steps
    // (measured: 190,000 steps for the gradation bed, still 3 rebuilds per 1,000 steps).
    // The bench reports the rebuilds it sees and times the search separately.
    let check_every = 500;
    let (mut peak, mut quenching) = (0.0f64, false);
    let (mut mean, mut max_speed) = (f64::INFINITY, f64::INFINITY);
    while sim.step < spec.max_steps {
        for _ in 0..check_every {
            sim.step()?;
        }
        mean = (2.0 * sim.energy().kinetic_j / total_mass).sqrt();
        max_speed = sim
            .particles
            .vel
            .iter()
            .map(|v| v.norm())
            .fold(0.0, f64::max);
        progress(sim.step, mean, max_speed);
        if quenching && mean < spec.rest_speed_m_s {
            break;
        }
        // Once the pour has landed (mean speed down to a tenth of its peak), quench: zero
        // every velocity and spin at each check, so rattlers caged by large spheres stop
        // in a few checks instead of bouncing on. Only the bed's preparation does this.
        peak = peak.max(mean);
        quenching |= mean < 0.1 * peak;
        if quenching {
            let p = &mut sim.particles;
            p.vel.iter_mut().for_each(|v| *v = Vec3::zeros());
            p.omega.iter_mut().for_each(|w| *w = Vec3::zeros());
        }
    }
    if !(quenching && mean < spec.rest_speed_m_s) {
        return Err(DemError::invalid(
            "max_steps",
            format!(
                "the bed did not settle in {} steps (mean speed {mean:.3e} m/s, rest below \
                 {} m/s); raise max_steps or lower young_scale",
                spec.max_steps, spec.rest_speed_m_s
            ),
        ));
    }
    let p = &sim.particles;
    let top = (0..p.len())
        .map(|i| p.pos[i].z + p.radius[i])
        .fold(0.0, f64::max);
    let spheres = (0..p.len())
        .map(|i| Sphere {
            pos: p.pos[i],
            radius: p.radius[i],
            vel: p.vel[i],
            omega: p.omega[i],
            material: 0,
            group: FREE,
        })
        .collect();
    let bed = PackedBed {
        spheres,
        lo: Vec3::zeros(),
        hi: Vec3::new(l, l, top),
        young_scale: spec.young_scale,
        dt_radius_m: r_min,
    };
    let report = SettleReport {
        steps: sim.step,
        mean_speed_m_s: mean,
        max_speed_m_s: max_speed,
        dt_s: dt,
        bed_height_m: top,
        loose_height_m: h,
        solid_fraction_loose: v_solid / (l * l * h),
    };
    Ok((bed, report))
}

/// Write a bed in the reference format (header with the box, `# key value` lines, then
/// `x y z r vx vy vz wx wy wz`), atomically. Rust's float formatting round-trips exactly.
pub fn write_packed(bed: &PackedBed, path: &Path, provenance: &str) -> Result<()> {
    let mut s = String::with_capacity(bed.spheres.len() * 200);
    let _ = writeln!(
        s,
        "# x y z r vx vy vz wx wy wz (SI); {} spheres; {} {} xlo xhi; {} {} ylo yhi; {} {} zlo zhi",
        bed.spheres.len(),
        bed.lo.x,
        bed.hi.x,
        bed.lo.y,
        bed.hi.y,
        bed.lo.z,
        bed.hi.z
    );
    let _ = writeln!(s, "# young_scale {}", bed.young_scale);
    let _ = writeln!(s, "# dt_radius_m {}", bed.dt_radius_m);
    for line in provenance.lines() {
        let _ = writeln!(s, "# {line}");
    }
    for b in &bed.spheres {
        let _ = writeln!(
            s,
            "{} {} {} {} {} {} {} {} {} {}",
            b.pos.x,
            b.pos.y,
            b.pos.z,
            b.radius,
            b.vel.x,
            b.vel.y,
            b.vel.z,
            b.omega.x,
            b.omega.y,
            b.omega.z
        );
    }
    Ok(stage::atomic_write(path, s.as_bytes())?)
}

/// Write a bed as a LAMMPS/LIGGGHTS data file (`atom_style granular`: `id type diameter
/// density x y z`, then `Velocities`: `id vx vy vz wx wy wz`), atomically, for the peer deck
/// `bench/in.liggghts` (`read_data`). Rust's float formatting round-trips, so both codes
/// start from the same bits.
pub fn write_lammps_data(bed: &PackedBed, density_kg_m3: f64, path: &Path) -> Result<()> {
    let n = bed.spheres.len();
    let mut s = String::with_capacity(n * 220);
    let _ = writeln!(s, "packed bed N={n} (dem make-bed)\n");
    let _ = writeln!(s, "{n} atoms\n1 atom types");
    for (lo, hi, a) in [
        (bed.lo.x, bed.hi.x, "x"),
        (bed.lo.y, bed.hi.y, "y"),
        (bed.lo.z, bed.hi.z, "z"),
    ] {
        let _ = writeln!(s, "{lo} {hi} {a}lo {a}hi");
    }
    let _ = writeln!(s, "\nAtoms\n");
    for (k, b) in bed.spheres.iter().enumerate() {
        let _ = writeln!(
            s,
            "{} 1 {} {density_kg_m3} {} {} {}",
            k + 1,
            2.0 * b.radius,
            b.pos.x,
            b.pos.y,
            b.pos.z
        );
    }
    let _ = writeln!(s, "\nVelocities\n");
    for (k, b) in bed.spheres.iter().enumerate() {
        let _ = writeln!(
            s,
            "{} {} {} {} {} {} {}",
            k + 1,
            b.vel.x,
            b.vel.y,
            b.vel.z,
            b.omega.x,
            b.omega.y,
            b.omega.z
        );
    }
    Ok(stage::atomic_write(path, s.as_bytes())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_spec(max_steps: u64) -> BedSpec {
        BedSpec {
            sizes: SizeDistribution::Uniform {
                min_m: 2e-3,
                max_m: 6e-3,
            },
            count: 60,
            side_m: 0.03,
            young_scale: 1e-3,
            seed: 3,
            rest_speed_m_s: 1e-3,
            max_steps,
        }
    }

    #[test]
    fn a_small_polydisperse_bed_settles_and_round_trips() {
        let spec = small_spec(200_000);
        let (bed, rep) = settle_bed(&spec, |_, _, _| {}).unwrap();
        assert_eq!(bed.spheres.len(), 60);
        // Settled: static by the criterion, and well below the loose column.
        assert!(rep.mean_speed_m_s < 1e-3, "{rep:?}");
        assert!(rep.bed_height_m < 0.7 * rep.loose_height_m, "{rep:?}");
        let dir = std::env::temp_dir().join(format!("bench_bed_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bed.txt");
        write_packed(&bed, &path, "test").unwrap();
        let back = crate::reference_bed::read_packed(&path).unwrap();
        assert_eq!(back.spheres.len(), 60);
        assert_eq!(back.young_scale, 1e-3);
        assert_eq!(back.dt_radius_m, bed.dt_radius_m);
        assert_eq!(back.hi, bed.hi);
        for (a, b) in back.spheres.iter().zip(&bed.spheres) {
            assert_eq!(
                (a.pos, a.radius, a.vel, a.omega),
                (b.pos, b.radius, b.vel, b.omega)
            );
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_specs_name_the_field() {
        let ok = small_spec(10);
        for (spec, field) in [
            (
                BedSpec {
                    count: 1,
                    ..ok.clone()
                },
                "count",
            ),
            (
                BedSpec {
                    side_m: 0.01,
                    ..ok.clone()
                },
                "side_m",
            ),
            (
                BedSpec {
                    young_scale: 2.0,
                    ..ok.clone()
                },
                "young_scale",
            ),
            (
                BedSpec {
                    rest_speed_m_s: 0.0,
                    ..ok.clone()
                },
                "rest_speed_m_s",
            ),
        ] {
            let e = spec.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        let e = settle_bed(&ok, |_, _, _| {}).unwrap_err().to_string();
        assert!(e.contains("max_steps"), "{e}");
    }
}
