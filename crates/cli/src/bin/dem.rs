//! `dem`: run scene files and the reference benchmark. Thin over the `dem` library.
use clap::{Parser, Subcommand};
use dem::physics::material::DampingModel;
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
    /// The reference benchmark (bench/README.md): prints one JSON line.
    Bench {
        /// Packed bed file (default: target/bench-beds/reference_20000.txt, which
        /// `make bench-beds` makes with `dem make-bed`).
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
        /// With --lubrication-pa-s: apply the lubrication between spheres every K steps as
        /// K steps' impulse (multiple time stepping; docs/scene-format.md, [fluid]).
        #[arg(long, default_value_t = 1)]
        lubrication_every_steps: u32,
        /// Sliding friction of the spheres and the wall (the peer deck's 0.1; 0 measures
        /// what a frictionless scene costs).
        #[arg(long, default_value_t = 0.1)]
        friction: f64,
        /// After the timed steps, time this many forced neighbour rebuilds (the search
        /// cost, which a static bed never pays while timed).
        #[arg(long, default_value_t = 0)]
        rebuilds: u32,
    },
    /// Pour spheres of a size distribution into a periodic box, settle them under gravity
    /// and write the bed in the reference format (for `dem bench --from`).
    MakeBed {
        /// Size distribution as JSON, e.g. {"distribution":"uniform","min_m":2e-3,"max_m":4e-3}
        /// or {"distribution":"classes","diameters_m":[[..,..]],"number_fraction":[..]}.
        #[arg(long)]
        sizes_json: String,
        #[arg(long, default_value_t = 20000)]
        count: usize,
        /// Side of the square periodic box, m.
        #[arg(long)]
        side_m: f64,
        /// Young's modulus as a fraction of granite's (the bed is benched at it).
        #[arg(long, default_value_t = 1e-3)]
        young_scale: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Settled when the mean speed, 500 steps after a quench, is below this.
        #[arg(long, default_value_t = 1e-3)]
        rest_speed_m_s: f64,
        #[arg(long, default_value_t = 400_000)]
        max_steps: u64,
        #[arg(long)]
        out: PathBuf,
        /// Also write the bed as a LAMMPS/LIGGGHTS data file (for bench/in.liggghts).
        #[arg(long)]
        lammps_data: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage::run_cli(cli.threads, env!("BUILD_COMMIT"), || run(cli.cmd))
}

/// `e`, naming the scene file when the error is about its content.
fn in_scene(scene: &std::path::Path, e: dem::error::DemError) -> anyhow::Error {
    if e.is_about_the_input() {
        anyhow::Error::new(e).context(format!("scene {}", scene.display()))
    } else {
        e.into()
    }
}

