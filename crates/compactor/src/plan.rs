//! `compactor plan`: the binder runs of a config with their size, time step and estimated
//! cost (`table`), their names (`ids`, for `xargs -P`), or a Slurm job-array script
//! (`slurm`, one task per binder and a final `compactor summary`).
use crate::config::load_file;
use anyhow::Result;
use std::path::{Path, PathBuf};

/// Filling is not predictable from the config (it ends when the mix has settled); the
/// estimate takes 1.5 s of simulated time, above the fills of model 7 measured on the 50 mm
/// specimen (1.0-1.1 s: the filling runs in physical time, `tests/plan_estimate.rs`).
const FILL_ESTIMATE_S: f64 = 1.5;

/// After the fill, a run without the "contact_step" shear-rate ceiling evaluates the
/// explicit lubrication limit again on the settled specimen, whose spheres have more
/// lubricated neighbours than in the loose column, and lowers the time step to it
/// (`run.rs`). The plan cannot know the settled packing, so it takes the compaction's time
/// step as this fraction of the fill's: the low end of the lowering measured on the 50 mm
/// mould (1/3.7 to 1/4.4) and the 40 mm one (1/4.8), so that the estimate, and the Slurm
/// time limit made from it, stays above the run. Under the default ceiling the time step is
/// kept and this ratio is not used.
pub const SETTLED_DT_RATIO: f64 = 0.2;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlanFormat {
    /// Binders, particles, time step and estimated cost.
    Table,
    /// One binder name per line (for scripts: `xargs -P`).
    Ids,
    /// A Slurm job-array submission script.
    Slurm,
}

/// What `compactor plan` was asked for.
#[derive(Debug, Clone)]
pub struct PlanOptions {
    pub preset: Option<String>,
    pub closure: Option<PathBuf>,
    pub format: PlanFormat,
    /// Output folder of the runs (for `slurm`).
    pub out: PathBuf,
    pub cpus: u32,
    /// Where the Slurm script goes (default: standard output).
    pub script: Option<PathBuf>,
}

/// One binder's planned run.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    pub binder: String,
    pub eta_fl_pa_s: f64,
    pub particles: usize,
    /// The fill's time step (the scene's).
    pub dt_s: f64,
    /// The compaction's, estimated: `SETTLED_DT_RATIO` x `dt_s`.
    pub dt_compaction_s: f64,
    pub steps: f64,
}

/// Build each binder's mould scene (the time step is the one the run will use) and
/// estimate its steps: filling, the pressure ramp and the gyrations.
pub fn planned_runs(
    config: &Path,
    preset: Option<&str>,
    closure: Option<&Path>,
) -> Result<Vec<PlannedRun>> {
    let c = load_file(config, preset, closure)?;
    let cfg = &c.coarse;
    let closure_abs = std::fs::canonicalize(&c.closure_path)?;
    let mix = cfg.mix.summary()?;
    let regime = cfg.regime(&mix, &c.closure.parameters, &c.binders)?;
    let period = 2.0 * std::f64::consts::PI / regime.gyration_rate_rad_s;
    let v = crate::mould::impact_speed(&crate::mould::geometry(cfg, &mix));
    let mut out = Vec::new();
    for b in &c.binders {
        let (scene, _) = crate::mould::scene_text(
            cfg,
            &mix,
            b,
            &regime,
            &closure_abs,
            crate::mould::MouldPhase::Filling,
        )?;
        let (sim, _) = dem::io::scene::Scene::from_toml(&scene, &b.name)?.build()?;
        let compaction_s = (cfg.ramp_gyrations + cfg.gyrations as f64) * period;
        // With the "contact_step" ceiling the run lowers the ceiling on the settled specimen,
        // not the time step, unless the fill's ceiling is already zero (the zero-rate
        // viscosity binds; then it lowers the time step as without a ceiling).
        let keeps_dt = cfg
            .levers
            .lubrication_max_shear_rate_1_s
            .follows_contact_step()
            && sim.lubrication.and_then(|l| l.max_shear_rate_1_s) != Some(0.0);
        let contact_dt = cfg.levers.gyration_contact_step(&sim, v).unwrap_or(sim.dt);
        let dt_compaction_s = if keeps_dt {
            contact_dt
        } else {
            SETTLED_DT_RATIO * contact_dt
        };
        out.push(PlannedRun {
            binder: b.name.clone(),
            eta_fl_pa_s: b.eta_fl_pa_s,
            particles: sim.particles.len(),
            dt_s: sim.dt,
            dt_compaction_s,
            steps: (FILL_ESTIMATE_S / sim.dt + compaction_s / dt_compaction_s).ceil(),
        });
    }
    Ok(out)
}

