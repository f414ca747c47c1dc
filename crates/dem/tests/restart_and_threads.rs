//! Determinism: a run cut at a checkpoint and resumed, and runs on 1 and 2 threads, give
//! bit-identical final states and byte-identical output files.
use dem::io::runner::{run_scene, RunOptions};
use std::path::{Path, PathBuf};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn run(
    scene: &Path,
    out: &Path,
    threads: usize,
    stop_after: Option<u64>,
) -> dem::io::runner::RunSummary {
    in_pool(threads, || {
        run_scene(
            scene,
            out,
            &RunOptions {
                force: false,
                stop_after_steps: stop_after,
            },
        )
        .unwrap()
    })
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn same_outputs(a: &Path, b: &Path) {
    for f in ["particles.csv", "energy.csv", "walls.csv", "particles.pvd"] {
        assert!(
            read(&a.join(f)) == read(&b.join(f)),
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
    let mut names: Vec<_> = std::fs::read_dir(a.join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    for n in names {
        assert!(
            read(&a.join("vtk").join(&n)) == read(&b.join("vtk").join(&n)),
            "vtk/{n:?} differs"
        );
    }
}

#[test]
fn one_and_two_threads_are_bit_identical() {
    let tmp = tempfile::tempdir().unwrap();
    for ex in ["rough_shear.toml", "mini_gyratory.toml"] {
        let s1 = run(&example(ex), &tmp.path().join(format!("{ex}.1")), 1, None);
        let s2 = run(&example(ex), &tmp.path().join(format!("{ex}.2")), 2, None);
        assert_eq!(s1.state_checksum, s2.state_checksum, "{ex}: 1 vs 2 threads");
        same_outputs(
            &tmp.path().join(format!("{ex}.1")),
            &tmp.path().join(format!("{ex}.2")),
        );
    }
}

#[test]
fn resumed_run_is_bit_identical_to_uninterrupted() {
    let tmp = tempfile::tempdir().unwrap();
    for ex in ["rough_shear.toml", "mini_gyratory.toml"] {
        let whole = tmp.path().join(format!("{ex}.whole"));
        let cut = tmp.path().join(format!("{ex}.cut"));
        let s_whole = run(&example(ex), &whole, 2, None);
        // Cut twice at awkward places (between checkpoints, so work is redone from the last
        // checkpoint), resuming on a different thread count each time.
        let first = run(&example(ex), &cut, 1, Some(7321));
        assert!(!first.already_complete && first.steps == 7321);
        assert!(
            cut.join("checkpoint.bin").exists(),
            "a checkpoint must exist after 7321 steps"
        );
        assert!(
            !cut.join("provenance.json").exists(),
            "an unfinished run has no provenance.json"
        );
        let second = run(&example(ex), &cut, 2, Some(5000));
        assert!(second.resumed_from_step.is_some());
        let last = run(&example(ex), &cut, 1, None);
        assert!(last.resumed_from_step.is_some());
        assert_eq!(
            s_whole.state_checksum, last.state_checksum,
            "{ex}: resumed vs uninterrupted"
        );
        same_outputs(&whole, &cut);
        // A finished run is not redone.
        assert!(run(&example(ex), &cut, 1, None).already_complete);
    }
}

/// A coated packing falling onto a floor, its coating applied every 3 steps (multiple time
/// stepping): a run cut at awkward steps (not multiples of 3, between checkpoints) and
/// resumed on another thread count ends bit-identical to the uninterrupted run, as do 1
/// and 2 threads: the period's phase is the step count, and the near-pair flags are remade
/// from the rebuild's positions after a restart.
#[test]
fn coating_every_3_steps_resumes_and_threads_bit_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("coated_bed.toml");
    std::fs::write(
        &scene,
        r#"schema_version = 1
seed = 3
[time]
duration_s = 0.02
[output]
interval_steps = 1000
checkpoint_interval_steps = 2000
[domain]
lo_m = [0.0, 0.0, 0.0]
hi_m = [0.012, 0.012, 0.03]
periodic = [true, true, false]
gravity_m_s2 = [0.0, 0.0, -200.0]
[[material]]
name = "granite"
[fluid]
viscosity_pa_s = 0.3
lubrication_every_steps = 3
[[wall]]
name = "floor"
type = "plane"
point_m = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
[[packing]]
count = 300
box_lo_m = [0.0, 0.0, 0.0005]
box_hi_m = [0.012, 0.012, 0.03]
diameter = { distribution = "uniform", min_m = 1.0e-3, max_m = 1.5e-3 }
"#,
    )
    .unwrap();
    let (whole, cut, two) = (
        tmp.path().join("whole"),
        tmp.path().join("cut"),
        tmp.path().join("two"),
    );
    let s_whole = run(&scene, &whole, 1, None);
    let s_two = run(&scene, &two, 2, None);
    assert_eq!(
        s_whole.state_checksum, s_two.state_checksum,
        "1 vs 2 threads"
    );
    same_outputs(&whole, &two);
    let first = run(&scene, &cut, 2, Some(3001));
    assert!(!first.already_complete && first.steps == 3001);
    let second = run(&scene, &cut, 1, Some(2003));
    assert!(second.resumed_from_step.is_some());
    let last = run(&scene, &cut, 2, None);
    assert!(last.resumed_from_step.is_some());
    assert_eq!(
        s_whole.state_checksum, last.state_checksum,
        "resumed vs uninterrupted"
    );
    same_outputs(&whole, &cut);
}

/// 5,000 spheres of the reference sizes (1.0-1.5 mm) placed at random in a 20 mm periodic
/// box over the floor, at rest: a deterministic stand-in for a settled bed (seeded), made
/// in a moment.
fn random_bed() -> dem_bench::reference_bed::PackedBed {
    use dem::Vec3;
    let sizes = dem::setup::packing::SizeDistribution::Uniform {
        min_m: 1.0e-3,
        max_m: 1.5e-3,
    };
    let (l, h) = (0.02, 0.06);
    let domain = dem::geometry::domain::Domain {
        lo: Vec3::zeros(),
        hi: Vec3::new(l, l, 1.5 * h),
        periodic: [true, true, false],
    };
    let placed = dem::setup::packing::random_packing(
        5000,
        &sizes,
        (Vec3::zeros(), Vec3::new(l, l, h)),
        &domain,
        1,
        1_000_000,
        "sizes",
    )
    .unwrap();
    let spheres = placed
        .iter()
        .map(|&(pos, radius)| dem::geometry::particles::Sphere {
            pos,
            radius,
            vel: Vec3::zeros(),
            omega: Vec3::zeros(),
            material: 0,
            group: dem::geometry::particles::FREE,
        })
        .collect();
    dem_bench::reference_bed::PackedBed {
        spheres,
        lo: Vec3::zeros(),
        hi: Vec3::new(l, l, h),
        young_scale: 1.0,
        dt_radius_m: 0.5e-3,
    }
}

/// Many chunks and neighbour rebuilds: 5,000 spheres stirred at ~1 m/s.
#[test]
fn stirred_bed_is_bit_identical_on_one_and_two_threads() {
    let bed = random_bed();
    let checksum = |threads: usize, lub: Option<f64>| {
        in_pool(threads, || {
            let mut sim = dem_bench::reference_bed::bench_simulation(
                &bed,
                1,
                1,
                dem::physics::material::DampingModel::TsujiClamped,
                lub,
                0.1,
            );
            for (k, v) in sim.particles.vel.iter_mut().enumerate() {
                let s = (k as f64 * 0.618_033_988_7).fract() - 0.5;
                *v += dem::Vec3::new(s, -0.7 * s, 0.3 * s);
            }
            for _ in 0..1500 {
                sim.step().unwrap();
            }
            // The initial build counts as one; the lubricated bed is damped, so fewer.
            let min = if lub.is_some() { 1 } else { 3 };
            assert!(
                sim.neighbours.rebuilds > min,
                "the stirred bed must rebuild its lists ({})",
                sim.neighbours.rebuilds
            );
            sim.state_checksum()
        })
    };
    assert_eq!(checksum(1, None), checksum(2, None));
    assert_eq!(
        checksum(1, Some(0.25)),
        checksum(2, Some(0.25)),
        "lubricated"
    );
}
