//! Builders shared by the physics tests.
#![allow(dead_code)]
use dem::engine::simulation::Simulation;
use dem::geometry::bodies::Body;
use dem::geometry::domain::Domain;
use dem::geometry::particles::{Particles, Sphere, FREE};
use dem::geometry::walls::{Shape, Wall};
use dem::physics::material::{DampingModel, Material};
use dem::Vec3;

pub fn granite(e: f64, mu: f64) -> Material {
    Material {
        restitution: e,
        friction: mu,
        ..Material::granite()
    }
}

pub fn sphere(pos: Vec3, vel: Vec3, radius: f64) -> Sphere {
    Sphere {
        pos,
        vel,
        omega: Vec3::zeros(),
        radius,
        material: 0,
        group: FREE,
    }
}

pub fn open_domain(half: f64) -> Domain {
    Domain {
        lo: Vec3::repeat(-half),
        hi: Vec3::repeat(half),
        periodic: [false; 3],
    }
}

pub fn floor(z: f64) -> Wall {
    Wall::new(
        Shape::Plane {
            point: Vec3::new(0.0, 0.0, z),
            normal: Vec3::z(),
        },
        0,
        Body::new("floor", Vec3::zeros(), None, None),
    )
}

/// Assemble and initialize a simulation of `spheres` with one material.
pub fn build(
    spheres: &[Sphere],
    material: Material,
    domain: Domain,
    walls: Vec<Wall>,
    gravity: Vec3,
    dt: f64,
) -> Simulation {
    let mut p = Particles::default();
    for s in spheres {
        p.push(*s, material.density_kg_m3);
    }
    let mut sim = Simulation::new(
        p,
        domain,
        vec![material],
        DampingModel::TsujiClamped,
        walls,
        vec![],
        gravity,
        dt,
        1e-4,
        100.0,
    );
    sim.initialize();
    sim
}

/// Index of the particle with this id.
pub fn by_id(sim: &Simulation, id: u32) -> usize {
    sim.particles.id.iter().position(|&i| i == id).unwrap()
}

/// Scene text of two R = 1 mm granite spheres 5 um apart on the x axis, at dt = 2 ns:
/// the first moves at `v_a`, the second at `v_b` (or is `fixed`), `extra` is appended
/// before the particles (e.g. a `[fluid]` section).
pub fn two_sphere_scene(
    e: f64,
    duration_s: f64,
    v_a: f64,
    v_b: f64,
    fixed_b: bool,
    extra: &str,
) -> String {
    format!(
        r#"
schema_version = 1
[time]
duration_s = {duration_s:e}
dt_s = 2.0e-9
[domain]
lo_m = [-0.01, -0.01, -0.01]
hi_m = [0.01, 0.01, 0.01]
[[material]]
name = "granite"
restitution = {e}
friction = 0.1
{extra}
[[particle]]
pos_m = [-0.0010025, 0.0, 0.0]
vel_m_s = [{v_a:e}, 0.0, 0.0]
radius_m = 0.001
[[particle]]
pos_m = [0.0010025, 0.0, 0.0]
vel_m_s = [{v_b:e}, 0.0, 0.0]
radius_m = 0.001
fixed = {fixed_b}
"#
    )
}
