//! The simulation clock: time is step x dt for a constant dt (no summed rounding) and runs on
//! from the moment dt changes (`Simulation::set_dt`). Before that fix a lowered dt sent the
//! clock back to step x new dt, and with it every wall's prescribed motion.
use dem::io::scene::Scene;

const SCENE: &str = r#"
schema_version = 1
seed = 1
[time]
duration_s = 1.0
[output]
progress = false
[domain]
lo_m = [0.0, 0.0, 0.0]
hi_m = [0.01, 0.01, 0.01]
gravity_m_s2 = [0.0, 0.0, -9.81]
[[material]]
name = "granite"
[[particle]]
pos_m = [0.005, 0.005, 0.005]
radius_m = 0.5e-3
"#;

#[test]
fn time_runs_on_across_a_change_of_dt() {
    let (mut sim, _) = Scene::from_toml(SCENE, "inline").unwrap().build().unwrap();
    let dt = sim.dt;
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    // Constant dt: exactly step x dt.
    assert_eq!(sim.time, 1000.0 * dt);
    let t0 = sim.time;
    sim.set_dt(0.25 * dt);
    for _ in 0..400 {
        sim.step().unwrap();
    }
    assert_eq!(sim.time, t0 + 400.0 * (0.25 * dt));
    // A free fall from rest over the whole run: v = g t (velocity Verlet is exact for a
    // constant force), so the velocity and the clock agree.
    let v = sim.particles.vel[0].z;
    assert!(
        (v / (-9.81 * sim.time) - 1.0).abs() < 1e-9,
        "{v} vs {}",
        -9.81 * sim.time
    );
}
