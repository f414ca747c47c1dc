//! A sphere thrown sliding without spin on a frictional plane: it decelerates at mu g and
//! rolls without slip from 5/7 of its initial speed on (rigid-body theory).
mod common;
use common::*;
use dem::Vec3;

#[test]
fn sliding_decelerates_at_mu_g_and_rolls_at_five_sevenths() {
    let (mu, g, v0, r): (f64, f64, f64, f64) = (0.1, 9.81, 0.5, 5e-3);
    let m = granite(0.5, mu);
    let mass = m.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    // Start at the static Hertz overlap so the normal force is mg from the first step.
    let kn = 4.0 / 3.0 * m.youngs_modulus_pa / (2.0 * (1.0 - 0.04)) * r.sqrt();
    let delta = (mass * g / kn).powf(2.0 / 3.0);
    let s = sphere(Vec3::new(0.0, 0.0, r - delta), Vec3::new(v0, 0.0, 0.0), r);
    let dt = 0.2 * dem::engine::timestep::rayleigh_step(r, &m);
    let mut sim = build(
        &[s],
        m,
        open_domain(1.0),
        vec![floor(0.0)],
        Vec3::new(0.0, 0.0, -g),
        dt,
    );
    let t_slide = 2.0 * v0 / (7.0 * mu * g);
    let mut samples = Vec::new();
    while sim.time < 1.5 * t_slide {
        sim.step().unwrap();
        samples.push((sim.time, sim.particles.vel[0].x, sim.particles.omega[0].y));
    }
    // Deceleration: least-squares slope of v_x over the middle of the sliding phase.
    let mid: Vec<_> = samples
        .iter()
        .filter(|s| s.0 > 0.1 * t_slide && s.0 < 0.8 * t_slide)
        .collect();
    let nf = mid.len() as f64;
    let (mt, mv) = (
        mid.iter().map(|s| s.0).sum::<f64>() / nf,
        mid.iter().map(|s| s.1).sum::<f64>() / nf,
    );
    let slope = mid.iter().map(|s| (s.0 - mt) * (s.1 - mv)).sum::<f64>()
        / mid.iter().map(|s| (s.0 - mt).powi(2)).sum::<f64>();
    let decel_err = -slope / (mu * g) - 1.0;
    // Rolling: mean speed over the last fifth, and no slip (v = omega r).
    let tail: Vec<_> = samples.iter().filter(|s| s.0 > 1.3 * t_slide).collect();
    let v_roll = tail.iter().map(|s| s.1).sum::<f64>() / tail.len() as f64;
    let w_roll = tail.iter().map(|s| s.2).sum::<f64>() / tail.len() as f64;
    let roll_err = v_roll / (5.0 / 7.0 * v0) - 1.0;
    eprintln!("sliding: deceleration error {decel_err:+.2e}, rolling speed error {roll_err:+.2e}, slip {:.2e}", (v_roll - w_roll * r) / v_roll);
    assert!(
        decel_err.abs() < 0.01,
        "deceleration {:.5} vs mu g {:.5}",
        -slope,
        mu * g
    );
    assert!(
        roll_err.abs() < 0.01,
        "rolling speed {v_roll:.5} vs {:.5}",
        5.0 / 7.0 * v0
    );
    assert!(
        ((v_roll - w_roll * r) / v_roll).abs() < 0.01,
        "still slipping: v {v_roll} omega r {}",
        w_roll * r
    );
}
