//! `compactor mix|run|bench-scene|status|summary|study|plan`: thin command line over the library.
use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    version,
    about = "Coarse-scale DEM of the Superpave gyratory compactor (issue 6)"
)]
struct Cli {
    /// Worker threads (results are bit-identical for any count).
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    cmd: Cmd,
}

/// What every subcommand reads.
#[derive(Args)]
struct Input {
    #[arg(long, default_value = "pipeline.toml")]
    config: PathBuf,
    #[arg(long)]
    preset: Option<String>,
    /// Closure file replacing coarse.closure_file (path from the working directory).
    #[arg(long)]
    closure: Option<PathBuf>,
}

impl Input {
    /// The options of the subcommands that read DIR and simulate nothing.
    fn reading(&self, out: PathBuf) -> compactor::record::RunOptions {
        compactor::record::RunOptions {
            preset: self.preset.clone(),
            closure: self.closure.clone(),
            out,
            ..Default::default()
        }
    }
}

#[derive(Subcommand)]
enum Cmd {
    /// Mix design, coating and closure check per binder, particle counts.
    Mix {
        #[command(flatten)]
        input: Input,
    },
    /// Compaction run per binder (all, or --binder NAME): DIR/<binder>.csv and provenance.
    Run {
        #[command(flatten)]
        input: Input,
        #[arg(long)]
        binder: Option<String>,
        #[arg(long, default_value = "results/compaction")]
        out: PathBuf,
        #[arg(long)]
        quiet: bool,
        /// Stop each binder after this many gyrations of this invocation, its checkpoint
        /// kept (a later `run` resumes it; `bench-scene` reads it).
        #[arg(long)]
        stop_after_gyrations: Option<u32>,
    },
    /// A binder's run in progress in DIR (its checkpoint, past the ramp) as one `dem` scene
    /// continued for GYRATIONS gyrations: the spheres, walls, time step and coating as they
    /// are (docs/compactor.md); `scripts/bench_coated.py` times builds on it.
    BenchScene {
        #[command(flatten)]
        input: Input,
        #[arg(long)]
        binder: String,
        #[arg(long, default_value = "results/compaction")]
        out: PathBuf,
        #[arg(long, default_value_t = 3.0)]
        gyrations: f64,
        /// The scene file to write.
        #[arg(long)]
        scene: PathBuf,
    },
    /// Where each binder's run stands in DIR (done, in progress, not started), its pace and
    /// ETA, whether the config changed since, and the paired difference on a common filling;
    /// simulates nothing.
    Status {
        #[command(flatten)]
        input: Input,
        #[arg(long, default_value = "results/compaction")]
        out: PathBuf,
    },
    /// DIR/summary.csv and the figures from the curves already in DIR (after per-binder
    /// runs, e.g. cluster tasks); simulates nothing.
    Summary {
        #[command(flatten)]
        input: Input,
        #[arg(long, default_value = "results/compaction")]
        out: PathBuf,
    },
    /// A paired study on common fillings (the config's [study]: seeds, arms, contrasts):
    /// every arm for every seed into DIR/ARM/seed_K/, JOBS at a time on one thread each,
    /// then DIR/runs.csv, contrasts.csv and curves.png; resumes a killed study.
    Study {
        #[arg(long)]
        config: PathBuf,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        /// Only read the finished runs and write the tables (simulates nothing).
        #[arg(long)]
        analyse: bool,
    },
    /// The binder runs with their particles, time step and estimated cost; `--format ids`
    /// lists the names, `--format slurm` writes a job-array submission script.
    Plan {
        #[command(flatten)]
        input: Input,
        #[arg(long, value_enum, default_value = "table")]
        format: compactor::plan::PlanFormat,
        /// Output folder of the runs (for --format slurm).
        #[arg(long, default_value = "results/compaction")]
        out: PathBuf,
        /// CPUs per array task (for --format slurm).
        #[arg(long, default_value_t = 1)]
        cpus: u32,
        /// Where the script goes (default: standard output).
        #[arg(long)]
        script: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage::run_cli(cli.threads, env!("BUILD_COMMIT"), || run(cli.cmd))
}

fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Mix { input: i } => {
            let c =
                compactor::config::load_file(&i.config, i.preset.as_deref(), i.closure.as_deref())?;
            print!(
                "{}",
                compactor::report::report(&c.coarse, &c.binders, &c.closure)?
            );
        }
        Cmd::Run {
            input: i,
            binder,
            out,
            quiet,
            stop_after_gyrations,
        } => {
            let opts = compactor::record::RunOptions {
                preset: i.preset,
                closure: i.closure,
                binder,
                out,
                quiet,
                stop_after_gyrations,
                ..Default::default()
            };
            compactor::outputs::run_all(&i.config, &opts)?;
        }
        Cmd::BenchScene {
            input: i,
            binder,
            out,
            gyrations,
            scene,
        } => {
            let (_, done) = compactor::bench_scene::export(
                &i.config,
                &i.reading(out),
                &binder,
                gyrations,
                &scene,
            )?;
            eprintln!(
                "{}: binder {binder} after {done} gyrations, continued for {gyrations}",
                scene.display()
            );
        }
        Cmd::Status { input: i, out } => {
            let st = compactor::status::status(&i.config, &i.reading(out))?;
            print!("{}", compactor::status::table(&st));
        }
        Cmd::Summary { input: i, out } => {
            compactor::summary::summarise(&i.config, &i.reading(out))?;
        }
        Cmd::Study {
            config,
            out,
            jobs,
            analyse,
        } => {
            if analyse {
                compactor::study::analyse(&config, &out)?;
            } else {
                compactor::study::run(&config, &out, jobs)?;
            }
        }
        Cmd::Plan {
            input: i,
            format,
            out,
            cpus,
            script,
        } => {
            let opts = compactor::plan::PlanOptions {
                preset: i.preset,
                closure: i.closure,
                format,
                out,
                cpus,
                script,
            };
            compactor::plan::plan(&i.config, &opts)?;
        }
    }
    Ok(())
}
