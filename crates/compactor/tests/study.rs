//! `compactor study` on a small mould (~140 spheres, 2 seeds, 2 gyrations, two arms): every
//! arm runs for every seed, the arms of a seed compact that seed's one filling (one file per
//! seed, read by the second arm), the contrast is the seed-by-seed difference, and a second
//! study run simulates nothing and rewrites no curve.

mod common;

fn config() -> String {
    common::small_mould_config(
        r#"gyrations = 2
snapshot_every_gyrations = 0"#,
        r#"[coarse.preset.heavy]
pressure_pa = 1.2e6
levers = { force = true }
[[binder]]
name = "b240"
eta_fl_pa_s = 0.24
[study]
seeds = [1, 2]
phi_at_gyrations = [1, 2]
[[study.arm]]
name = "base"
binder = "b240"
[[study.arm]]
name = "heavy"
preset = "heavy"
binder = "b240"
[[study.contrast]]
name = "heavy - base"
arm = "heavy"
reference = "base""#,
    )
}

#[test]
fn a_paired_study_shares_each_seeds_filling() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("study.toml");
    std::fs::write(&cfg, config()).unwrap();
    let out = tmp.path().join("study");
    compactor::study::run(&cfg, &out, 2).unwrap();
    let fillings = std::fs::read_dir(out.join("fillings")).unwrap().count();
    assert_eq!(fillings, 2, "one filling per seed");
    let prov = |arm: &str, seed: u64| -> serde_json::Value {
        let p = out
            .join(arm)
            .join(format!("seed_{seed}"))
            .join("b240.provenance.json");
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    for seed in [1, 2] {
        let (base, heavy) = (prov("base", seed), prov("heavy", seed));
        assert_eq!(base["seed"], seed);
        assert_eq!(base["filling"]["source"], "simulated");
        assert!(heavy["filling"]["source"]
            .as_str()
            .unwrap()
            .starts_with("read from"));
        assert_eq!(
            base["filling"]["key_sha256"],
            heavy["filling"]["key_sha256"]
        );
    }
    assert_ne!(
        prov("base", 1)["filling"]["key_sha256"],
        prov("base", 2)["filling"]["key_sha256"]
    );
    // The contrast, by hand from the runs' table.
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let phi2 = |arm: &str, seed: &str| -> f64 {
        runs.lines()
            .find(|l| l.starts_with(&format!("{arm},{seed},")))
            .unwrap()
            .split(',')
            .nth(4)
            .unwrap()
            .parse()
            .unwrap()
    };
    let d = [
        phi2("heavy", "1") - phi2("base", "1"),
        phi2("heavy", "2") - phi2("base", "2"),
    ];
    let contrasts = std::fs::read_to_string(out.join("contrasts.csv")).unwrap();
    let row = contrasts
        .lines()
        .find(|l| l.starts_with("heavy - base,phi_coarse_at_2,"))
        .unwrap();
    let mean: f64 = row.split(',').nth(3).unwrap().parse().unwrap();
    assert!((mean - 0.5 * (d[0] + d[1])).abs() < 1e-15, "{row} vs {d:?}");
    assert!(out.join("curves.png").exists());
    // Done: a second run simulates nothing (the curves keep their bytes and times).
    let curve = out.join("heavy").join("seed_2").join("b240.csv");
    let before = std::fs::metadata(&curve).unwrap().modified().unwrap();
    compactor::study::run(&cfg, &out, 2).unwrap();
    assert_eq!(
        before,
        std::fs::metadata(&curve).unwrap().modified().unwrap()
    );
}
