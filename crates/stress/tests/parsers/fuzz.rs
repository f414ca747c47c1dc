//! Fuzz the parsers (issue 9, "Bad input"): proptest edits valid documents (the shipped
//! `pipeline.toml`, the example scenes, the paper's closure file) and every edited document
//! goes through the same loading and checking a binary does before it simulates anything.
//! Properties, per case: no panic, no hang, and a rejection of a structured edit names the
//! key that was edited, or (a check across fields) the field whose bound it enforces.
//!
//! Cases per parser: `PROPTEST_CASES` (proptest's default, 256, in `make test`; 100,000 in
//! `make stress`).
use crate::{read, root};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use stress::csv_edit::{apply_csv, csv_edit};
use stress::guard::{names_a_field, names_key, run_guarded, Outcome, HANG_LIMIT};
use stress::mutate::{apply, edit, Mutated};

/// proptest's defaults and environment (`PROPTEST_CASES`, `PROPTEST_RNG_SEED`), with a
/// fixed seed unless one is given: the same cases on every run of `make test`.
fn config() -> ProptestConfig {
    let mut c = ProptestConfig {
        // The failing document is printed; the regression file would only repeat it.
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = proptest::test_runner::RngSeed::Fixed(1);
    }
    c
}

/// Run `load` on the mutated text and check the properties. A rejection may also name one
/// of `also`: a key whose check the edited value fails (a cross-field check names both, or
/// the one it can know, as a content hash does).
fn check<F>(m: &Mutated, also: &[&str], load: F) -> Result<(), TestCaseError>
where
    F: FnOnce(String) -> Result<(), String> + Send + 'static,
{
    let text = m.text.clone();
    match run_guarded(move || load(text), HANG_LIMIT) {
        Outcome::Accepted => Ok(()),
        Outcome::Panicked(p) => Err(TestCaseError::fail(format!(
            "panic: {p}\n--- document ---\n{}",
            m.text
        ))),
        Outcome::Hung => Err(TestCaseError::fail(format!(
            "no answer within {HANG_LIMIT:?}\n--- document ---\n{}",
            m.text
        ))),
        Outcome::Rejected(msg) => match &m.key {
            Some(k)
                if !names_key(&msg, k)
                    && !also.iter().copied().chain(m.inner.iter().map(|s| s.as_str())).any(|a| names_key(&msg, a))
                    && !names_a_field(&msg) =>
            {
                Err(TestCaseError::fail(format!(
                    "the rejection names neither the edited key `{k}` nor any field: {msg}\n--- document ---\n{}",
                    m.text
                )))
            }
            _ => Ok(()),
        },
    }
}

fn parsed(text: &str) -> toml::Table {
    toml::from_str(text).expect("the base document is valid")
}

proptest! {
    #![proptest_config(config())]

    /// `pipeline.toml [fine]` as `shear-cell plan` reads it: load (with or without a
    /// preset), validate, and resolve every point to its physical parameters.
    #[test]
    fn fine_config(e in edit(), quick in any::<bool>()) {
        let text = read("pipeline.toml");
        let m = apply(&text, &parsed(&text), &e);
        check(&m, &[], move |t| {
            let cfg = shear_cell::config::load(&t, quick.then_some("quick"))
                .map_err(|e| format!("{e:#}"))?;
            cfg.resolve().map_err(|e| format!("{e:#}"))?;
            shear_cell::cell::geometry(&cfg).map_err(|e| format!("{e:#}"))?;
            Ok(())
        })?;
    }

    /// `[coarse]` and `[[binder]]` as `compactor plan` reads them, up to the regime check
    /// (the mould scene is built by the compactor's own tests).
    #[test]
    fn coarse_config(e in edit(), quick in any::<bool>()) {
        let text = read("pipeline.toml");
        let m = apply(&text, &parsed(&text), &e);
        check(&m, &[], move |t| {
            let (cfg, binders) = compactor::config::load(&t, quick.then_some("quick"))
                .map_err(|e| format!("{e:#}"))?;
            let mix = cfg.mix.summary().map_err(|e| format!("{e:#}"))?;
            cfg.regime(&mix, &gsr::GsrParams::paper_table2(), &binders)
                .map_err(|e| format!("{e:#}"))?;
            Ok(())
        })?;
    }

    /// `[fit]` as `closure-fit fit` reads it.
    #[test]
    fn fit_section(e in edit()) {
        let text = read("pipeline.toml");
        let m = apply(&text, &parsed(&text), &e);
        check(&m, &[], move |t| {
            closure_fit::options::FitSection::from_toml(&t, "pipeline.toml")
                .and_then(|s| s.resolve())
                .map(|_| ())
                .map_err(|e| e.to_string())
        })?;
    }

    /// A closure file: schema, every field's range, the content hash. An edit that keeps
    /// every field in range can only be caught by the hash, which cannot say which field
    /// changed: that rejection names `content_sha256`.
    #[test]
    fn closure_file(e in edit()) {
        let text = read("reference/paper-table2.toml");
        let m = apply(&text, &parsed(&text), &e);
        check(&m, &["content_sha256"], move |t| {
            gsr::ClosureFile::from_toml(&t, "paper-table2.toml")
                .map(|_| ())
                .map_err(|e| e.to_string())
        })?;
    }

    /// A scene file, parsed and built (walls, packings, time step, initial overlaps), as
    /// `dem run` does before its first step.
    #[test]
    fn scene_file(e in edit(), which in 0usize..3) {
        let name = ["two_spheres.toml", "rough_shear.toml", "mini_gyratory.toml"][which];
        let text = read(&format!("examples/{name}"));
        let m = apply(&text, &parsed(&text), &e);
        check(&m, &[], move |t| {
            let mut s = dem::io::scene::Scene::from_toml(&t, name).map_err(|e| e.to_string())?;
            s.base_dir = root().join("examples");
            s.build().map(|_| ()).map_err(|e| e.to_string())
        })?;
    }

    /// A shear-cell `sweep.csv` as `closure-fit fit` reads it (the committed quick sweep,
    /// edited cell by cell). A rejection of a cell or column edit names the column, or the
    /// consistency check it failed (I and J are recomputed from their inputs).
    #[test]
    fn sweep_csv(e in csv_edit()) {
        let text = read("crates/stress/tests/data/quick_sweep.csv");
        let edited = apply_csv(&text, &e);
        let m = Mutated {
            text: edited.text,
            key: edited.column,
            inner: Vec::new(),
        };
        check(&m, &["inertial_number", "viscous_number"], move |t| crate::read_sweep_text(&t))?;
    }
}

/// The harness itself: a document edited to be wrong is refused and the message checked.
#[test]
fn the_harness_sees_a_rejection_that_names_no_key() {
    let m = Mutated {
        text: "x = 1".into(),
        key: Some("sigma_pa".into()),
        inner: Vec::new(),
    };
    assert!(check(&m, &[], |_| Err("something is wrong".into())).is_err());
    assert!(check(&m, &[], |_| Err("in pipeline.toml: bad".into())).is_err());
    assert!(check(&m, &[], |_| Err("above fine.max_overlap_fraction".into())).is_ok());
    assert!(check(&m, &[], |_| Err("fine.sigma_pa must be > 0".into())).is_ok());
    assert!(check(&m, &[], |_| panic!("boom")).is_err());
}
