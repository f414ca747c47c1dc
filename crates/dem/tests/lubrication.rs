//! Lubrication forces against Reynolds' law and the sphere-plane formula, the dry limit,
//! and stability at the top viscosity of Table 2.
mod common;
use common::*;
use dem::engine::simulation::Simulation;
use dem::geometry::particles::Particles;
use dem::physics::lubrication::{ConstantViscosity, LogCoefficient, LubricationLaw, Viscosity};
use dem::Vec3;
use std::f64::consts::PI;

fn scene_text(eta: f64, gravity: f64, h0: f64) -> String {
    format!(
        r#"
schema_version = 1
[time]
duration_s = 1.0
dt_safety = 0.5
[domain]
lo_m = [-0.01, -0.01, -0.01]
hi_m = [0.01, 0.01, 0.01]
gravity_m_s2 = [0.0, 0.0, -{gravity}]
[[material]]
name = "granite"
friction = 0.1
[fluid]
viscosity_pa_s = {eta}
[[particle]]
pos_m = [0.0, 0.0, 0.0]
radius_m = 1.0e-4
fixed = true
[[particle]]
pos_m = [0.0, 0.0, {z}]
radius_m = 1.0e-4
"#,
        z = 2.0e-4 + h0
    )
}

/// A sphere pushed by a constant force F (its weight) onto a fixed equal sphere through a
/// fluid: with inertia negligible, dh/dt = -F h / (6 pi eta R*^2) (Reynolds), so ln h falls
/// linearly at rate F / (6 pi eta R*^2) while h_min < h < h_max.
#[test]
fn squeeze_film_follows_reynolds() {
    squeeze_film_against_reynolds(1);
}

/// The same squeeze film with the coating applied every 10 steps as 10 steps' impulse
/// (multiple time stepping), at eta = 0.24 Pa s: the film's rate is the same law to the
/// single-step test's 2 %. The impulse form's error grows with k dt c / m, the fraction of
/// the damping time one period spans: at eta = 10 Pa s (the single-step test's stiff case)
/// the film runs 4 % slow at k = 10, which is the lever's limit (docs/performance.md), not
/// a pass.
#[test]
fn squeeze_film_follows_reynolds_with_the_coating_every_10_steps() {
    squeeze_film_against_reynolds(10);
}

fn squeeze_film_against_reynolds(every: u32) {
    // <d> = 0.2 mm: h_min = 0.02 mm, h_max = 0.2 mm. Gravity scaled with eta so both cases
    // run at the same rate (~9.6 1/s); m/c * rate < 2e-3 (inertia negligible).
    let cases: &[(f64, f64)] = if every == 1 {
        &[(0.24, 9.81), (10.0, 9.81 * 10.0 / 0.24)]
    } else {
        &[(0.24, 9.81)]
    };
    for &(eta, g) in cases {
        let text = scene_text(eta, g, 1.9e-4).replace(
            "[fluid]\n",
            &format!("[fluid]\nlubrication_every_steps = {every}\n"),
        );
        let scene = dem::io::scene::Scene::from_toml(&text, "inline").unwrap();
        let (mut sim, _) = scene.build().unwrap();
        assert_eq!(sim.lubrication_every_steps(), every);
        let law = sim.lubrication.unwrap();
        assert!((law.h_min_m - 2e-5).abs() < 1e-18 && (law.h_max_m - 2e-4).abs() < 1e-18);
        let (a, b) = (by_id(&sim, 0), by_id(&sim, 1));
        let mass = sim.particles.mass[b];
        let r_eff: f64 = 0.5e-4;
        let rate = mass * g / (6.0 * PI * eta * r_eff * r_eff);
        let gap = |s: &Simulation| (s.particles.pos[b] - s.particles.pos[a]).norm() - 2e-4;
        let mut samples = Vec::new();
        while gap(&sim) > 1.2e-5 {
            for _ in 0..200 {
                sim.step().unwrap();
            }
            samples.push((sim.time, gap(&sim)));
        }
        let mut checked = 0;
        for w in samples.windows(2) {
            let ((t0, h0), (t1, h1)) = (w[0], w[1]);
            let hm = 0.5 * (h0 + h1);
            if hm > 1.5 * law.h_min_m && hm < 0.7 * law.h_max_m {
                let measured = -(h1 / h0).ln() / (t1 - t0);
                let err = measured / rate - 1.0;
                assert!(err.abs() < 0.02, "eta {eta}: at h = {hm:.3e} m, d ln h/dt = {measured:.4} vs {rate:.4} ({err:+.2e})");
                checked += 1;
            }
        }
        eprintln!(
            "squeeze film eta {eta} Pa s, coating every {every} steps: {checked} intervals checked against rate {rate:.4} 1/s"
        );
        assert!(checked > 20);
    }
}

