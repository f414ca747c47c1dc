//! A small mould end to end (issue 6 "Tests and checks"): ~140 coarse spheres of 2.36-4.75
//! mm in a 40 mm mould, 3 gyrations with the paper's closure: the plate pressure holds its
//! set value within 2 % averaged over each gyration, the specimen height does not grow, the
//! columns and the provenance are there, a rerun with nothing changed is skipped, and a run
//! killed after a gyration resumes from its checkpoint to the same curve (its rows so far in
//! `partial.csv` meanwhile, which `compactor status` reads).
use std::path::Path;

mod common;

fn config() -> String {
    common::small_mould_config(
        r#"gyrations = 3
snapshot_every_gyrations = 2"#,
        r#"[[binder]]
name = "b240"
eta_fl_pa_s = 0.24"#,
    )
}

#[test]
fn small_mould_compacts_under_its_pressure() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("pipeline.toml");
    std::fs::write(&cfg, config()).unwrap();
    let out = tmp.path().join("compaction");
    let opts = |out: &Path, stop: Option<u32>| compactor::record::RunOptions {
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
        "wall_s",
        "plate_pressure_pa",
        "mean_overlap_fraction",
        "shear_rate_1_s",
        "inertial_number",
        "lubrication_to_contact_force",
        "shear_rate_ceiling_pair_fraction",
        "shear_rate_ceiling_force_change",
        "binder_share_median",
        "coating_stokes_number_median",
    ] {
        assert!(header.contains(&c), "b240.csv lacks {c}");
    }
    // The FAM has no volume in this model: no %Gmm, by any name.
    assert!(!header.iter().any(|h| h.contains("gmm")), "{header:?}");
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    // An empty cell (a probe with nothing to measure) reads as NaN.
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| {
                    if v.is_empty() {
                        f64::NAN
                    } else {
                        v.parse().unwrap()
                    }
                })
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        let p = r[col("plate_pressure_pa")];
        assert!((p / 600e3 - 1.0).abs() < 0.02, "plate pressure {p} Pa");
        // The coating's regime under the similarity: the binder's share of eta_1 is the
        // physical one (near 1 at these rates), the run's Stokes number finite and > 0.
        let share = r[col("binder_share_median")];
        assert!(share > 0.9 && share <= 1.0, "binder share {share}");
        let stokes = r[col("coating_stokes_number_median")];
        assert!(stokes > 0.0 && stokes.is_finite(), "Stokes {stokes}");
        // The regime probes: a sheared specimen (rate > 0) at a finite inertial number
        // (I = rate <d> sqrt(rho / p) by definition) with the coating carrying some load.
        let (rate, i) = (r[col("shear_rate_1_s")], r[col("inertial_number")]);
        assert!(rate > 0.0 && rate.is_finite(), "shear rate {rate}");
        let d = 2.0 * 0.5 * (2.36e-3 + 4.75e-3); // within the class, checked loosely below
        let i_class = rate * d * (2650.0f64 / p).sqrt();
        assert!(i > 0.3 * i_class && i < 1.5 * i_class, "I {i} vs {i_class}");
        let ratio = r[col("lubrication_to_contact_force")];
        assert!(ratio > 0.0 && ratio.is_finite(), "lub/contact {ratio}");
        // Under the similarity the gyrations' coating is stable at the contact step
        // without a shear-rate ceiling (checked against the provenance below): the
        // ceiling's columns are empty.
        assert!(r[col("shear_rate_ceiling_pair_fraction")].is_nan());
        assert!(r[col("shear_rate_ceiling_force_change")].is_nan());
    }
    let h: Vec<f64> = rows.iter().map(|r| r[col("height_m")]).collect();
    eprintln!("heights {h:?}");
    // No dilation beyond elasticity: under the plate pressure held to 2 % (above), each
    // contact overlap delta (mean overlap/d times d, Hertz: delta ~ F^(2/3)) moves by at
    // most (2/3) 2 % of itself, so h/d stacked layers let the height rise by at most
    // 0.013 x (overlap/d) x h. A specimen that dilates (grains riding up) rises far more.
    let overlap = rows
        .iter()
        .map(|r| r[col("mean_overlap_fraction")])
        .fold(0.0, f64::max);
    let elastic = 0.013 * overlap * h[0];
    assert!(
        h[2] <= h[0] + elastic,
        "the specimen grew: {h:?} (elastic bound {elastic:e} m)"
    );
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("b240.provenance.json")).unwrap())
            .unwrap();
    for k in [
        "code_version",
        "build_commit",
        "config_sha256",
        "closure_file_sha256",
        "seed",
        "levers",
        "regime",
    ] {
        assert!(!prov[k].is_null(), "provenance lacks {k}");
    }
    // Read back through the type that wrote it (stage::provenance: schema and origin).
    let typed: compactor::provenance::BinderProvenance =
        stage::provenance::read(&out.join("b240.provenance.json")).unwrap();
    assert_eq!(
        typed.origin.provenance_schema,
        stage::provenance::PROVENANCE_SCHEMA
    );
    assert_eq!(typed.identity.binder.name, "b240");
    assert_eq!(
        typed.csv_sha256,
        stage::sha256_file(&out.join("b240.csv")).unwrap()
    );
    let ceilings = &prov["lubrication_shear_rate_ceiling_1_s"];
    // The filling's coating is the physical one (50 x the gyrations' viscosity at a given
    // rate): a ceiling, if its loose column needs one, is a rate > 0 (the 50 mm specimen's
    // does: 2.9e3 1/s); the gyrations' time-compressed coating needs none.
    let fill = &ceilings["filling"];
    assert!(fill.is_null() || fill.as_f64().unwrap() > 0.0, "{ceilings}");
    assert!(ceilings["compaction"].is_null(), "{ceilings}");
    assert!(out.join("b240").join("scene.toml").exists());
    // snapshot_every_gyrations = 2: after filling, gyration 2 and the last (3).
    let vtk = out.join("b240").join("vtk");
    for f in [
        "gyration_00000.vtu",
        "gyration_00002.vtu",
        "gyration_00003.vtu",
        "particles.pvd",
        "walls_00002.vtu",
        "walls.pvd",
    ] {
        assert!(vtk.join(f).exists(), "no {f}");
    }
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary.starts_with("binder,eta_fl_pa_s,gyrations,phi_coarse_slope_per_decade"));
    assert!(
        summary.lines().nth(1).unwrap().starts_with("b240,0.24,3,"),
        "{summary}"
    );
    // The Fig. 7 analogue and its provenance.
    let png = std::fs::read(out.join("compaction_curves.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let fig: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("compaction_curves.provenance.json")).unwrap(),
    )
    .unwrap();
    assert!(fig["curves_sha256"]["b240.csv"].is_string());
    let fig: compactor::provenance::FigureProvenance =
        stage::provenance::read(&out.join("compaction_curves.provenance.json")).unwrap();
    assert_eq!(
        fig.png_sha256,
        stage::sha256_file(&out.join("compaction_curves.png")).unwrap()
    );
    let _: compactor::provenance::SummaryProvenance =
        stage::provenance::read(&out.join("summary.provenance.json")).unwrap();
    // Nothing changed: skipped, files untouched.
    let stamp = |f: &str| std::fs::metadata(out.join(f)).unwrap().modified().unwrap();
    let files = ["b240.csv", "summary.csv", "compaction_curves.png"];
    let before: Vec<_> = files.iter().map(|f| stamp(f)).collect();
    assert!(compactor::outputs::run_all(&cfg, &opts(&out, None)).unwrap());
    assert_eq!(before, files.iter().map(|f| stamp(f)).collect::<Vec<_>>());
    assert!(!out.join("b240").join("checkpoint.bin").exists());
    // Killed after one gyration, then resumed: the same curve (wall_s aside), bit for bit.
    let out2 = tmp.path().join("killed");
    assert!(!compactor::outputs::run_all(&cfg, &opts(&out2, Some(1))).unwrap());
    assert!(out2.join("b240").join("checkpoint.bin").exists());
    assert!(!out2.join("b240.csv").exists(), "nothing half-written");
    // The rows so far: the first gyration's, with their provenance.
    let partial = out2.join("b240").join("partial.csv");
    let partial_rows = std::fs::read_to_string(&partial).unwrap();
    assert_eq!(partial_rows.lines().count(), 2, "{partial_rows}");
    let meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out2.join("b240").join("partial.provenance.json")).unwrap(),
    )
    .unwrap();
    assert!(meta["input_sha256"].is_string() && meta["config_sha256"].is_string());
    let _: compactor::provenance::PartialProvenance =
        stage::provenance::read(&out2.join("b240").join("partial.provenance.json")).unwrap();
    // `compactor status` sees it in progress at gyration 1 of 3, made with this config.
    let state = |out: &Path| {
        let st = compactor::status::status(&cfg, &opts(out, None)).unwrap();
        let b = &st.binders[0];
        (b.state, b.done(), b.gyrations, b.current)
    };
    use compactor::status::State;
    assert_eq!(state(&out2), (State::InProgress, 1, 3, Some(true)));
    assert_eq!(
        state(&tmp.path().join("empty")),
        (State::NotStarted, 0, 3, None)
    );
    // With 4 gyrations the inputs differ: the rows are reported as from another config.
    let four = tmp.path().join("four.toml");
    std::fs::write(&four, config().replace("gyrations = 3", "gyrations = 4")).unwrap();
    let st = compactor::status::status(&four, &opts(&out2, None)).unwrap();
    assert_eq!(st.binders[0].current, Some(false));
    assert!(compactor::status::table(&st).contains("CHANGED"));
    assert!(compactor::outputs::run_all(&cfg, &opts(&out2, None)).unwrap());
    assert_eq!(state(&out2), (State::Done, 3, 3, Some(true)));
    let full = std::fs::read_to_string(out2.join("b240.csv")).unwrap();
    assert_eq!(
        partial_rows.lines().take(2).collect::<Vec<_>>(),
        full.lines().take(2).collect::<Vec<_>>(),
        "the rows so far are the final curve's first rows"
    );
    assert!(
        !partial.exists(),
        "the rows so far go when the binder finishes"
    );
    let strip = |t: String| -> Vec<String> {
        t.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect()
    };
    assert_eq!(
        strip(std::fs::read_to_string(out.join("b240.csv")).unwrap()),
        strip(std::fs::read_to_string(out2.join("b240.csv")).unwrap())
    );
    // A curve rewritten with only new wall times leaves summary.csv's bytes as they were,
    // yet the summary's provenance must record the new curve's hash (an earlier version kept
    // the old one, and `make audit` failed on the committed quick results).
    std::fs::copy(out2.join("b240.csv"), out.join("b240.csv")).unwrap();
    compactor::summary::summarise(&cfg, &opts(&out, None)).unwrap();
    let prov: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("summary.provenance.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        prov["curves_sha256"]["b240.csv"],
        stage::sha256_file(&out.join("b240.csv")).unwrap()
    );
}
