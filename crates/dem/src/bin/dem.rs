//! `dem`: run scene files and the reference benchmark. Thin over the `dem` library.
use clap::{Parser, Subcommand};
use dem::material::DampingModel;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "dem",
    version,
    about = "Discrete element engine: run scenes, benchmark"
)]
struct Cli {
    /// Worker threads (results are bit-identical for any count). Default: all cores.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scene file; resumes from DIR/checkpoint.bin if a run of the same scene was cut.
    Run {
        scene: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Start over even if DIR holds a run.
        #[arg(long)]
        force: bool,
        /// Stop after N steps as if killed (for restart tests).
        #[arg(long, hide = true)]
        stop_after_steps: Option<u64>,
    },
    /// Check a scene file and print the time-step limits, without running it.
    Check { scene: PathBuf },
    /// The reference benchmark of shared/bench/: prints one JSON line.
    Bench {
        /// Packed bed file (default: shared/bench/packed_20000.txt).
        #[arg(long)]
        from: Option<PathBuf>,
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        #[arg(long, default_value_t = 300)]
        warmup: u64,
        /// Tile the bed NX,NY times in x and y.
        #[arg(long, default_value = "1,1")]
        replicate: String,
        /// Damping map: liggghts (identical physics to the peer deck) or tsuji_clamped.
        #[arg(long, default_value = "liggghts")]
        damping: String,
        /// Add lubrication by a fluid of this viscosity (h_min = <d>/10, h_max = <d>).
        #[arg(long)]
        lubrication_pa_s: Option<f64>,
        /// Sliding friction of the spheres and the wall (the peer deck's 0.1; 0 measures
        /// what a frictionless scene costs).
        #[arg(long, default_value_t = 0.1)]
        friction: f64,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    dem::run_cli(cli.threads, || run(cli.cmd))
}

fn run(cmd: Cmd) -> anyhow::Result<()> {
    match cmd {
        Cmd::Run {
            scene,
            out,
            force,
            stop_after_steps,
        } => {
            let s = dem::runner::run_scene(
                &scene,
                &out,
                &dem::runner::RunOptions {
                    force,
                    stop_after_steps,
                },
            )?;
            if s.already_complete {
                eprintln!(
                    "dem: {} already holds the finished run of this scene; nothing to do",
                    out.display()
                );
            }
            println!("{}", serde_json::to_string(&s)?);
        }
        Cmd::Check { scene } => {
            let (sc, _) = dem::scene::Scene::load(&scene)?;
            let (sim, info) = sc.build()?;
            println!(
                "{}",
                serde_json::json!({
                    "particles": sim.particles.len(),
                    "dt_s": info.dt_s,
                    "steps": info.steps,
                    "limits": info.limits,
                    "limit_s": info.limits.limit_s(),
                })
            );
        }
        Cmd::Bench {
            from,
            steps,
            warmup,
            replicate,
            damping,
            lubrication_pa_s,
            friction,
        } => {
            if !(0.0..=10.0).contains(&friction) {
                anyhow::bail!("--friction must be in [0, 10], got {friction}");
            }
            let path = from.unwrap_or_else(dem::bench::default_bed_path);
            let (nx, ny) = parse_pair(&replicate)?;
            let damping = match damping.as_str() {
                "liggghts" => DampingModel::Liggghts,
                "tsuji_clamped" => DampingModel::TsujiClamped,
                other => {
                    anyhow::bail!("--damping must be liggghts or tsuji_clamped, got `{other}`")
                }
            };
            let bed = dem::bench::read_packed(&path)?;
            let mut sim =
                dem::bench::bench_simulation(&bed, nx, ny, damping, lubrication_pa_s, friction);
            for _ in 0..warmup {
                sim.step()?;
            }
            let rebuilds0 = sim.neighbours.rebuilds;
            let t0 = Instant::now();
            for _ in 0..steps {
                sim.step()?;
            }
            let wall_s = t0.elapsed().as_secs_f64();
            let (pairs, wall_contacts) = sim.contact_counts();
            let n = sim.particles.len();
            let wall_fz: f64 = sim.walls.iter().map(|w| w.body.force.z).sum();
            let weight: f64 = sim.particles.mass.iter().sum::<f64>() * 9.81;
            println!(
                "{}",
                serde_json::json!({
                    "code": "dem",
                    "particles": n,
                    "steps": steps,
                    "warmup_steps": warmup,
                    "threads": rayon::current_num_threads(),
                    "dt_s": sim.dt,
                    "wall_s": wall_s,
                    "particle_steps_per_s": n as f64 * steps as f64 / wall_s,
                    "contacts_per_particle": 2.0 * pairs as f64 / n as f64,
                    "wall_contacts": wall_contacts,
                    "wall_force_z_n": wall_fz,
                    "bed_weight_n": weight,
                    "neighbour_pairs": sim.pairs.len(),
                    "neighbour_rebuilds": sim.neighbours.rebuilds - rebuilds0,
                    "peak_rss_bytes": dem::bench::peak_rss_bytes(),
                    "state_checksum": sim.state_checksum(),
                    "bed_file": path.display().to_string(),
                    "lubrication_pa_s": lubrication_pa_s,
                    "friction": friction,
                })
            );
        }
    }
    Ok(())
}

fn parse_pair(s: &str) -> anyhow::Result<(usize, usize)> {
    let v: Vec<&str> = s.split(',').collect();
    if v.len() != 2 {
        anyhow::bail!("--replicate takes NX,NY (for example 3,3), got `{s}`");
    }
    let a: usize = v[0].trim().parse()?;
    let b: usize = v[1].trim().parse()?;
    if a == 0 || b == 0 {
        anyhow::bail!("--replicate factors must be >= 1, got `{s}`");
    }
    Ok((a, b))
}
