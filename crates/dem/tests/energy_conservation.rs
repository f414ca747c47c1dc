//! Elastic (e = 1), frictionless spheres in a dense periodic box: total energy is conserved
//! to 1e-3 over 100,000 steps at the default dt, and the error is second order in dt.
mod common;
use common::*;
use dem::geometry::domain::Domain;
use dem::setup::packing::{random_packing, SizeDistribution};
use dem::Vec3;
use rand::{Rng, SeedableRng};

/// 2,000 elastic, frictionless spheres (d = 1.0-1.5 mm) at solid fraction ~0.35 in a
/// triply periodic box, with random velocities of ~0.5 m/s: a dense granular gas in which
/// every sphere collides tens of times during the run.
fn dense_box(dt_factor: f64, steps: u64) -> f64 {
    let l = 0.018;
    let domain = Domain {
        lo: Vec3::zeros(),
        hi: Vec3::repeat(l),
        periodic: [true; 3],
    };
    let dist = SizeDistribution::Uniform {
        min_m: 1.0e-3,
        max_m: 1.5e-3,
    };
    let placed = random_packing(
        2000,
        &dist,
        (domain.lo, domain.hi),
        &domain,
        11,
        200_000_000,
        "test",
    )
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let spheres: Vec<_> = placed
        .iter()
        .map(|&(x, r)| {
            let v = Vec3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            );
            sphere(x, v, r)
        })
        .collect();
    let m = granite(1.0, 0.0);
    let dt = dt_factor * 0.2 * dem::engine::timestep::rayleigh_step(0.5e-3, &m);
    let mut sim = build(&spheres, m, domain, vec![], Vec3::zeros(), dt);
    let e0 = sim.energy().mechanical_j();
    let mut worst: f64 = 0.0;
    let mut sq = 0.0;
    let (mut contact_sum, mut samples) = (0usize, 0usize);
    // Sample at the same physical times whatever dt is.
    let every = (100.0 / dt_factor).round() as u64;
    for k in 1..=steps {
        sim.step().unwrap();
        if k % every == 0 {
            let dev = (sim.energy().mechanical_j() - e0).abs() / e0;
            worst = worst.max(dev);
            sq += dev * dev;
            contact_sum += sim.contact_counts().0;
            samples += 1;
        }
    }
    let mean_contacts = contact_sum as f64 / samples as f64;
    let rms = (sq / samples as f64).sqrt();
    eprintln!(
        "dt factor {dt_factor}: {steps} steps, max |dE|/E0 = {worst:.3e}, rms {rms:.3e}, {mean_contacts:.1} contacts at any instant, {} rebuilds",
        sim.neighbours.rebuilds
    );
    assert!(
        mean_contacts > 10.0,
        "the box must be dense enough to hold contacts ({mean_contacts})"
    );
    worst
}

#[test]
fn elastic_frictionless_box_conserves_energy_second_order() {
    let coarse = dense_box(1.0, 100_000);
    assert!(coarse < 1e-3, "relative energy drift {coarse:.3e}");
    // Same physical time at half the step.
    let fine = dense_box(0.5, 200_000);
    let ratio = coarse / fine;
    eprintln!("dense box: energy error ratio for dt/2: {ratio:.2}");
    // Velocity Verlet is second order; here the error left after collisions dominates and
    // converges faster (measured ~8x, see README), so we assert "at least second order".
    assert!(
        ratio > 3.0,
        "expected at least ~4x (second order), got {ratio:.2}"
    );
}

/// Largest energy deviation during one elastic head-on collision, relative to the energy.
fn collision_fluctuation(dt_factor: f64) -> f64 {
    let r = 1e-3;
    let m = granite(1.0, 0.0);
    let dt = dt_factor * 0.2 * dem::engine::timestep::rayleigh_step(0.5e-3, &m);
    let a = sphere(Vec3::new(-r - 1e-6, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0), r);
    let b = sphere(Vec3::new(r + 1e-6, 0.0, 0.0), Vec3::new(-0.5, 0.0, 0.0), r);
    let mut sim = build(&[a, b], m, open_domain(0.05), vec![], Vec3::zeros(), dt);
    let e0 = sim.energy().mechanical_j();
    let mut worst: f64 = 0.0;
    while sim.time < 2e-5 {
        sim.step().unwrap();
        worst = worst.max((sim.energy().mechanical_j() - e0).abs() / e0);
    }
    worst
}

#[test]
fn energy_fluctuation_in_contact_is_second_order() {
    // The in-contact deviation of velocity Verlet is the O(dt^2) shadow-energy term.
    let (c, f) = (collision_fluctuation(0.5), collision_fluctuation(0.25));
    eprintln!(
        "collision: max |dE|/E {c:.3e} at dt/2, {f:.3e} at dt/4, ratio {:.2}",
        c / f
    );
    assert!(c < 1e-2);
    assert!((c / f - 4.0).abs() < 0.5, "expected ~4x, got {:.2}", c / f);
}
