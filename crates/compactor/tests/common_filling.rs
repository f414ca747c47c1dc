//! `coarse.levers.filling_binder`: every binder compacts the specimen filled with one
//! binder's coating. Checked on a small mould (~140 spheres, 1 gyration): the filling
//! binder's own curve is bit for bit the one without the lever; another binder's filling
//! ran under the filling binder's coating (its settling time is the filling binder's, not
//! its own), and its curve is its own; the filling is simulated once and read by the other
//! binder, whose curve is then bit for bit the one it gives alone; a name that is
//! no binder is refused, naming the field and the binders.
use std::path::Path;

mod common;

fn config() -> String {
    common::small_mould_config(
        r#"gyrations = 1
snapshot_every_gyrations = 0"#,
        r#"[coarse.preset.common]
levers = { filling_binder = "b240" }
[coarse.preset.typo]
levers = { filling_binder = "b999" }
# Ten times Table 3's heaviest binder, so that its coating's viscosities differ clearly.
[[binder]]
name = "b240"
eta_fl_pa_s = 0.24
[[binder]]
name = "b3300"
eta_fl_pa_s = 3.3"#,
    )
}

fn opts(out: &Path, preset: Option<&str>) -> compactor::record::RunOptions {
    compactor::record::RunOptions {
        preset: preset.map(String::from),
        binder: None,
        out: out.to_path_buf(),
        quiet: true,
        ..Default::default()
    }
}

/// The curve without its `wall_s` column (the only one that depends on the machine).
fn curve(dir: &Path, binder: &str) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join(format!("{binder}.csv"))).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = header.iter().position(|h| *h == "wall_s").unwrap();
    lines
        .map(|l| {
            let mut v: Vec<&str> = l.split(',').collect();
            v.remove(wall);
            v.join(",")
        })
        .collect()
}

fn provenance(dir: &Path, binder: &str) -> serde_json::Value {
    let path = dir.join(format!("{binder}.provenance.json"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn every_binder_compacts_the_filling_binders_specimen() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("pipeline.toml");
    std::fs::write(&cfg, config()).unwrap();
    let own = tmp.path().join("own");
    let common = tmp.path().join("common");
    assert!(compactor::outputs::run_all(&cfg, &opts(&own, None)).unwrap());
    assert!(compactor::outputs::run_all(&cfg, &opts(&common, Some("common"))).unwrap());

    // The filling binder's run does not change with the lever.
    assert_eq!(curve(&common, "b240"), curve(&own, "b240"));
    // The other binder filled under b240's coating: its settling time (at which the
    // kinetic energy fell below the threshold) and its filling's shear-rate ceiling are
    // b240's, where its own filling's settling time is not.
    let (c240, c3300) = (provenance(&common, "b240"), provenance(&common, "b3300"));
    let o3300 = provenance(&own, "b3300");
    assert_eq!(c3300["fill_time_s"], c240["fill_time_s"]);
    assert_ne!(
        o3300["fill_time_s"], c240["fill_time_s"],
        "b3300's own filling should settle at another time (the premise of the check above)"
    );
    let ceiling =
        |p: &serde_json::Value| p["lubrication_shear_rate_ceiling_1_s"]["filling"].clone();
    assert_eq!(ceiling(&c3300), ceiling(&c240));
    assert_eq!(c3300["filling_binder"]["name"], "b240");
    assert_eq!(c3300["levers"]["filling_binder"], "b240");
    assert_eq!(o3300["filling_binder"]["name"], "b3300");
    assert!(o3300["levers"].get("filling_binder").is_none());
    // ... and compacted under its own: its curve is neither b240's nor its own filling's.
    assert_ne!(curve(&common, "b3300"), curve(&common, "b240"));
    assert_ne!(curve(&common, "b3300"), curve(&own, "b3300"));

    // The filling was simulated once, by b240, and read by b3300; b3300 alone (in a fresh
    // folder, so it simulates the filling) gives the same curve.
    let source = |p: &serde_json::Value| p["filling"]["source"].as_str().unwrap().to_string();
    assert_eq!(source(&c240), "simulated");
    assert!(
        source(&c3300).starts_with("read from"),
        "{}",
        source(&c3300)
    );
    assert_eq!(
        c3300["filling"]["key_sha256"],
        c240["filling"]["key_sha256"]
    );
    // One filling file, named by the filling's key.
    let fillings: Vec<_> = std::fs::read_dir(common.join("fillings"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(fillings.len(), 1, "{fillings:?}");
    let key = c240["filling"]["key_sha256"].as_str().unwrap();
    assert_eq!(
        fillings[0],
        common.join("fillings").join(format!("{}.bin", &key[..16]))
    );
    // `compactor status` names the file, and pairs b3300 with b240 over their gyration.
    let st = compactor::status::status(&cfg, &opts(&common, Some("common"))).unwrap();
    assert_eq!(st.filling_file, Some((fillings[0].clone(), true)));
    let phi = |b: &str| {
        let text = std::fs::read_to_string(common.join(format!("{b}.csv"))).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = header.iter().position(|h| *h == "phi_coarse").unwrap();
        let last = lines
            .last()
            .unwrap()
            .split(',')
            .nth(col)
            .unwrap()
            .to_string();
        last.parse::<f64>().unwrap()
    };
    let pair = st.binders[1].paired.expect("b3300 is paired with b240");
    assert_eq!(pair.common_gyrations, 1);
    assert_eq!(pair.last, phi("b3300") - phi("b240"));
    assert!(
        st.binders[0].paired.is_none(),
        "the filling binder has no pair"
    );
    assert!(o3300.get("filling").is_some() && !own.join("fillings").exists());
    let alone = tmp.path().join("alone");
    let only = compactor::record::RunOptions {
        binder: Some("b3300".into()),
        ..opts(&alone, Some("common"))
    };
    assert!(compactor::outputs::run_all(&cfg, &only).unwrap());
    assert_eq!(source(&provenance(&alone, "b3300")), "simulated");
    assert_eq!(curve(&alone, "b3300"), curve(&common, "b3300"));

    let err = compactor::outputs::run_all(&cfg, &opts(&tmp.path().join("typo"), Some("typo")))
        .unwrap_err();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("coarse.levers.filling_binder") && msg.contains("\"b240\", \"b3300\""),
        "{msg}"
    );
    assert!(!tmp.path().join("typo").join("b240.csv").exists());
}
