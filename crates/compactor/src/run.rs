//! One binder's compaction: fill, place the top plate, ramp the pressure, gyrate, and log
//! one row per gyration (issue 6). Checkpointed at phase ends and after every gyration; the
//! outputs are written atomically at the end.
use crate::config::{Binder, CoarseConfig, Regime};
use crate::mix::MixSummary;
use crate::mould::{scene_text, MouldPhase};
use crate::probe::sorted_sum;
use anyhow::{bail, Context, Result};
use dem::engine::simulation::Simulation;
use dem::geometry::bodies::{Load, Orbit, Precession};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Wall indices in the scene (order of `mould::scene_text`).
const MOULD: usize = 0;
const BOTTOM: usize = 1;
const TOP: usize = 2;

use crate::record::GyrationRow;

/// Probe samples per gyration (evenly spaced in its steps; the last at its end).
const PROBES_PER_GYRATION: u64 = 8;

/// The walls' snapshot beside a particle snapshot `gyration_NNNNN.vtu`.
fn walls_name(particles: &str) -> String {
    particles.replacen("gyration_", "walls_", 1)
}

pub struct Outcome {
    pub rows: Vec<GyrationRow>,
    pub scene: String,
    pub particles: usize,
    pub coarse_volume_m3: f64,
    pub fill_time_s: f64,
    /// The filling's time step and the compaction's (they differ when the run lowered it).
    pub fill_dt_s: f64,
    pub dt_s: f64,
    /// Steps of the whole run.
    pub steps: u64,
    /// The lubrication's shear-rate ceiling during the filling and during the compaction.
    pub fill_shear_rate_ceiling_1_s: Option<f64>,
    pub shear_rate_ceiling_1_s: Option<f64>,
    /// The filling's key (`crate::filling::key`) and whether this run read it from
    /// `RunControl::filling_file` rather than simulating it.
    pub filling_key_sha256: String,
    pub filling_reused: bool,
}

fn set_gyration(sim: &mut Simulation, tilt: f64, rate: f64, t0: f64) {
    let phase = -rate * t0;
    let pivot = [0.0, 0.0, 0.0];
    sim.walls[MOULD].body.precession = Some(Precession {
        tilt_rad: tilt,
        rate_rad_s: rate,
        phase_rad: phase,
        pivot_m: pivot,
    });
    for w in [BOTTOM, TOP] {
        sim.walls[w].body.orbit = Some(Orbit {
            tilt_rad: tilt,
            rate_rad_s: rate,
            phase_rad: phase,
            pivot_m: pivot,
        });
    }
}

/// How a binder's run is cut into resumable pieces.
#[derive(Debug, Clone, Default)]
pub struct RunControl {
    /// Checkpoint file (None: no checkpoints); written after the filling, after the ramp
    /// and after every gyration, so a killed run loses at most the gyration in progress.
    pub checkpoint: Option<std::path::PathBuf>,
    /// The run's input hash: a checkpoint of other inputs is ignored.
    pub input_sha256: String,
    /// Stop (as if killed) after this many gyrations of this invocation (restart tests).
    pub stop_after_gyrations: Option<u32>,
    /// Folder of the particle snapshots (None: none).
    pub snapshot_dir: Option<std::path::PathBuf>,
    /// Progress lines during the filling and the ramp (stderr).
    pub verbose: bool,
    /// Where settled specimens are shared by runs that fill alike (None: each run fills its
    /// own): the file of this run's filling key ([`filling_path`]) is read if present,
    /// written otherwise (`crate::filling`).
    pub filling_dir: Option<std::path::PathBuf>,
}

/// The file of filling `key` in a filling folder.
pub fn filling_path(dir: &Path, key: &str) -> std::path::PathBuf {
    dir.join(format!("{}.bin", &key[..key.len().min(16)]))
}

/// The filling's scene and key for `filling` (the binder whose coating fills).
pub fn filling_scene_and_key(
    cfg: &CoarseConfig,
    mix: &MixSummary,
    filling: &Binder,
    regime: &Regime,
    closure_path: &Path,
) -> Result<(String, String)> {
    let scene = scene_text(cfg, mix, filling, regime, closure_path, MouldPhase::Filling)?.0;
    let key = crate::filling::key(&scene, cfg);
    Ok((scene, key))
}

/// Outcome of [`run_binder`]: finished, or stopped on request (simulated kill).
pub enum BinderRun {
    Done(Box<Outcome>),
    Stopped,
}

