//! `compactor plan`'s cost estimate against runs that were made: the validation study's
//! recorded runs (`results/validation/coarse_sensitivity/`, committed). Their steps are the
//! fill's simulated time at the fill's dt plus the compaction's at the run's final dt (the
//! settled specimen's lubrication limit); the plan must not estimate fewer (a Slurm time
//! limit made from it would cut the job), nor grossly more. Using the fill's dt throughout,
//! as the plan did before stop 23, estimates 0.38-0.54 of the steps made and fails here;
//! this plan estimates 1.07-1.17 of them.
use compactor::plan::planned_runs;
use compactor::run::GyrationRow;
use std::path::Path;

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Steps a recorded run made: the fill at the scene's dt, the compaction at the final one.
fn measured_steps(preset: &str, binder: &str, fill_dt_s: f64) -> f64 {
    let dir = repo()
        .join("results/validation/coarse_sensitivity")
        .join(preset);
    let pv: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join(format!("{binder}.provenance.json"))).unwrap(),
    )
    .unwrap();
    let curve: Vec<GyrationRow> = csv::Reader::from_path(dir.join(format!("{binder}.csv")))
        .unwrap()
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap();
    let compaction_s = curve.last().unwrap().time_s;
    pv["fill_time_s"].as_f64().unwrap() / fill_dt_s + compaction_s / pv["dt_s"].as_f64().unwrap()
}

#[test]
fn the_plan_estimates_at_least_the_steps_the_validation_runs_made() {
    let config = repo().join("validation/coarse_sensitivity.toml");
    for (preset, binders) in [
        ("base", &["gnp_0.0", "gnp_6.0"][..]),
        ("mapping_eq11", &["gnp_0.0"][..]),
        ("speedup_100", &["gnp_0.0"][..]),
    ] {
        let runs = planned_runs(&config, Some(preset), None).unwrap();
        for &binder in binders {
            let plan = runs.iter().find(|r| r.binder == binder).unwrap();
            let made = measured_steps(preset, binder, plan.dt_s);
            let ratio = plan.steps / made;
            assert!(
                (1.0..1.6).contains(&ratio),
                "{preset}/{binder}: planned {:.3e} steps, made {made:.3e} (ratio {ratio:.2})",
                plan.steps
            );
        }
    }
}