/// `--config C [--preset P] [--closure F] --out O`, quoted for bash.
fn stage_args(config: &Path, o: &PlanOptions) -> String {
    let path = |p: &Path| Some(p.display().to_string());
    stage::slurm::flags(&[
        ("--config", path(config)),
        ("--preset", o.preset.clone()),
        ("--closure", o.closure.as_deref().and_then(path)),
        ("--out", path(&o.out)),
    ])
}

pub fn plan(config: &Path, o: &PlanOptions) -> Result<()> {
    // The names need no scene: `make coarse` asks for them before every run.
    if o.format == PlanFormat::Ids {
        for b in load_file(config, o.preset.as_deref(), o.closure.as_deref())?.binders {
            println!("{}", b.name);
        }
        return Ok(());
    }
    let runs = planned_runs(config, o.preset.as_deref(), o.closure.as_deref())?;
    match o.format {
        PlanFormat::Table => {
            println!(
                "{:<12} {:>12} {:>10} {:>12} {:>16} {:>12} {:>18}",
                "binder",
                "eta_fl_pa_s",
                "particles",
                "fill_dt_s",
                "est_compact_dt_s",
                "est_steps",
                "est_particle_steps"
            );
            for r in &runs {
                println!(
                    "{:<12} {:>12.4e} {:>10} {:>12.3e} {:>16.3e} {:>12.3e} {:>18.3e}",
                    r.binder,
                    r.eta_fl_pa_s,
                    r.particles,
                    r.dt_s,
                    r.dt_compaction_s,
                    r.steps,
                    r.steps * r.particles as f64
                );
            }
            println!(
                "(filling taken as {FILL_ESTIMATE_S} s of simulated time at the fill's dt; the ramp and \
                 the gyrations at the fill's dt when the lubrication's shear-rate ceiling keeps it \
                 (\"contact_step\"), else at {SETTLED_DT_RATIO} x it, the low end of the lowering to \
                 the settled specimen's lubrication limit measured so far: the run sets its own)"
            );
        }
        PlanFormat::Ids => unreachable!("answered above"),
        PlanFormat::Slurm => {
            let worst = runs
                .iter()
                .map(|r| r.steps * r.particles as f64)
                .fold(0.0, f64::max);
            let args = stage_args(config, o);
            let name = format!("compactor-{}", o.preset.as_deref().unwrap_or("default"));
            let job = stage::slurm::JobArray {
                name,
                workdir: std::env::current_dir()?.display().to_string(),
                tasks: runs.iter().map(|r| r.binder.clone()).collect(),
                task_command: format!(
                    "./target/release/compactor --threads $CPUS run {args} --binder $TASK"
                ),
                final_commands: vec![
                    format!("./target/release/compactor summary {args}"),
                    "# then the report, e.g. `make report` with the same CONFIG/PRESET/RESULTS"
                        .into(),
                ],
                cpus_per_task: o.cpus,
                time_limit_s: stage::slurm::time_limit_s(worst, o.cpus),
                log_dir: o.out.join("slurm").display().to_string(),
            };
            stage::slurm::emit(&job, o.script.as_deref())?;
        }
    }
    Ok(())
}
