//! `shear-cell run|plan`: thin command line over the library.
use clap::{Parser, Subcommand};
use shear_cell::sweep::{run_sweep, SweepOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "shear-cell",
    version,
    about = "Fine-scale shear-cell sweep of the FAM rheology"
)]
struct Cli {
    /// Worker threads (results are bit-identical for any count).
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the sweep (or one point), skipping points already done with the same inputs.
    Run {
        #[arg(long, default_value = "pipeline.toml")]
        config: PathBuf,
        #[arg(long)]
        preset: Option<String>,
        /// Run only this point (for cluster job arrays).
        #[arg(long)]
        point: Option<String>,
        /// Output folder (default results/fine/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long)]
        quiet: bool,
        /// Run nothing: gather the points finished so far into sweep.csv (while a cluster
        /// array still runs the rest).
        #[arg(long, conflicts_with = "point")]
        assemble_only: bool,
        /// Stop each point after N steps as if killed (restart tests).
        #[arg(long, hide = true)]
        stop_after_steps: Option<u64>,
    },
    /// List the points with their physical parameters, levers and estimated cost, or
    /// (`--format slurm`) write a Slurm job-array submission script of the sweep.
    Plan {
        #[arg(long, default_value = "pipeline.toml")]
        config: PathBuf,
        #[arg(long)]
        preset: Option<String>,
        #[arg(long, value_enum, default_value = "table")]
        format: PlanFormat,
        /// Output folder the jobs write (default results/fine/NAME), for `--format slurm`.
        #[arg(long)]
        out: Option<PathBuf>,
        /// CPUs per array task, for `--format slurm`.
        #[arg(long, default_value_t = 1)]
        cpus: u32,
        /// Where the script goes (default: standard output), for `--format slurm`.
        #[arg(long)]
        script: Option<PathBuf>,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum PlanFormat {
    /// Points, levers, time step and estimated cost.
    Table,
    /// One point id per line (for scripts: `xargs -P`).
    Ids,
    /// A Slurm job-array submission script.
    Slurm,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage::run_cli(cli.threads, env!("BUILD_COMMIT"), || run(cli.cmd))
}

/// The `[fine]` section of `config` (with `preset`); every error names the file.
fn read_config(
    config: &std::path::Path,
    preset: Option<&str>,
) -> anyhow::Result<shear_cell::config::FineConfig> {
    use anyhow::Context;
    let text = std::fs::read_to_string(config)
        .with_context(|| format!("reading the config {}", config.display()))?;
    shear_cell::config::load(&text, preset).with_context(|| format!("config {}", config.display()))
}

fn run(cmd: Cmd) -> anyhow::Result<()> {
    match cmd {
        Cmd::Run {
            config,
            preset,
            point,
            out,
            quiet,
            assemble_only,
            stop_after_steps,
        } => {
            let cfg = read_config(&config, preset.as_deref())?;
            let out = out.unwrap_or_else(|| PathBuf::from("results/fine").join(&cfg.name));
            let rows = run_sweep(
                &config,
                &SweepOptions {
                    out: out.clone(),
                    preset,
                    point: point.clone(),
                    quiet,
                    checkpoint_every_steps: None,
                    stop_after_steps,
                    assemble_only,
                },
            )?;
            if point.is_none() {
                println!(
                    "{} point(s) in {}",
                    rows.len(),
                    out.join("sweep.csv").display()
                );
            } else if let Some(id) = &point {
                println!(
                    "point {id} done in {} (a run without --point assembles sweep.csv)",
                    out.join("points").join(id).display()
                );
            }
        }
        Cmd::Plan {
            config,
            preset,
            format,
            out,
            cpus,
            script,
        } => {
            let cfg = read_config(&config, preset.as_deref())?;
            // The ids need no scene: `make fine` asks for them before every run.
            if let PlanFormat::Ids = format {
                for p in cfg.resolve()? {
                    println!("{}", p.point_id);
                }
                return Ok(());
            }
            let mut rows = Vec::new();
            for p in cfg.resolve()? {
                // The time step is the one the run will use: build the point's scene.
                let (scene, g) = shear_cell::cell::scene_text(&cfg, &p)?;
                let (sim, _) = dem::io::scene::Scene::from_toml(&scene, &p.point_id)?.build()?;
                let rate = p.v_wall_m_s / cfg.gap_m();
                let strain = cfg.transient_strain + cfg.measure_strain;
                // Compression: the wall travels from the loose height to about the gap at
                // the capped speed, then settles for at least 5 inertial times.
                let travel = (g.loose_height_m - cfg.gap_m()).max(0.0);
                let t_inertial = cfg.diameter_mean_m * (cfg.density_kg_m3 / p.sigma_pa).sqrt();
                let t_compress = travel / shear_cell::run::compression_speed(&cfg, p.sigma_pa)
                    + 5.0 * t_inertial;
                let steps = ((strain / rate + t_compress) / sim.dt).ceil();
                rows.push((p, sim.dt, steps, steps * sim.particles.len() as f64));
            }
            match format {
                PlanFormat::Table => {
                    println!(
                        "{:<8} {:>12} {:>10} {:>12} {:>12} {:>12} {:>12} {:>14}",
                        "point_id",
                        "eta_fl_pa_s",
                        "sigma_pa",
                        "v_wall_m_s",
                        "E_pa",
                        "dt_s",
                        "est_steps",
                        "est_particle_steps"
                    );
                    for (p, dt, steps, ps) in &rows {
                        println!(
                            "{:<8} {:>12.4e} {:>10.4e} {:>12.4e} {:>12.4e} {:>12.3e} {:>12.3e} {:>14.3e}",
                            p.point_id, p.eta_fl_pa_s, p.sigma_pa, p.v_wall_m_s, p.youngs_modulus_pa, dt, steps, ps
                        );
                    }
                    println!(
                        "(compression, then shear at the nominal wall speed for a strain of {} + {}; the \
                         adaptive transient may extend it up to {} + {})",
                        cfg.transient_strain,
                        cfg.measure_strain,
                        cfg.max_transient_strain,
                        cfg.measure_strain
                    );
                }
                PlanFormat::Ids => unreachable!("answered above"),
                PlanFormat::Slurm => {
                    let out = out.unwrap_or_else(|| PathBuf::from("results/fine").join(&cfg.name));
                    let worst = rows.iter().map(|r| r.3).fold(0.0, f64::max);
                    let job = stage::slurm::JobArray {
                        name: format!("shear-cell-{}", cfg.name),
                        workdir: std::env::current_dir()?.display().to_string(),
                        tasks: rows.iter().map(|r| r.0.point_id.clone()).collect(),
                        task_command: format!(
                            "./target/release/shear-cell --threads $CPUS run {} --point $TASK --quiet",
                            stage_args(&config, preset.as_deref(), &out)
                        ),
                        final_commands: vec![
                            format!(
                                "./target/release/shear-cell run {} --quiet",
                                stage_args(&config, preset.as_deref(), &out)
                            ),
                            "# then the fit (closure-fit), e.g. `make fit` with the same CONFIG/PRESET/RESULTS".into(),
                        ],
                        cpus_per_task: cpus,
                        time_limit_s: stage::slurm::time_limit_s(worst, cpus),
                        log_dir: out.join("slurm").display().to_string(),
                    };
                    stage::slurm::emit(&job, script.as_deref())?;
                }
            }
        }
    }
    Ok(())
}

/// `--config C [--preset P] --out O`, quoted for bash.
fn stage_args(config: &std::path::Path, preset: Option<&str>, out: &std::path::Path) -> String {
    stage::slurm::flags(&[
        ("--config", Some(config.display().to_string())),
        ("--preset", preset.map(str::to_string)),
        ("--out", Some(out.display().to_string())),
    ])
}
