//! Two-sphere head-on impact against Hertz theory (DESIGN.md section 5, rung 1).
mod common;
use common::*;
use dem::Vec3;

/// I = int_0^1 du / sqrt(1 - u^{5/2}), by u = 1 - s^2 (removes the endpoint singularity).
fn hertz_integral() -> f64 {
    let n = 200_000;
    let f = |s: f64| {
        let u: f64 = 1.0 - s * s;
        if s == 0.0 {
            2.0 / (2.5f64).sqrt()
        } else {
            2.0 * s / (1.0 - u.powf(2.5)).sqrt()
        }
    };
    let h = 1.0 / n as f64;
    let mut sum = f(0.0) + f(1.0);
    for k in 1..n {
        sum += f(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

struct Impact {
    contact_time_s: f64,
    restitution: f64,
    analytic_time_s: f64,
}

fn impact(e: f64, v: f64, r: f64) -> Impact {
    let m = granite(e, 0.0);
    let mass = m.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let (r_eff, m_eff) = (0.5 * r, 0.5 * mass);
    let e_star = m.youngs_modulus_pa / (2.0 * (1.0 - m.poisson_ratio.powi(2)));
    let delta_max = (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4);
    let analytic = 2.0 * delta_max / v * hertz_integral();
    let dt = analytic / 4000.0;
    let gap = 0.25 * v * analytic; // meet after a quarter contact time
    let a = sphere(
        Vec3::new(-r - 0.5 * gap, 0.0, 0.0),
        Vec3::new(0.5 * v, 0.0, 0.0),
        r,
    );
    let b = sphere(
        Vec3::new(r + 0.5 * gap, 0.0, 0.0),
        Vec3::new(-0.5 * v, 0.0, 0.0),
        r,
    );
    let mut sim = build(&[a, b], m, open_domain(0.05), vec![], Vec3::zeros(), dt);
    let (ia, ib) = (by_id(&sim, 0), by_id(&sim, 1));
    let overlap = |s: &dem::engine::simulation::Simulation| {
        2.0 * r - (s.particles.pos[ib] - s.particles.pos[ia]).norm()
    };
    let mut prev = overlap(&sim);
    let (mut t_in, mut t_out) = (None, None);
    for _ in 0..20_000 {
        sim.step().unwrap();
        let ov = overlap(&sim);
        // Linear interpolation of the crossing inside the step.
        if prev <= 0.0 && ov > 0.0 && t_in.is_none() {
            t_in = Some(sim.time - dt * ov / (ov - prev));
        }
        if prev > 0.0 && ov <= 0.0 && t_in.is_some() {
            t_out = Some(sim.time - dt * ov / (ov - prev));
            break;
        }
        prev = ov;
    }
    for _ in 0..10 {
        sim.step().unwrap();
    }
    let v_sep = sim.particles.vel[ib].x - sim.particles.vel[ia].x;
    Impact {
        contact_time_s: t_out.expect("spheres separated") - t_in.expect("spheres touched"),
        restitution: v_sep / v,
        analytic_time_s: analytic,
    }
}

#[test]
fn integral_constant_matches_literature() {
    // t_c = 2.94 delta_max / v in the Hertz literature: 2 I = 2.943.
    assert!((2.0 * hertz_integral() - 2.9432).abs() < 1e-3);
}

#[test]
fn undamped_contact_time_within_one_percent_of_hertz() {
    for (v, r) in [(1.0, 1e-3), (0.1, 5e-3)] {
        let im = impact(1.0, v, r);
        let err = im.contact_time_s / im.analytic_time_s - 1.0;
        eprintln!(
            "hertz impact v {v} r {r}: t_c {:.6e} s vs {:.6e} s ({err:+.2e})",
            im.contact_time_s, im.analytic_time_s
        );
        assert!(
            err.abs() < 0.01,
            "v {v} r {r}: contact time error {err:.2e}"
        );
        assert!(
            (im.restitution - 1.0).abs() < 1e-3,
            "elastic restitution {}",
            im.restitution
        );
    }
}

#[test]
fn restitution_within_two_percent_of_configured() {
    for e in [0.3, 0.5, 0.9] {
        for v in [0.05, 1.0] {
            let im = impact(e, v, 1e-3);
            let err = im.restitution / e - 1.0;
            eprintln!(
                "restitution e {e} v {v}: measured {:.5} ({err:+.2e})",
                im.restitution
            );
            assert!(
                err.abs() < 0.02,
                "e {e} v {v}: measured {} ({err:.2e})",
                im.restitution
            );
        }
    }
}

/// A sphere hitting a `fixed` sphere (a one-member driven body) rebounds at e times its
/// speed: the contact sees the free sphere's mass, as for an infinitely heavy partner.
#[test]
fn rebound_from_fixed_sphere_has_configured_restitution() {
    for e in [0.3, 0.9] {
        let text = two_sphere_scene(e, 2.0e-5, 1.0, 0.0, true, "");
        let scene = dem::io::scene::Scene::from_toml(&text, "inline").unwrap();
        let (mut sim, info) = scene.build().unwrap();
        for _ in 0..info.steps {
            sim.step().unwrap();
        }
        let (a, b) = (by_id(&sim, 0), by_id(&sim, 1));
        let v = sim.particles.vel[a].x;
        assert!(
            sim.particles.pos[b].x == 0.0010025,
            "the fixed sphere moved"
        );
        eprintln!("rebound from fixed sphere, e {e}: {:.5}", -v);
        assert!((-v / e - 1.0).abs() < 0.02, "rebound {} for e {e}", -v);
    }
}
