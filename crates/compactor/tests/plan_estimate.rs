//! `compactor plan`'s cost estimate against runs that were made: the validation study's
//! recorded runs (`results/validation/coarse_sensitivity/`, committed). Their steps are the
//! fill's simulated time at the fill's dt plus the compaction's at the run's final dt (the
//! contact step under the default "contact_step" shear-rate ceiling; without a ceiling, the
//! settled specimen's lubrication limit); the plan must not estimate fewer (a Slurm time
//! limit made from it would cut the job), nor grossly more. Without a ceiling, using the
//! fill's dt throughout, as the plan did before stop 23, estimated 0.38-0.54 of the steps
//! made and failed here.
use compactor::plan::planned_runs;
use compactor::run::GyrationRow;
use std::path::Path;

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Steps a recorded run made: the fill at the scene's dt, the compaction at the final one.
/// (Valid for runs that kept one dt, as every `"contact_step"` run of this study did: the
/// clock was step x dt until stop 27, wrong only where dt was lowered mid-run.)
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
    // The whole run's steps where the provenance has them (since stop 27's clock fix);
    // before, the fill's dt is the plan's (the scene's) and the clock is the curve's.
    if let Some(steps) = pv["steps"].as_f64() {
        return steps;
    }
    let fill_s = pv["fill_time_s"].as_f64().unwrap();
    let compaction_s = curve.last().unwrap().time_s - fill_s;
    fill_s / fill_dt_s + compaction_s / pv["dt_s"].as_f64().unwrap()
}

#[test]
fn the_plan_estimates_at_least_the_steps_the_validation_runs_made() {
    let config = repo().join("validation/coarse_sensitivity.toml");
    for (preset, binders) in [
        ("base", &["gnp_0.0", "gnp_6.0"][..]),
        ("mapping_eq11", &["gnp_0.0"][..]),
        ("speedup_100", &["gnp_0.0"][..]),
        ("ceiling_none", &["gnp_0.0"][..]),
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