/// A sphere translating parallel to a plane at fixed gap h, without spin: the force is
/// -6 pi eta R v [(8/15) ln(R/h) + 0.9588] along v (sphere-plane limit R* = R), no normal
/// part, and the torque is R n x F_t.
#[test]
fn sphere_sliding_along_wall_matches_formula() {
    let (r, h, v, eta) = (1e-3, 3e-4, 0.02, 0.24);
    let m = granite(0.5, 0.1);
    let mut p = Particles::default();
    p.push(
        sphere(Vec3::new(0.0, 0.0, r + h), Vec3::new(v, 0.0, 0.0), r),
        m.density_kg_m3,
    );
    let mut sim = Simulation::new(
        p,
        open_domain(0.05),
        vec![m],
        dem::physics::material::DampingModel::TsujiClamped,
        vec![floor(0.0)],
        vec![],
        Vec3::zeros(),
        1e-8,
        1e-4,
        100.0,
    );
    sim.set_lubrication(LubricationLaw {
        viscosity: Viscosity::Constant(ConstantViscosity { eta_pa_s: eta }),
        h_min_m: 2e-4,
        h_max_m: 2e-3,
        wall_h_max_m: 2e-3,
        log_coefficient: LogCoefficient::PaperPlane,
        max_shear_rate_1_s: None,
    });
    sim.initialize();
    let f = sim.particles.force[0];
    let t = sim.particles.torque[0];
    let ft = -6.0 * PI * eta * r * v * (8.0 / 15.0 * (r / h).ln() + 0.9588);
    let expect_t = r * (-Vec3::z()).cross(&Vec3::new(ft, 0.0, 0.0));
    eprintln!(
        "sliding along wall: F {:?} vs {ft:.6e}; torque {:?} vs {:?}",
        f.as_slice(),
        t.as_slice(),
        expect_t.as_slice()
    );
    assert!((f.x / ft - 1.0).abs() < 1e-9, "{} vs {ft}", f.x);
    assert!(f.y.abs() < 1e-9 * ft.abs() && f.z.abs() < 1e-9 * ft.abs());
    assert!((t - expect_t).norm() < 1e-9 * expect_t.norm());
    assert!(
        (sim.walls[0].body.force.x + ft).abs() < 1e-9 * ft.abs(),
        "the wall feels the reaction"
    );
}

fn impact_restitution(eta: Option<f64>) -> f64 {
    let fluid = eta
        .map(|e| format!("[fluid]\nviscosity_pa_s = {e}\n"))
        .unwrap_or_default();
    let text = two_sphere_scene(0.5, 3.0e-5, 0.5, -0.5, false, &fluid);
    let scene = dem::io::scene::Scene::from_toml(&text, "inline").unwrap();
    let (mut sim, info) = scene.build().unwrap();
    for _ in 0..info.steps {
        sim.step().unwrap();
    }
    let (a, b) = (by_id(&sim, 0), by_id(&sim, 1));
    (sim.particles.vel[b].x - sim.particles.vel[a].x) / 1.0
}

#[test]
fn vanishing_viscosity_recovers_dry_restitution() {
    let dry = impact_restitution(None);
    let wet = impact_restitution(Some(1e-7));
    eprintln!("dry restitution {dry:.6}, eta = 1e-7 Pa s: {wet:.6}");
    assert!((wet / dry - 1.0).abs() < 0.005);
    // And a real binder viscosity does change it (the test can fail).
    let binder = impact_restitution(Some(0.24));
    eprintln!("eta = 0.24 Pa s: {binder:.6}");
    assert!(
        binder < 0.99 * dry,
        "0.24 Pa s should damp the rebound: {binder}"
    );
}