/// Where a run stands: saved with the simulation in checkpoints.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Progress {
    /// Top of the settled mix (None: still filling).
    z_top: Option<f64>,
    fill_time_s: f64,
    fill_dt_s: f64,
    fill_shear_rate_ceiling_1_s: Option<f64>,
    ramped: bool,
    rows: Vec<GyrationRow>,
    series: Vec<(f64, String)>,
    wall_s: f64,
}

#[derive(Serialize, Deserialize)]
struct Checkpoint {
    input_sha256: String,
    sim: Simulation,
    progress: Progress,
    /// The filling was read from `RunControl::filling_file`.
    filling_reused: bool,
}

/// A checkpoint written before `filling_reused` was recorded (model 6's 150 mm runs made them):
/// still resumed, its filling simulated.
#[derive(Deserialize)]
struct CheckpointStop28 {
    input_sha256: String,
    sim: Simulation,
    progress: Progress,
}

fn read_checkpoint(path: &Path) -> Option<Checkpoint> {
    let bytes = std::fs::read(path).ok()?;
    postcard::from_bytes(&bytes).ok().or_else(|| {
        let c: CheckpointStop28 = postcard::from_bytes(&bytes).ok()?;
        Some(Checkpoint {
            input_sha256: c.input_sha256,
            sim: c.sim,
            progress: c.progress,
            filling_reused: false,
        })
    })
}

/// A run's state in its gyrations, from its checkpoint `path` (`OUT/BINDER/checkpoint.bin`
/// while the run is in progress): the simulation and the gyrations done. An error names
/// the file when there is none, it is of other inputs than `input_sha256`, or the run is
/// still filling or ramping the load.
pub fn gyration_state(path: &Path, input_sha256: &str) -> Result<(Simulation, usize)> {
    let Some(c) = read_checkpoint(path) else {
        bail!(
            "{}: no readable checkpoint (a binder's checkpoint exists while its `compactor run` is in progress, and is removed when it finishes)",
            path.display()
        );
    };
    if c.input_sha256 != input_sha256 {
        bail!(
            "{}: the checkpoint was written for other inputs (input_sha256 {} there, {} for this config, preset and closure)",
            path.display(),
            c.input_sha256,
            input_sha256
        );
    }
    if !c.progress.ramped {
        bail!(
            "{}: the run is still filling or ramping the load; its gyrations have not started",
            path.display()
        );
    }
    Ok((c.sim, c.progress.rows.len()))
}

/// Record the wall time so far in `pr` and write the checkpoint (if any).
fn save(
    ctl: &RunControl,
    sim: &Simulation,
    pr: &mut Progress,
    filling_reused: bool,
    wall_s: f64,
) -> Result<()> {
    pr.wall_s = wall_s;
    if let Some(path) = &ctl.checkpoint {
        let c = Checkpoint {
            input_sha256: ctl.input_sha256.clone(),
            sim: sim.clone(),
            progress: pr.clone(),
            filling_reused,
        };
        stage::atomic_write(path, &postcard::to_stdvec(&c)?)?;
    }
    Ok(())
}

