//! Static balance: a bed settled under gravity on a flat wall loads it with its weight, and
//! a servo-loaded lid on the bed comes to rest where the contact force balances the load.
//! E is reduced to 1e8 Pa (the balance does not depend on stiffness) so settling is quick.
mod common;
use common::*;
use dem::geometry::bodies::{Body, Load};
use dem::geometry::domain::Domain;
use dem::geometry::walls::{Shape, Wall};
use dem::setup::packing::{random_packing, SizeDistribution};
use dem::Vec3;

fn soft() -> dem::physics::material::Material {
    dem::physics::material::Material {
        youngs_modulus_pa: 1e8,
        ..granite(0.3, 0.1)
    }
}

fn bed(walls: Vec<Wall>) -> dem::engine::simulation::Simulation {
    let domain = Domain {
        lo: Vec3::zeros(),
        hi: Vec3::new(0.015, 0.015, 0.05),
        periodic: [true, true, false],
    };
    let dist = SizeDistribution::Uniform {
        min_m: 1.8e-3,
        max_m: 2.2e-3,
    };
    let placed = random_packing(
        300,
        &dist,
        (Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.015, 0.015, 0.04)),
        &domain,
        3,
        10_000_000,
        "test",
    )
    .unwrap();
    let spheres: Vec<_> = placed
        .iter()
        .map(|&(x, r)| sphere(x, Vec3::zeros(), r))
        .collect();
    let m = soft();
    let dt = 0.2 * dem::engine::timestep::rayleigh_step(0.9e-3, &m);
    let mut all = vec![floor(0.0)];
    all.extend(walls);
    build(&spheres, m, domain, all, Vec3::new(0.0, 0.0, -9.81), dt)
}

fn settle(sim: &mut dem::engine::simulation::Simulation, max_time: f64) {
    let weight: f64 = sim.particles.mass.iter().sum::<f64>() * 9.81;
    let scale = weight * 2e-3; // m g d of the whole bed
    while sim.time < max_time {
        for _ in 0..1000 {
            sim.step().unwrap();
        }
        let e = sim.energy();
        if std::env::var("DEM_DEBUG").is_ok() {
            eprintln!(
                "t {:.3} ke {:.3e} floor {:.6e} w {:.6e}",
                sim.time,
                e.kinetic_j / scale,
                -sim.walls[0].body.force.z,
                weight
            );
        }
        // Translational energy only: a sphere spinning about its contact normal keeps its
        // spin forever (Hertz-Mindlin has no twisting resistance) without loading anything,
        // and a rattler rolling on the bed's top keeps rolling (no rolling resistance):
        // "at rest" is the translational energy 2e-7 of the bed's m g d.
        if sim.time > 0.3 && e.kinetic_j < 2e-7 * scale {
            return;
        }
    }
    panic!("bed did not come to rest by t = {max_time} s");
}

#[test]
fn settled_bed_loads_the_floor_with_its_weight() {
    let mut sim = bed(vec![]);
    settle(&mut sim, 3.0);
    let weight: f64 = sim.particles.mass.iter().sum::<f64>() * 9.81;
    let fz = -sim.walls[0].body.force.z;
    eprintln!(
        "settled at t = {:.3} s: floor force {fz:.6e} N, weight {weight:.6e} N, error {:+.2e}",
        sim.time,
        fz / weight - 1.0
    );
    assert!((fz / weight - 1.0).abs() < 1e-3);
}

#[test]
fn loaded_lid_balances_its_load() {
    let load = 0.5; // N, about 1.7x the bed's weight
    let lid = Wall::new(
        Shape::Plane {
            point: Vec3::new(0.0, 0.0, 0.045),
            normal: -Vec3::z(),
        },
        0,
        Body::new(
            "lid",
            Vec3::zeros(),
            Some(Load {
                force_n: [0.0, 0.0, -load],
                mass_kg: 2e-3,
            }),
            None,
        ),
    );
    let mut sim = bed(vec![lid]);
    settle(&mut sim, 5.0);
    let weight: f64 = sim.particles.mass.iter().sum::<f64>() * 9.81;
    let lid_fz = sim.walls[1].body.force.z;
    let floor_fz = -sim.walls[0].body.force.z;
    eprintln!(
        "lid contact force {lid_fz:.6e} N for load {load} N; floor {floor_fz:.6e} N vs {:.6e}",
        load + weight
    );
    assert!((lid_fz / load - 1.0).abs() < 1e-3, "lid force {lid_fz}");
    assert!(
        (floor_fz / (load + weight) - 1.0).abs() < 1e-3,
        "floor force {floor_fz}"
    );
    assert!(
        sim.walls[1].body.displacement.z < -0.02,
        "the lid must have come down onto the bed"
    );
}