/// FAM spheres (d = 1.0-1.5 mm) in a periodic box at eta = 10 Pa s (1e4 cP, the top of
/// Table 2), default h_min = <d>/10, at the contact time step: 100,000 steps stay finite
/// and never gain energy.
#[test]
fn top_viscosity_is_stable_at_the_contact_step() {
    let text = r#"
schema_version = 1
seed = 4
[time]
duration_s = 1.0
dt_safety = 0.2
[output]
progress = false
[domain]
lo_m = [0.0, 0.0, 0.0]
hi_m = [0.008, 0.008, 0.008]
periodic = [true, true, true]
[[material]]
name = "granite"
[fluid]
viscosity_pa_s = 10.0
[[packing]]
count = 150
box_lo_m = [0.0, 0.0, 0.0]
box_hi_m = [0.008, 0.008, 0.008]
diameter = { distribution = "uniform", min_m = 1.0e-3, max_m = 1.5e-3 }
velocity_m_s = [0.0, 0.0, 0.0]
"#;
    let scene = dem::io::scene::Scene::from_toml(text, "inline").unwrap();
    let (mut sim, info) = scene.build().unwrap();
    let contact_step = 0.2 * info.limits.rayleigh_s.min(info.limits.hertz_s);
    assert_eq!(
        sim.dt, contact_step,
        "the contact step must govern: {:?}",
        info.limits
    );
    // Stir: random velocities of ~0.5 m/s.
    for (k, v) in sim.particles.vel.iter_mut().enumerate() {
        let s = |a: f64| (k as f64 * a).fract() - 0.5;
        *v = Vec3::new(s(0.618), s(0.414), s(0.732));
    }
    sim.initialize();
    let e0 = sim.energy().mechanical_j();
    let mut close_pairs = 0usize;
    for k in 0..100_000 {
        sim.step().unwrap();
        if k % 1000 == 0 {
            let e = sim.energy();
            assert!(
                e.mechanical_j().is_finite() && e.mechanical_j() <= e0 * (1.0 + 1e-9),
                "energy grew at step {k}: {e:?}"
            );
            let p = &sim.particles;
            let shifts = sim.domain.shift_table();
            for i in 0..p.len() {
                for q in sim.pairs.row(i) {
                    let j = sim.pairs.partner[q] as usize;
                    let d = (p.pos[j] + shifts[sim.pairs.shift[q] as usize] - p.pos[i]).norm();
                    if d - p.radius[i] - p.radius[j] < sim.lubrication.unwrap().h_min_m {
                        close_pairs += 1;
                    }
                }
            }
        }
    }
    let e = sim.energy();
    eprintln!(
        "eta 10 Pa s, dt {:.3e} s (lubrication limit {:.3e} s): energy {:.3e} -> {:.3e} J, {close_pairs} pair samples at h < h_min",
        sim.dt, info.limits.lubrication_s, e0, e.mechanical_j()
    );
    assert!(close_pairs > 0, "the run must visit gaps below h_min");
}

/// `pair_force_split` separates a pair's force: two equal spheres overlapping by delta and
/// approaching at v_n in a fluid. Lubrication part: Reynolds 6 pi eta R*^2 v_n / h at the
/// clamped gap h_min; contact part: the engine's own total minus that; both parts sum to
/// the force the integrator applied (bit for bit up to one rounding).
#[test]
fn force_split_separates_contact_and_lubrication() {
    let (r, delta, v, eta) = (1e-3, 1e-6, 0.01, 0.24);
    let m = granite(0.5, 0.1);
    let mut p = Particles::default();
    p.push(
        sphere(Vec3::zeros(), Vec3::new(0.0, 0.0, v), r),
        m.density_kg_m3,
    );
    p.push(
        sphere(Vec3::new(0.0, 0.0, 2.0 * r - delta), Vec3::zeros(), r),
        m.density_kg_m3,
    );
    let mut sim = Simulation::new(
        p,
        open_domain(0.05),
        vec![m],
        dem::physics::material::DampingModel::TsujiClamped,
        vec![],
        vec![],
        Vec3::zeros(),
        1e-8,
        1e-4,
        100.0,
    );
    let (h_min, h_max) = (2e-4, 2e-3);
    sim.set_lubrication(LubricationLaw {
        viscosity: Viscosity::Constant(ConstantViscosity { eta_pa_s: eta }),
        h_min_m: h_min,
        h_max_m: h_max,
        wall_h_max_m: h_max,
        log_coefficient: LogCoefficient::PaperPlane,
        max_shear_rate_1_s: None,
    });
    sim.initialize();
    let split = sim.pair_force_split();
    assert_eq!(split.len(), 1, "one pair acts");
    let (i, _, contact, lub) = split[0];
    let r_eff = 0.5 * r;
    // Sphere i approaches j: the film pushes i back (sign of -v on i).
    let sign = if sim.particles.id[i] == 0 { -1.0 } else { 1.0 };
    let reynolds = sign * 6.0 * PI * eta * r_eff * r_eff * v / h_min;
    assert!(
        (lub.z / reynolds - 1.0).abs() < 1e-9,
        "lubrication {} vs Reynolds {reynolds}",
        lub.z
    );
    assert!(lub.x.abs() < 1e-12 && lub.y.abs() < 1e-12);
    // The contact part repels i from j (Hertz, overlap delta) and is much larger here.
    assert!(
        contact.z * sign > 0.0,
        "contact {} pushes i away from j",
        contact.z
    );
    assert!(contact.z.abs() > 10.0 * lub.z.abs());
    let total = sim.particles.force[i];
    assert!((contact + lub - total).norm() <= 1e-12 * total.norm());
}

