//! `compactor mix|run`: thin command line over the library.
use anyhow::Result;
use clap::{Parser, Subcommand};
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

#[derive(Subcommand)]
enum Cmd {
    /// Mix design, coating and closure check per binder, particle counts.
    Mix {
        #[arg(long, default_value = "pipeline.toml")]
        config: PathBuf,
        #[arg(long)]
        preset: Option<String>,
    },
    /// Compaction run per binder (all, or --binder NAME): DIR/<binder>.csv and provenance.
    Run {
        #[arg(long, default_value = "pipeline.toml")]
        config: PathBuf,
        #[arg(long)]
        preset: Option<String>,
        #[arg(long)]
        binder: Option<String>,
        #[arg(long, default_value = "results/compaction")]
        out: PathBuf,
        #[arg(long)]
        quiet: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    dem::run_cli(cli.threads, || run(cli.cmd))
}

fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Mix { config, preset } => {
            let c = compactor::config::load_file(&config, preset.as_deref())?;
            print!(
                "{}",
                compactor::report::report(&c.coarse, &c.binders, &c.closure)?
            );
        }
        Cmd::Run {
            config,
            preset,
            binder,
            out,
            quiet,
        } => {
            let opts = compactor::outputs::RunOptions {
                preset,
                binder,
                out,
                quiet,
                stop_after_gyrations: None,
            };
            compactor::outputs::run_all(&config, &opts)?;
        }
    }
    Ok(())
}
