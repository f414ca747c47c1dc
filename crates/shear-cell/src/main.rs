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
        /// Stop each point after N steps as if killed (restart tests).
        #[arg(long, hide = true)]
        stop_after_steps: Option<u64>,
    },
    /// List the points with their physical parameters, levers and estimated cost.
    Plan {
        #[arg(long, default_value = "pipeline.toml")]
        config: PathBuf,
        #[arg(long)]
        preset: Option<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    dem::run_cli(cli.threads, || run(cli.cmd))
}

fn run(cmd: Cmd) -> anyhow::Result<()> {
    match cmd {
        Cmd::Run {
            config,
            preset,
            point,
            out,
            quiet,
            stop_after_steps,
        } => {
            let text = std::fs::read_to_string(&config)?;
            let cfg = shear_cell::config::load(&text, preset.as_deref())?;
            let out = out.unwrap_or_else(|| PathBuf::from("results/fine").join(&cfg.name));
            let rows = run_sweep(
                &config,
                &SweepOptions {
                    out: out.clone(),
                    preset,
                    point,
                    quiet,
                    checkpoint_every_steps: None,
                    stop_after_steps,
                },
            )?;
            println!(
                "{} point(s) in {}",
                rows.len(),
                out.join("sweep.csv").display()
            );
        }
        Cmd::Plan { config, preset } => {
            let text = std::fs::read_to_string(&config)?;
            let cfg = shear_cell::config::load(&text, preset.as_deref())?;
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
            for p in cfg.resolve()? {
                // The time step is the one the run will use: build the point's scene.
                let (scene, g) = shear_cell::cell::scene_text(&cfg, &p)?;
                let (sim, _) = dem::scene::Scene::from_toml(&scene, &p.point_id)?.build()?;
                let rate = p.v_wall_m_s / cfg.gap_m();
                let strain = cfg.transient_strain + cfg.measure_strain;
                // Compression: the wall travels from the loose height to about the gap at
                // the capped speed, then settles for at least 5 inertial times.
                let travel = (g.loose_height_m - cfg.gap_m()).max(0.0);
                let t_inertial = cfg.diameter_mean_m * (cfg.density_kg_m3 / p.sigma_pa).sqrt();
                let t_compress = travel / shear_cell::run::compression_speed(&cfg, p.sigma_pa)
                    + 5.0 * t_inertial;
                let steps = ((strain / rate + t_compress) / sim.dt).ceil();
                println!(
                    "{:<8} {:>12.4e} {:>10.4e} {:>12.4e} {:>12.4e} {:>12.3e} {:>12.3e} {:>14.3e}",
                    p.point_id,
                    p.eta_fl_pa_s,
                    p.sigma_pa,
                    p.v_wall_m_s,
                    p.youngs_modulus_pa,
                    sim.dt,
                    steps,
                    steps * sim.particles.len() as f64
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
    }
    Ok(())
}