/// The wall's reach (`fluid.wall_h_max_m`) is its own: a sphere approaching a plane at a
/// gap inside it feels the sphere-plane Reynolds force 6 pi eta R^2 v / h (R* = R) and the
/// wall the opposite; the same sphere at a gap beyond it (but inside the pairs' h_max)
/// feels nothing from the wall. Unset, the wall reaches as far as the pairs.
#[test]
fn wall_lubrication_reaches_wall_h_max() {
    let (r, v, eta, gap) = (1e-3, 0.01, 0.24, 5e-4);
    let scene = |wall_reach: Option<f64>| {
        let text = format!(
            r#"
schema_version = 1
[time]
duration_s = 1.0e-3
dt_s = 1.0e-8
[domain]
lo_m = [-0.01, -0.01, -0.01]
hi_m = [0.01, 0.01, 0.01]
[fluid]
viscosity_pa_s = {eta}
h_min_m = 1.0e-4
h_max_m = 1.0e-3
{reach}
[[wall]]
type = "plane"
point_m = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
[[particle]]
pos_m = [0.0, 0.0, {z}]
radius_m = {r}
vel_m_s = [0.0, 0.0, -{v}]
"#,
            z = r + gap,
            reach = wall_reach.map_or(String::new(), |w| format!("wall_h_max_m = {w}")),
        );
        let (mut sim, _) = dem::io::scene::Scene::from_toml(&text, "inline")
            .unwrap()
            .build()
            .unwrap();
        sim.step().unwrap();
        sim
    };
    let reynolds = 6.0 * PI * eta * r * r * v / gap;
    for reach in [None, Some(6e-4)] {
        let sim = scene(reach);
        let f = sim.walls[0].body.force.z;
        // One step of 1e-8 s moves the sphere by 1e-10 m: the gap is 5e-4 m to 1e-6.
        assert!(
            (-f / reynolds - 1.0).abs() < 1e-5,
            "reach {reach:?}: wall force {f}, Reynolds {reynolds}"
        );
    }
    let sim = scene(Some(4e-4));
    assert_eq!(sim.walls[0].body.force.z, 0.0);
    assert!(
        sim.lubrication.unwrap().h_max_m > gap,
        "the pairs reach the gap"
    );
    let bad = dem::io::scene::Scene::from_toml(
        "schema_version = 1\n[time]\nduration_s = 1.0\n[domain]\nlo_m = [0.0, 0.0, 0.0]\nhi_m = [1.0, 1.0, 1.0]\n[fluid]\nviscosity_pa_s = 1.0\nh_min_m = 1.0e-4\nwall_h_max_m = 5.0e-5\n[[particle]]\npos_m = [0.5, 0.5, 0.5]\nradius_m = 1.0e-3\n",
        "inline",
    )
    .unwrap()
    .build()
    .unwrap_err()
    .to_string();
    assert!(bad.contains("fluid.wall_h_max_m"), "{bad}");
}

/// `fluid.lubrication_every_steps` outside 1..=100 is refused, naming the field and range.
#[test]
fn lubrication_every_steps_out_of_range_is_refused() {
    for k in [0, 101] {
        let text = scene_text(0.24, 9.81, 1.9e-4).replace(
            "[fluid]\n",
            &format!("[fluid]\nlubrication_every_steps = {k}\n"),
        );
        let scene = dem::io::scene::Scene::from_toml(&text, "inline").unwrap();
        let err = scene.build().expect_err("refused").to_string();
        assert!(
            err.contains("fluid.lubrication_every_steps") && err.contains("1..=100"),
            "{err}"
        );
    }
}
