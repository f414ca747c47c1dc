//! The reference benchmark scene (`bench/README.md`: a settled bed of granite spheres,
//! periodic in x and y on a flat wall, made by `dem make-bed`), loaded exactly as the
//! LIGGGHTS deck `bench/in.liggghts` loads it.
use dem::engine::simulation::Simulation;
use dem::engine::timestep::rayleigh_step;
use dem::error::{DemError, Result};
use dem::geometry::bodies::Body;
use dem::geometry::domain::Domain;
use dem::geometry::particles::{Particles, Sphere, FREE};
use dem::geometry::walls::{Shape, Wall};
use dem::physics::lubrication::{ConstantViscosity, LogCoefficient, LubricationLaw, Viscosity};
use dem::physics::material::{DampingModel, Material};
use dem::Vec3;
use std::path::Path;

/// A packed bed: spheres and the periodic box extents in x and y.
#[derive(Debug, Clone)]
pub struct PackedBed {
    pub spheres: Vec<Sphere>,
    pub lo: Vec3,
    pub hi: Vec3,
    /// Young's modulus the bed was settled at, as a fraction of granite's (1 for the
    /// reference bed); the bench runs it at that modulus.
    pub young_scale: f64,
    /// Radius whose Rayleigh step sets dt (the reference deck's R = 0.5 mm; a settled bed's
    /// smallest radius).
    pub dt_radius_m: f64,
}

/// Read `x y z r vx vy vz wx wy wz` lines; the header gives `xlo xhi`, `ylo yhi`, `zlo zhi`;
/// optional `# young_scale V` and `# dt_radius_m V` lines (written by
/// [`crate::bench_bed::write_packed`]) default to 1 and the deck's 0.5 mm.
pub fn read_packed(path: &Path) -> Result<PackedBed> {
    let text = std::fs::read_to_string(path).map_err(|e| DemError::io(path, e))?;
    let bad = |m: String| DemError::Parse {
        path: path.display().to_string(),
        message: m,
    };
    let mut lines = text.lines();
    let header = lines.next().ok_or_else(|| bad("empty file".into()))?;
    let mut lo = Vec3::zeros();
    let mut hi = Vec3::zeros();
    for part in header.split(';') {
        let w: Vec<&str> = part.split_whitespace().collect();
        if w.len() == 4 && w[3].ends_with("hi") {
            let a = match w[2] {
                "xlo" => 0,
                "ylo" => 1,
                "zlo" => 2,
                _ => continue,
            };
            lo[a] = w[0]
                .parse()
                .map_err(|_| bad(format!("bad box bound `{}`", w[0])))?;
            hi[a] = w[1]
                .parse()
                .map_err(|_| bad(format!("bad box bound `{}`", w[1])))?;
        }
    }
    if hi.x <= lo.x || hi.y <= lo.y {
        return Err(bad("header has no `xlo xhi` / `ylo yhi` box".into()));
    }
    let mut spheres = Vec::new();
    let (mut young_scale, mut dt_radius_m) = (1.0, 0.5e-3);
    for (k, line) in lines.enumerate() {
        let meta = line.strip_prefix("# ").and_then(|m| m.split_once(' '));
        if let Some((key @ ("young_scale" | "dt_radius_m"), v)) = meta {
            let v: f64 = v
                .trim()
                .parse()
                .ok()
                .filter(|v: &f64| *v > 0.0 && v.is_finite())
                .ok_or_else(|| bad(format!("line {}: `{key}` needs a positive number", k + 2)))?;
            *(if key == "young_scale" {
                &mut young_scale
            } else {
                &mut dt_radius_m
            }) = v;
            continue;
        }
        if line.trim().is_empty() || line.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|s| s.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad(format!("line {}: not numbers", k + 2)))?;
        if v.len() != 10 {
            return Err(bad(format!(
                "line {}: expected 10 columns, got {}",
                k + 2,
                v.len()
            )));
        }
        spheres.push(Sphere {
            pos: Vec3::new(v[0], v[1], v[2]),
            radius: v[3],
            vel: Vec3::new(v[4], v[5], v[6]),
            omega: Vec3::new(v[7], v[8], v[9]),
            material: 0,
            group: FREE,
        });
    }
    Ok(PackedBed {
        spheres,
        lo,
        hi,
        young_scale,
        dt_radius_m,
    })
}

