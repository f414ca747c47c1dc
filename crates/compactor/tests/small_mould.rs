//! A small mould end to end (issue 6 "Tests and checks"): ~140 coarse spheres of 2.36-4.75
//! mm in a 40 mm mould, 3 gyrations with the paper's closure: the plate pressure holds its
//! set value within 2 % averaged over each gyration, the specimen height does not grow, the
//! columns and the provenance are there, a rerun with nothing changed is skipped, and a run
//! killed after a gyration resumes from its checkpoint to the same curve.
use std::path::Path;

fn config(closure: &Path) -> String {
    format!(
        r#"
[coarse]
closure_file = "{}"
mould_diameter_m = 0.04
specimen_mass_kg = 0.02
gyrations = 3
snapshot_every_gyrations = 2
[coarse.mix]
sieves_m = [4.75e-3, 2.36e-3, 1.18e-3, 0.6e-3, 0.3e-3, 0.15e-3, 0.075e-3]
passing_percent = [100.0, 48.0, 35.0, 24.0, 13.0, 7.0, 4.5]
binder_mass_fraction = 0.055
binder_density_kg_m3 = 1030.0
aggregate_density_kg_m3 = 2650.0
coarse_min_m = 2.36e-3
mastic_max_m = 0.3e-3
[[binder]]
name = "b240"
eta_fl_pa_s = 0.24
"#,
        closure.display()
    )
}

#[test]
fn small_mould_compacts_under_its_pressure() {
    let closure = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reference/paper-table2.toml");
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("pipeline.toml");
    std::fs::write(&cfg, config(&closure)).unwrap();
    let out = tmp.path().join("compaction");
    let opts = |out: &Path, stop: Option<u32>| compactor::outputs::RunOptions {
        out: out.to_path_buf(),
        quiet: true,
        stop_after_gyrations: stop,
        ..Default::default()
    };
    assert!(compactor::outputs::run_all(&cfg, &opts(&out, None)).unwrap());
    let text = std::fs::read_to_string(out.join("b240.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "gyration",
        "time_s",
        "height_m",
        "phi_coarse",
        "gmm_percent",
        "air_voids_percent",
        "wall_s",
        "plate_pressure_pa",
        "mean_overlap_fraction",
    ] {
        assert!(header.contains(&c), "b240.csv lacks {c}");
    }
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        let p = r[col("plate_pressure_pa")];
        assert!((p / 600e3 - 1.0).abs() < 0.02, "plate pressure {p} Pa");
        let gmm = r[col("gmm_percent")];
        assert!((gmm + r[col("air_voids_percent")] - 100.0).abs() < 1e-9);
    }
    let h: Vec<f64> = rows.iter().map(|r| r[col("height_m")]).collect();
    eprintln!("heights {h:?}");
    assert!(h[2] <= h[0], "the specimen grew: {h:?}");
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("b240.provenance.json")).unwrap())
            .unwrap();
    for k in [
        "code_version",
        "config_sha256",
        "closure_file_sha256",
        "seed",
        "levers",
        "regime",
    ] {
        assert!(!prov[k].is_null(), "provenance lacks {k}");
    }
    assert!(out.join("b240").join("scene.toml").exists());
    // snapshot_every_gyrations = 2: after filling, gyration 2 and the last (3).
    let vtk = out.join("b240").join("vtk");
    for f in [
        "gyration_00000.vtu",
        "gyration_00002.vtu",
        "gyration_00003.vtu",
        "particles.pvd",
    ] {
        assert!(vtk.join(f).exists(), "no {f}");
    }
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary.starts_with("binder,eta_fl_pa_s,gyrations,gmm_slope_percent_per_decade"));
    assert!(
        summary.lines().nth(1).unwrap().starts_with("b240,0.24,3,"),
        "{summary}"
    );
    // Nothing changed: skipped, files untouched.
    let stamp = |f: &str| std::fs::metadata(out.join(f)).unwrap().modified().unwrap();
    let before = (stamp("b240.csv"), stamp("summary.csv"));
    assert!(compactor::outputs::run_all(&cfg, &opts(&out, None)).unwrap());
    assert_eq!(before, (stamp("b240.csv"), stamp("summary.csv")));
    assert!(!out.join("b240").join("checkpoint.bin").exists());
    // Killed after one gyration, then resumed: the same curve (wall_s aside), bit for bit.
    let out2 = tmp.path().join("killed");
    assert!(!compactor::outputs::run_all(&cfg, &opts(&out2, Some(1))).unwrap());
    assert!(out2.join("b240").join("checkpoint.bin").exists());
    assert!(!out2.join("b240.csv").exists(), "nothing half-written");
    assert!(compactor::outputs::run_all(&cfg, &opts(&out2, None)).unwrap());
    let strip = |t: String| -> Vec<String> {
        t.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect()
    };
    assert_eq!(
        strip(std::fs::read_to_string(out.join("b240.csv")).unwrap()),
        strip(std::fs::read_to_string(out2.join("b240.csv")).unwrap())
    );
}