/// `filling`: the binder whose coating acts during the filling (`binder` itself unless
/// `coarse.levers.filling_binder` names another); `binder`'s coating from the top plate on.
#[allow(clippy::too_many_arguments)]
pub fn run_binder(
    cfg: &CoarseConfig,
    mix: &MixSummary,
    binder: &Binder,
    filling: &Binder,
    regime: &Regime,
    closure_path: &Path,
    ctl: &RunControl,
    progress: &mut dyn FnMut(&[GyrationRow]) -> Result<()>,
) -> Result<BinderRun> {
    let start = Instant::now();
    let snapshot_dir = ctl.snapshot_dir.as_deref();
    let (scene, geom) = scene_text(cfg, mix, binder, regime, closure_path, MouldPhase::Gyration)?;
    // The filling's mould differs from this binder's gyration mould in the coating only
    // (the filling binder's, in physical time: the same seed, spheres, walls and h_max).
    let build = |text: &str, name: &str| -> Result<Simulation> {
        let sc = dem::io::scene::Scene::from_toml(text, &format!("mould of binder {name}"))?;
        Ok(sc
            .build()
            .with_context(|| format!("building the mould of binder {name}"))?
            .0)
    };
    let (fill_scene, fill_key) = filling_scene_and_key(cfg, mix, filling, regime, closure_path)?;
    let filling_file = ctl
        .filling_dir
        .as_deref()
        .map(|d| filling_path(d, &fill_key));
    let resumed = ctl
        .checkpoint
        .as_deref()
        .and_then(read_checkpoint)
        .filter(|c| {
            // Hours of a 150 mm run can sit in a checkpoint: say why it is not resumed.
            let same = c.input_sha256 == ctl.input_sha256;
            if !same && ctl.verbose {
                eprintln!(
                    "binder {}: its checkpoint was written for other inputs (input_sha256 {} there, {} now: the config, closure, code or model changed), so the run starts over",
                    binder.name,
                    &c.input_sha256[..c.input_sha256.len().min(12)],
                    &ctl.input_sha256[..ctl.input_sha256.len().min(12)]
                );
            }
            same
        });
    let mut filling_reused = resumed.as_ref().is_some_and(|c| c.filling_reused);
    let (mut sim, mut pr) = match resumed {
        Some(c) => (c.sim, c.progress),
        None => {
            let sim = build(&fill_scene, &filling.name)?;
            let pr = Progress {
                fill_dt_s: sim.dt,
                fill_shear_rate_ceiling_1_s: sim.lubrication.and_then(|l| l.max_shear_rate_1_s),
                ..Progress::default()
            };
            (sim, pr)
        }
    };
    let wall_s0 = pr.wall_s;
    let wall = |start: &Instant| wall_s0 + start.elapsed().as_secs_f64();
    let p = &sim.particles;
    let n = p.len();
    // Sums in a fixed order (the engine re-sorts particles; a resumed run must give the
    // same bits).
    let coarse_volume = sorted_sum(
        p.radius
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .collect(),
    );
    let mass = sorted_sum(p.mass.clone());
    let d_mean = 2.0 * sorted_sum(p.radius.clone()) / n as f64;
    let density = cfg.mix.aggregate_density_kg_m3;
    if let Some(dir) = snapshot_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    // Snapshots: after filling and every `snapshot_every_gyrations` (and the last); the
    // particles and, in a second series, the mould and plates (plates drawn at the mould's
    // radius).
    let plate_radius = 0.5 * cfg.mould_diameter_m;
    let snapshot = |sim: &Simulation, g: u32, series: &mut Vec<(f64, String)>| -> Result<()> {
        if let Some(dir) = snapshot_dir {
            let name = format!("gyration_{g:05}.vtu");
            dem::io::output::write_vtu(&dir.join(&name), sim)?;
            dem::io::output::write_walls_vtu(&dir.join(walls_name(&name)), sim, plate_radius)?;
            series.push((sim.time, name));
            dem::io::output::write_pvd(&dir.join("particles.pvd"), series)?;
            let walls: Vec<(f64, String)> =
                series.iter().map(|(t, n)| (*t, walls_name(n))).collect();
            dem::io::output::write_pvd(&dir.join("walls.pvd"), &walls)?;
        }
        Ok(())
    };
    // 1. Filling under gravity in the tilted, still mould, and 2. the top plate on the mix;
    // or the settled specimen of an earlier run that filled alike.
    if pr.z_top.is_none() {
        let saved = filling_file
            .as_deref()
            .and_then(|path| crate::filling::load(path, &fill_key).map(|s| (path, s)));
        let z_top = match saved {
            Some((path, (settled, z_top))) => {
                sim = settled;
                filling_reused = true;
                if ctl.verbose {
                    eprintln!(
                        "  {} filling read from {} (settled after {:.3} s; filled alike, bit for bit)",
                        binder.name,
                        path.display(),
                        sim.time
                    );
                }
                z_top
            }
            None => {
                let name = &binder.name;
                let threshold = cfg.settle_energy_fraction * mass * 9.81 * d_mean;
                let z_top =
                    crate::filling::settle(&mut sim, threshold, TOP, name, ctl.verbose, &|| {
                        wall(&start)
                    })?;
                // A filling file that cannot be written costs the other binders their
                // filling, not this run.
                if let Some(path) = &filling_file {
                    if let Err(e) = crate::filling::save(path, &fill_key, &sim, z_top) {
                        eprintln!("  {name}: warning: the filling is not shared: {e:#}");
                    }
                }
                z_top
            }
        };
        pr.fill_time_s = sim.time;
        pr.z_top = Some(z_top);
        // From here on this binder's coating, time-compressed for the gyrations.
        let own = build(&scene, &binder.name)?.lubrication;
        let same_range = own.map(|l| (l.h_min_m, l.h_max_m, l.wall_h_max_m))
            == sim
                .lubrication
                .map(|l| (l.h_min_m, l.h_max_m, l.wall_h_max_m));
        if !same_range {
            bail!(
                "binders {} and {} have coatings of different range: one filling cannot serve \
                 both (unset coarse.levers.filling_binder)",
                binder.name,
                filling.name
            );
        }
        sim.lubrication = own;
        sim.set_lubrication_every_steps(cfg.levers.lubrication_every_steps);
        if ctl.verbose && filling.name != binder.name {
            eprintln!(
                "  {} filled with the coating of {} (coarse.levers.filling_binder); its own from here on",
                binder.name, filling.name
            );
        }
        // The explicit lubrication limit was evaluated on the loose column; the settled
        // specimen (and the top plate) put more lubricated neighbours on each sphere, so
        // it is evaluated again here: with the "contact_step" ceiling, the ceiling is
        // lowered to keep the time step; otherwise (or if even the zero-rate viscosity is
        // too stiff) the time step is lowered (the run's dt and ceilings are recorded;
        // measured: without this a 70-sphere mould diverged in the ramp).
        let v = crate::mould::impact_speed(&geom);
        if let Some(dt) = cfg.levers.gyration_contact_step(&sim, v) {
            if ctl.verbose {
                eprintln!(
                    "  {} gyration time step {dt:.3e} s (coarse.levers.gyration_dt_safety; filling: {:.3e} s)",
                    binder.name, sim.dt
                );
            }
            sim.set_dt(dt);
        }
        if cfg
            .levers
            .lubrication_max_shear_rate_1_s
            .follows_contact_step()
        {
            let ceiling = dem::engine::timestep::shear_rate_ceiling_for_step(&sim, v, sim.dt);
            if let Some(law) = sim.lubrication.as_mut() {
                law.max_shear_rate_1_s = ceiling;
            }
            if ctl.verbose {
                eprintln!(
                    "  {} lubrication shear-rate ceiling on the settled specimen: {} (filling: {})",
                    binder.name,
                    show_ceiling(ceiling),
                    show_ceiling(pr.fill_shear_rate_ceiling_1_s)
                );
            }
        }
        let settled_limit = dem::engine::timestep::lubrication_step(&sim, v);
        if settled_limit < sim.dt {
            if ctl.verbose {
                eprintln!(
                    "  {} time step lowered from {:.3e} s to {settled_limit:.3e} s (lubrication limit of the settled specimen)",
                    binder.name, sim.dt
                );
            }
            sim.set_dt(settled_limit);
        }
        snapshot(&sim, 0, &mut pr.series)?;
        save(ctl, &sim, &mut pr, filling_reused, wall(&start))?;
    }
    let z_top = pr.z_top.expect("set after filling");
    let area = std::f64::consts::PI * geom.radius_m.powi(2);
    let rate = regime.gyration_rate_rad_s;
    let period = 2.0 * std::f64::consts::PI / rate;
    let steps_per_gyration = (period / sim.dt).round().max(1.0) as u64;
    let tilt = cfg.gyration_angle_rad();
    // 3. The bottom plate loaded, ramped to the pressure; then the gyration starts.
    if !pr.ramped {
        let force = cfg.pressure_pa * area;
        let ramp_steps = (cfg.ramp_gyrations * steps_per_gyration as f64).ceil() as u64;
        for k in 0..ramp_steps {
            let f = force * ((k + 1) as f64 / ramp_steps as f64);
            sim.walls[BOTTOM].body.load = Some(Load {
                force_n: [0.0, 0.0, f],
                mass_kg: mass,
            });
            sim.step()?;
        }
        let t0 = sim.time;
        set_gyration(&mut sim, tilt, rate, t0);
        pr.ramped = true;
        save(ctl, &sim, &mut pr, filling_reused, wall(&start))?;
    }
    // 4. Gyrations.
    let first = pr.rows.len() as u32 + 1;
    for (this_run, g) in (first..=cfg.gyrations).enumerate() {
        if ctl
            .stop_after_gyrations
            .is_some_and(|k| this_run as u32 >= k)
        {
            return Ok(BinderRun::Stopped);
        }
        let mut pressure = 0.0;
        let mut probes = crate::probe::GyrationProbes::default();
        let probe_every = (steps_per_gyration / PROBES_PER_GYRATION).max(1);
        for k in 1..=steps_per_gyration {
            sim.step()?;
            pressure += -sim.walls[BOTTOM].body.force.z / area;
            if k % probe_every == 0 {
                probes.sample(&sim);
            }
        }
        let pressure = pressure / steps_per_gyration as f64;
        let height = z_top - sim.walls[BOTTOM].body.displacement.z;
        // Horizontal section of the tilted mould: an ellipse of area pi R^2 / cos(tilt).
        let volume = area / tilt.cos() * height;
        let phi = coarse_volume / volume;
        let (ov, z) = crate::probe::overlaps(&sim);
        let shear = probes.shear_rate_1_s();
        let ceiling = probes.ceiling_effect();
        let coating = probes.coating_regime();
        let row = GyrationRow {
            gyration: g,
            time_s: sim.time,
            height_m: height,
            phi_coarse: phi,
            plate_pressure_pa: pressure,
            mean_overlap_fraction: ov,
            contacts_per_particle: z,
            shear_rate_1_s: shear,
            inertial_number: crate::probe::inertial_number(shear, d_mean, density, pressure),
            lubrication_to_contact_force: probes.lubrication_to_contact(),
            shear_rate_ceiling_pair_fraction: ceiling.map(|e| e.0),
            shear_rate_ceiling_force_change: ceiling.map(|e| e.1),
            binder_share_median: coating.map(|c| c.0),
            coating_stokes_number_median: coating.map(|c| c.1),
            wall_s: wall(&start),
        };
        let every = cfg.snapshot_every_gyrations;
        if every > 0 && (g % every == 0 || g == cfg.gyrations) {
            snapshot(&sim, g, &mut pr.series)?;
        }
        pr.rows.push(row);
        save(ctl, &sim, &mut pr, filling_reused, wall(&start))?;
        // After the checkpoint, so that what `progress` records never runs ahead of it.
        progress(&pr.rows)?;
    }
    Ok(BinderRun::Done(Box::new(Outcome {
        rows: pr.rows,
        scene,
        particles: n,
        coarse_volume_m3: coarse_volume,
        fill_time_s: pr.fill_time_s,
        fill_dt_s: pr.fill_dt_s,
        dt_s: sim.dt,
        steps: sim.step,
        fill_shear_rate_ceiling_1_s: pr.fill_shear_rate_ceiling_1_s,
        shear_rate_ceiling_1_s: sim.lubrication.and_then(|l| l.max_shear_rate_1_s),
        filling_key_sha256: fill_key,
        filling_reused,
    })))
}