/// Build the benchmark simulation: the bed tiled `nx` x `ny` times, granite with e = 0.5,
/// mu = 0.1 (modulus scaled by the bed's `young_scale`), flat wall at z = 0, gravity -9.81 z,
/// skin 0.1 mm, dt = 0.2 x Rayleigh step of the bed's `dt_radius_m` (R = 0.5 mm for the
/// reference: exactly the deck's formula), `damping` as chosen (LIGGGHTS' map for peer runs),
/// optionally lubricated by a fluid of viscosity `lubrication_pa_s` (h_min = <d>/10, h_max = <d>),
/// sliding friction `friction` (the deck's 0.1).
pub fn bench_simulation(
    bed: &PackedBed,
    nx: usize,
    ny: usize,
    damping: DampingModel,
    lubrication_pa_s: Option<f64>,
    friction: f64,
) -> Simulation {
    let l = bed.hi - bed.lo;
    let mut p = Particles::default();
    let g = crate::settled_bed::bench_material(friction, bed.young_scale);
    for ix in 0..nx {
        for iy in 0..ny {
            for s in &bed.spheres {
                let mut s = *s;
                s.pos += Vec3::new(ix as f64 * l.x, iy as f64 * l.y, 0.0);
                p.push(s, g.density_kg_m3);
            }
        }
    }
    let zmax = p.pos.iter().map(|x| x.z).fold(0.0, f64::max);
    let r_max = p.radius.iter().copied().fold(0.0, f64::max);
    let domain = Domain {
        lo: bed.lo,
        hi: Vec3::new(
            bed.lo.x + nx as f64 * l.x,
            bed.lo.y + ny as f64 * l.y,
            zmax + f64::max(0.01, 4.0 * r_max),
        ),
        periodic: [true, true, false],
    };
    let dt = 0.2 * rayleigh_step(bed.dt_radius_m, &g);
    let mut sim = on_floor(p, domain, g, damping, dt);
    if let Some(eta) = lubrication_pa_s {
        let d = sim.particles.mean_diameter();
        sim.set_lubrication(LubricationLaw {
            viscosity: Viscosity::Constant(ConstantViscosity { eta_pa_s: eta }),
            h_min_m: 0.1 * d,
            h_max_m: d,
            wall_h_max_m: d,
            log_coefficient: LogCoefficient::PaperPlane,
            max_shear_rate_1_s: None,
        });
    }
    sim.initialize();
    sim
}

/// The bench's scene around `particles`: one material, a flat floor at z = 0, gravity
/// -9.81 z, skin 0.1 mm (the reference deck's), speed guard 100 m/s.
pub(crate) fn on_floor(
    particles: Particles,
    domain: Domain,
    material: Material,
    damping: DampingModel,
    dt: f64,
) -> Simulation {
    let floor = Wall::new(
        Shape::Plane {
            point: Vec3::zeros(),
            normal: Vec3::z(),
        },
        0,
        Body::new("floor", Vec3::zeros(), None, None),
    );
    Simulation::new(
        particles,
        domain,
        vec![material],
        damping,
        vec![floor],
        vec![],
        Vec3::new(0.0, 0.0, -9.81),
        dt,
        1e-4,
        100.0,
    )
}

/// Peak resident set size of this process (VmHWM), bytes.
pub fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<u64>().ok())
            })
        })
        .map(|kb| kb * 1024)
        .unwrap_or(0)
}

/// Where `make bench-beds` puts the reference bed (from the repository's top).
pub const REFERENCE_BED: &str = "target/bench-beds/reference_20000.txt";
