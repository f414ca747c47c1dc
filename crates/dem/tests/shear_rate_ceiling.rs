//! The lubrication's shear-rate ceiling (`[fluid] max_shear_rate_1_s`, `dem::physics::lubrication`).
//!
//! A coarse packing coated by the paper's Table 2 closure (Eqs. 12-13), whose viscosity grows
//! with the pair shear rate: evaluated at the impact speed, the explicit lubrication limit
//! is below the contact time step. With `"contact_step"` the scene keeps the contact step
//! and sets the ceiling to the highest rate at which the limit still covers it; the run is
//! then stable (the lubrication only dissipates: the mechanical energy of a stirred,
//! gravity-free packing never grows) and the forces of pairs below the ceiling are unchanged.
use dem::engine::timestep::lubrication_step;
use dem::Vec3;

fn scene(ceiling: &str) -> String {
    let closure = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../reference/paper-table2.toml"
    );
    format!(
        r#"
schema_version = 1
seed = 3
[time]
duration_s = 1.0
dt_safety = 0.2
max_impact_speed_m_s = 2.0
[output]
progress = false
[domain]
lo_m = [0.0, 0.0, 0.0]
hi_m = [0.024, 0.024, 0.024]
periodic = [true, true, true]
[[material]]
name = "granite"
youngs_modulus_pa = 2.9e9
[fluid]
closure_file = "{closure}"
coating = {{ eta_fl_pa_s = 4.8e-3, fine_diameter_m = 1.08e-3, density_kg_m3 = 2650.0, solid_fraction = 0.556 }}
h_min_m = 1.08e-4
h_max_m = 2.5e-3
{ceiling}
[[packing]]
count = 250
box_lo_m = [0.0, 0.0, 0.0]
box_hi_m = [0.024, 0.024, 0.024]
diameter = {{ distribution = "uniform", min_m = 2.36e-3, max_m = 4.75e-3 }}
velocity_m_s = [0.0, 0.0, 0.0]
"#
    )
}

fn build(
    ceiling: &str,
) -> dem::error::Result<(
    dem::engine::simulation::Simulation,
    dem::io::scene::BuiltInfo,
)> {
    dem::io::scene::Scene::from_toml(&scene(ceiling), "inline")?.build()
}

#[test]
fn contact_step_ceiling_keeps_the_contact_step_and_is_the_highest_stable_one() {
    // Without a ceiling the lubrication limit binds (the premise).
    let (open, info) = build("").unwrap();
    let contact_step = 0.2 * info.limits.rayleigh_s.min(info.limits.hertz_s);
    assert!(
        info.limits.lubrication_s < 0.5 * contact_step,
        "premise: {:?}",
        info.limits
    );
    assert_eq!(open.dt, info.limits.lubrication_s);
    assert_eq!(info.limits.shear_rate_ceiling_1_s, None);

    let (sim, info) = build("max_shear_rate_1_s = \"contact_step\"").unwrap();
    assert_eq!(sim.dt, contact_step, "{:?}", info.limits);
    let ceiling = sim.lubrication.unwrap().max_shear_rate_1_s.unwrap();
    assert_eq!(info.limits.shear_rate_ceiling_1_s, Some(ceiling));
    // Below the impact speed's rate v / h_min, above zero.
    assert!(ceiling > 0.0 && ceiling < 2.0 / 1.08e-4, "{ceiling}");
    let v = info.limits.impact_speed_m_s;
    assert!(lubrication_step(&sim, v) >= sim.dt);
    // The highest: 1e-6 above it the limit falls below the step (bisection to 1e-9).
    let mut higher = sim.clone();
    higher.lubrication.as_mut().unwrap().max_shear_rate_1_s = Some(ceiling * (1.0 + 1e-6));
    assert!(lubrication_step(&higher, v) < sim.dt);
}

#[test]
fn a_stirred_packing_under_the_ceiling_is_stable_and_only_dissipates() {
    let (mut sim, _) = build("max_shear_rate_1_s = \"contact_step\"").unwrap();
    // Stir at ~0.5 m/s: pair shear rates up to ~1e4 1/s, many above the ceiling.
    for (k, v) in sim.particles.vel.iter_mut().enumerate() {
        let s = |a: f64| (k as f64 * a).fract() - 0.5;
        *v = Vec3::new(s(0.618), s(0.414), s(0.732));
    }
    sim.initialize();
    let ceiling = sim.lubrication.unwrap().max_shear_rate_1_s.unwrap();
    let above = sim
        .lubrication_shear_rates()
        .iter()
        .filter(|&&(_, _, r)| r > ceiling)
        .count();
    assert!(above > 0, "the stirring must reach the ceiling");
    let e0 = sim.energy().mechanical_j();
    let mut last = e0;
    for k in 0..20_000 {
        sim.step().unwrap();
        if k % 500 == 0 {
            let e = sim.energy().mechanical_j();
            // Dissipation only; 1e-9 of e0 for the contacts' integration error.
            assert!(
                e.is_finite() && e <= last + 1e-9 * e0,
                "energy grew at step {k}: {e} > {last}"
            );
            last = e;
        }
    }
    assert!(last < e0, "lubrication and contacts dissipate");
}

#[test]
fn pairs_below_the_ceiling_feel_the_same_force() {
    // A fixed ceiling far above every pair's rate changes no bit of the forces.
    let (open, _) = build("").unwrap();
    let (ceiled, _) = build("max_shear_rate_1_s = 1.0e12").unwrap();
    assert_eq!(open.particles.force, ceiled.particles.force);
}

#[test]
fn a_bad_ceiling_is_refused_by_name() {
    for bad in ["-5.0", "0.0", "\"fastest\""] {
        let err = match build(&format!("max_shear_rate_1_s = {bad}")) {
            Ok(_) => panic!("{bad} accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            err.contains("max_shear_rate_1_s") || err.contains("contact_step"),
            "{bad}: {err}"
        );
    }
}