fn show_ceiling(c: Option<f64>) -> String {
    c.map_or_else(|| "none needed".into(), |c| format!("{c:.3e} 1/s"))
}

#[cfg(test)]
pub(crate) mod tests_support {
    use dem::engine::simulation::Simulation;

    /// Two spheres: enough of a simulation for the file formats' tests.
    pub(crate) fn two_spheres() -> Simulation {
        let text = "schema_version = 1\n[time]\nduration_s = 1.0e-5\ndt_s = 1.0e-8\n[domain]\n\
                    lo_m = [-0.01, -0.01, -0.01]\nhi_m = [0.01, 0.01, 0.01]\n[[material]]\n\
                    name = \"granite\"\n[[particle]]\npos_m = [-0.002, 0.0, 0.0]\nradius_m = 0.001\n\
                    [[particle]]\npos_m = [0.002, 0.0, 0.0]\nradius_m = 0.001\n";
        dem::io::scene::Scene::from_toml(text, "t")
            .unwrap()
            .build()
            .unwrap()
            .0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sim() -> Simulation {
        tests_support::two_spheres()
    }

    #[derive(Serialize)]
    struct WrittenAtStop28 {
        input_sha256: String,
        sim: Simulation,
        progress: Progress,
    }

    #[test]
    fn a_checkpoint_of_stop_28_still_resumes_and_the_new_one_keeps_the_filling_source() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("checkpoint.bin");
        let progress = Progress {
            z_top: Some(0.1),
            ramped: true,
            wall_s: 12.5,
            ..Progress::default()
        };
        let old = WrittenAtStop28 {
            input_sha256: "abc".into(),
            sim: sim(),
            progress: progress.clone(),
        };
        std::fs::write(&path, postcard::to_stdvec(&old).unwrap()).unwrap();
        let c = read_checkpoint(&path).expect("a checkpoint without filling_reused reads");
        assert_eq!(c.input_sha256, "abc");
        assert_eq!(c.progress.z_top, Some(0.1));
        assert_eq!(c.progress.wall_s, 12.5);
        assert!(!c.filling_reused);
        assert_eq!(c.sim.particles.len(), 2);

        let ctl = RunControl {
            checkpoint: Some(path.clone()),
            input_sha256: "def".into(),
            ..RunControl::default()
        };
        let mut pr = progress;
        save(&ctl, &sim(), &mut pr, true, 20.0).unwrap();
        let c = read_checkpoint(&path).unwrap();
        assert_eq!((c.input_sha256.as_str(), c.filling_reused), ("def", true));
        assert_eq!(c.progress.wall_s, 20.0);
        std::fs::write(&path, b"not a checkpoint").unwrap();
        assert!(read_checkpoint(&path).is_none());
    }
}
