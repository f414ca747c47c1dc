//! `compactor bench-scene` (issue 41): a small mould's run, stopped after its first
//! gyration, written as a `dem` scene. The scene, built by the engine, must be the run's
//! state: the same spheres bit for bit (positions, velocities, spins, radii, by id; TOML
//! floats round-trip exactly), each wall at the same place and turned the same way at the
//! scene's t = 0 as at the run's time (within 1e-12 m and 1e-12 rad: the phase is moved by
//! rate x t, one rounding), the same time step, coating law and coating time stepping.
use dem::geometry::walls::Shape;

mod common;

fn config() -> String {
    common::small_mould_config(
        r#"gyrations = 2
snapshot_every_gyrations = 0
levers = { lubrication_every_steps = 3 }"#,
        r#"[[binder]]
name = "b240"
eta_fl_pa_s = 0.24"#,
    )
}

fn reference_point(shape: &Shape) -> dem::Vec3 {
    match *shape {
        Shape::Plane { point, .. } => point,
        Shape::Disc { center, .. } | Shape::Cylinder { center, .. } => center,
    }
}

#[test]
fn an_exported_run_builds_to_the_same_state() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("pipeline.toml");
    std::fs::write(&cfg, config()).unwrap();
    let out = tmp.path().join("compaction");
    let opts = compactor::record::RunOptions {
        out: out.clone(),
        quiet: true,
        stop_after_gyrations: Some(1),
        ..Default::default()
    };
    // Stopped after one gyration: the checkpoint is in the gyrations.
    assert!(!compactor::outputs::run_all(&cfg, &opts).unwrap());
    let scene = tmp.path().join("scene.toml");
    let (run, done) = compactor::bench_scene::export(&cfg, &opts, "b240", 2.0, &scene).unwrap();
    assert_eq!(done, 1);
    let text = std::fs::read_to_string(&scene).unwrap();
    let built = dem::io::scene::Scene::from_toml(&text, "the exported scene")
        .unwrap()
        .build()
        .unwrap()
        .0;
    // The spheres, by id.
    let by_id = |p: &dem::geometry::particles::Particles| {
        let mut k: Vec<usize> = (0..p.len()).collect();
        k.sort_by_key(|&k| p.id[k]);
        k.iter()
            .map(|&k| (p.pos[k], p.vel[k], p.omega[k], p.radius[k], p.material[k]))
            .collect::<Vec<_>>()
    };
    assert_eq!(by_id(&built.particles), by_id(&run.particles));
    // The walls: placed and turned alike at t = 0 of the scene and at the run's time.
    assert_eq!(built.walls.len(), run.walls.len());
    for (b, r) in built.walls.iter().zip(&run.walls) {
        assert_eq!(b.body.name, r.body.name);
        let at_b = b.body.place(&reference_point(&b.shape), built.time);
        let at_r = r.body.place(&reference_point(&r.shape), run.time);
        assert!(
            (at_b - at_r).norm() < 1e-12,
            "{}: {at_b} vs {at_r}",
            b.body.name
        );
        let turn = b.body.rotation(built.time).matrix() - r.body.rotation(run.time).matrix();
        assert!(
            turn.norm() < 1e-12,
            "{}: rotation off by {turn}",
            b.body.name
        );
        assert_eq!(b.body.load, r.body.load, "{}", b.body.name);
        assert_eq!(b.body.velocity, r.body.velocity, "{}", b.body.name);
    }
    // Gravity on, the time step, the coating law (with its ceiling) and its time stepping.
    assert_eq!(built.gravity, run.gravity);
    assert_eq!(built.dt, run.dt);
    assert_eq!(built.lubrication, run.lubrication);
    assert_eq!(built.lubrication_every_steps(), 3);
    assert_eq!(run.lubrication_every_steps(), 3);
    // Two gyrations long.
    let period = 2.0 * std::f64::consts::PI
        / run.walls[0]
            .body
            .precession
            .expect("the mould precesses")
            .rate_rad_s;
    let duration: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("duration_s = "))
        .unwrap()
        .parse()
        .unwrap();
    assert!((duration / period - 2.0).abs() < 1e-3, "{duration} s");
}