fn run(cmd: Cmd) -> anyhow::Result<()> {
    match cmd {
        Cmd::Run {
            scene,
            out,
            force,
            stop_after_steps,
        } => {
            let s = dem::io::runner::run_scene(
                &scene,
                &out,
                &dem::io::runner::RunOptions {
                    force,
                    stop_after_steps,
                },
            )
            .map_err(|e| in_scene(&scene, e))?;
            if s.already_complete {
                eprintln!(
                    "dem: {} already holds the finished run of this scene; nothing to do",
                    out.display()
                );
            }
            println!("{}", serde_json::to_string(&s)?);
        }
        Cmd::Check { scene } => {
            let (sc, _) = dem::io::scene::Scene::load(&scene).map_err(|e| in_scene(&scene, e))?;
            let (sim, info) = sc.build().map_err(|e| in_scene(&scene, e))?;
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
            lubrication_every_steps,
            friction,
            rebuilds,
        } => {
            if let Err(e) =
                dem::engine::simulation::check_lubrication_every_steps(lubrication_every_steps)
            {
                anyhow::bail!("--lubrication-every-steps {e}");
            }
            if lubrication_every_steps != 1 && lubrication_pa_s.is_none() {
                anyhow::bail!("--lubrication-every-steps needs --lubrication-pa-s");
            }
            if !(0.0..=10.0).contains(&friction) {
                anyhow::bail!("--friction must be in [0, 10], got {friction}");
            }
            let path =
                from.unwrap_or_else(|| PathBuf::from(dem_bench::reference_bed::REFERENCE_BED));
            if !path.exists() {
                anyhow::bail!(
                    "no bed at {}: make the reference beds with `make bench-beds`, or give \
                     --from BED (a file written by `dem make-bed`)",
                    path.display()
                );
            }
            let (nx, ny) = parse_pair(&replicate)?;
            let damping = match damping.as_str() {
                "liggghts" => DampingModel::Liggghts,
                "tsuji_clamped" => DampingModel::TsujiClamped,
                other => {
                    anyhow::bail!("--damping must be liggghts or tsuji_clamped, got `{other}`")
                }
            };
            let bed = dem_bench::reference_bed::read_packed(&path)?;
            let mut sim = dem_bench::reference_bed::bench_simulation(
                &bed,
                nx,
                ny,
                damping,
                lubrication_pa_s,
                friction,
            );
            sim.set_lubrication_every_steps(lubrication_every_steps);
            // The bench sets dt itself (the peer deck's) and checks no limit: its lubricated
            // runs already sit above the conservative explicit limit (every pair at h_min)
            // and are stable because few pairs are that close. The limit is printed; an
            // unstable period stops at the speed guard with the sphere named.
            if lubrication_every_steps > 1 {
                let limit = dem::engine::timestep::lubrication_step(&sim, 0.1);
                eprintln!(
                    "dem bench: coating every {lubrication_every_steps} steps: conservative \
                     explicit limit {limit:.3e} s at that period, dt {:.3e} s",
                    sim.dt
                );
            }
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
            let checksum = sim.state_checksum();
            let (fast, max_speed) = (0..n)
                .map(|i| (i, sim.particles.vel[i].norm()))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let (r_min, r_max) = sim
                .particles
                .radius
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
            // Forced rebuilds come after the checksum: they reorder the particles.
            let t1 = Instant::now();
            for _ in 0..rebuilds {
                sim.rebuild_now();
            }
            let rebuild_s = t1.elapsed().as_secs_f64() / rebuilds.max(1) as f64;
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
                    "ns_per_contact": wall_s * 1e9
                        / (steps as f64 * (pairs + wall_contacts).max(1) as f64),
                    "size_ratio": r_max / r_min,
                    "max_speed_m_s": max_speed,
                    "fastest_particle": {"z_m": sim.particles.pos[fast].z, "radius_m": sim.particles.radius[fast]},
                    "young_scale": bed.young_scale,
                    "rebuild_s": if rebuilds > 0 { Some(rebuild_s) } else { None },
                    "peak_rss_bytes": dem_bench::reference_bed::peak_rss_bytes(),
                    "state_checksum": checksum,
                    "bed_file": path.display().to_string(),
                    "lubrication_pa_s": lubrication_pa_s,
                    "lubrication_every_steps": lubrication_every_steps,
                    "friction": friction,
                })
            );
        }
        Cmd::MakeBed {
            sizes_json,
            count,
            side_m,
            young_scale,
            seed,
            rest_speed_m_s,
            max_steps,
            out,
            lammps_data,
        } => {
            let sizes: dem::setup::packing::SizeDistribution = serde_json::from_str(&sizes_json)
                .map_err(|e| anyhow::anyhow!("--sizes-json: {e}"))?;
            let spec = dem_bench::settled_bed::BedSpec {
                sizes,
                count,
                side_m,
                young_scale,
                seed,
                rest_speed_m_s,
                max_steps,
            };
            let t0 = Instant::now();
            let (bed, report) = dem_bench::settled_bed::settle_bed(&spec, |step, mean, max| {
                if step % 5_000 == 0 {
                    eprintln!(
                        "dem make-bed: step {step}, mean speed {mean:.2e} m/s, fastest {max:.2e} m/s"
                    );
                }
            })?;
            let provenance = format!(
                "made by: {} make-bed; seed {seed}; count {count}; side_m {side_m}; \
                 rest_speed_m_s {rest_speed_m_s}\nsizes {sizes_json}\nsettle {}",
                dem::CODE_VERSION,
                serde_json::to_string(&report)?
            );
            dem_bench::settled_bed::write_packed(&bed, &out, &provenance)?;
            if let Some(data) = &lammps_data {
                let density =
                    dem_bench::settled_bed::bench_material(0.1, young_scale).density_kg_m3;
                dem_bench::settled_bed::write_lammps_data(&bed, density, data)?;
            }
            println!(
                "{}",
                serde_json::json!({"out": out.display().to_string(), "wall_s": t0.elapsed().as_secs_f64(), "settle": report})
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
