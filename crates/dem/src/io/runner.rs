//! `dem run`: drive a scene to completion with outputs, checkpoints, progress and resume.
//!
//! Policy for an existing output folder:
//! - holds `checkpoint.bin` of the same scene (SHA-256 of the file) -> resume from it;
//! - holds a finished run (`provenance.json`) of the same scene -> report and do nothing;
//! - holds anything of another scene -> refuse (choose another folder or pass --force).
//!
//! A scene that fails validation creates nothing.
use crate::engine::simulation::Simulation;
use crate::engine::timestep::TimeStepLimits;
use crate::error::{DemError, Result};
use crate::io::checkpoint::{Checkpoint, StreamState};
use crate::io::output::{
    energy_row, particle_rows, wall_rows, write_pvd, write_vtu, CsvStream, ENERGY_HEADER,
    PARTICLE_HEADER, WALL_HEADER,
};
use crate::io::scene::{BuiltInfo, Scene};
use crate::io::scene::{FluidSpec, InputHashes};
use crate::physics::material::{DampingModel, Material};
use serde::{Deserialize, Serialize};
use stage::{sha256_bytes, sha256_file};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub steps: u64,
    pub dt_s: f64,
    pub resumed_from_step: Option<u64>,
    pub already_complete: bool,
    pub wall_s: f64,
    pub state_checksum: String,
}

pub struct RunOptions {
    pub force: bool,
    /// Stop (as if killed) after this many steps of this invocation: for restart tests.
    pub stop_after_steps: Option<u64>,
}

struct Streams {
    particles: Option<CsvStream>,
    energy: CsvStream,
    walls: CsvStream,
    vtk: Vec<(f64, String)>,
}

impl Streams {
    fn state(&mut self) -> Result<StreamState> {
        Ok(StreamState {
            particles_len: match &mut self.particles {
                Some(p) => Some(p.flush_len()?),
                None => None,
            },
            energy_len: self.energy.flush_len()?,
            walls_len: self.walls.flush_len()?,
            vtk: self.vtk.clone(),
        })
    }
}

pub fn run_scene(scene_path: &Path, out: &Path, opts: &RunOptions) -> Result<RunSummary> {
    let (scene, bytes) = Scene::load(scene_path)?;
    let scene_sha = sha256_bytes(&bytes);
    // Validate and build before touching the output folder.
    let (fresh, info) = scene.build()?;
    let ckpt_path = out.join("checkpoint.bin");
    let prov_path = out.join("provenance.json");
    let mut resumed_from = None;
    let (mut sim, resume_streams) = if out.exists() && !opts.force {
        if prov_path.exists() {
            // Any schema's file names its scene's hash under this key.
            #[derive(serde::Deserialize)]
            struct Recorded {
                scene_sha256: Option<String>,
            }
            let text =
                std::fs::read_to_string(&prov_path).map_err(|e| DemError::io(&prov_path, e))?;
            let recorded = serde_json::from_str::<Recorded>(&text)
                .ok()
                .and_then(|r| r.scene_sha256);
            if recorded.as_deref() == Some(scene_sha.as_str()) {
                return Ok(RunSummary {
                    steps: info.steps,
                    dt_s: info.dt_s,
                    resumed_from_step: None,
                    already_complete: true,
                    wall_s: 0.0,
                    state_checksum: String::new(),
                });
            }
            return Err(DemError::invalid(
                "--out",
                format!(
                    "{} holds a finished run of another scene; use another folder or --force",
                    out.display()
                ),
            ));
        }
        if ckpt_path.exists() {
            let c = Checkpoint::load(&ckpt_path)?;
            if c.scene_sha256 != scene_sha {
                return Err(DemError::invalid(
                    "--out",
                    format!(
                        "{} holds a checkpoint of another scene; use another folder or --force",
                        out.display()
                    ),
                ));
            }
            resumed_from = Some(c.sim.step);
            (c.sim, Some(c.streams))
        } else {
            (fresh, None)
        }
    } else {
        (fresh, None)
    };
    std::fs::create_dir_all(out).map_err(|e| DemError::io(out, e))?;
    if opts.force {
        for f in [&prov_path, &ckpt_path] {
            if f.exists() {
                std::fs::remove_file(f).map_err(|e| DemError::io(f, e))?;
            }
        }
    }
    if scene.output.vtk {
        std::fs::create_dir_all(out.join("vtk")).map_err(|e| DemError::io(out.join("vtk"), e))?;
    }
    let o = &scene.output;
    let rs = resume_streams.as_ref();
    let mut streams = Streams {
        particles: if o.particles_csv {
            Some(CsvStream::open(
                &out.join("particles.csv"),
                &PARTICLE_HEADER,
                rs.and_then(|s| s.particles_len),
            )?)
        } else {
            None
        },
        energy: CsvStream::open(
            &out.join("energy.csv"),
            &ENERGY_HEADER,
            rs.map(|s| s.energy_len),
        )?,
        walls: CsvStream::open(
            &out.join("walls.csv"),
            &WALL_HEADER,
            rs.map(|s| s.walls_len),
        )?,
        vtk: rs.map(|s| s.vtk.clone()).unwrap_or_default(),
    };
    if resumed_from.is_none() {
        write_outputs(&mut streams, &sim, out, o.vtk)?;
    }
    let start = Instant::now();
    let total = info.steps;
    let progress = stage::progress::Reporter::new(!o.progress);
    let mut bar = progress.bar("dem run: step", total);
    let mut steps_this_run = 0u64;
    while sim.step < total {
        if let Err(e) = sim.step() {
            // Keep the failing state for diagnosis, separate from the resumable checkpoint.
            let st = streams.state()?;
            Checkpoint::new(&sim, &scene_sha, st).save(&out.join("failure_state.bin"))?;
            return Err(e);
        }
        steps_this_run += 1;
        if sim.step % o.interval_steps == 0 || sim.step == total {
            write_outputs(&mut streams, &sim, out, o.vtk)?;
        }
        if sim.step % o.checkpoint_interval_steps == 0 && sim.step < total {
            let st = streams.state()?;
            Checkpoint::new(&sim, &scene_sha, st).save(&ckpt_path)?;
        }
        bar.set(sim.step, || {
            let rate = steps_this_run as f64 / start.elapsed().as_secs_f64();
            format!("t = {:.4e} s, {rate:.0} steps/s", sim.time)
        });
        if opts.stop_after_steps == Some(steps_this_run) && sim.step < total {
            // Simulated kill: leave the folder exactly as a crash after this step would.
            return Ok(RunSummary {
                steps: sim.step,
                dt_s: info.dt_s,
                resumed_from_step: resumed_from,
                already_complete: false,
                wall_s: start.elapsed().as_secs_f64(),
                state_checksum: sim.state_checksum(),
            });
        }
    }
    bar.finish();
    let wall_s = start.elapsed().as_secs_f64();
    let st = streams.state()?;
    Checkpoint::new(&sim, &scene_sha, st).save(&ckpt_path)?;
    let mut files: Vec<PathBuf> = Vec::new();
    if let Some(p) = streams.particles.take() {
        files.push(p.finish()?);
    }
    files.push(streams.energy.finish()?);
    files.push(streams.walls.finish()?);
    if o.vtk {
        write_pvd(&out.join("particles.pvd"), &streams.vtk)?;
        files.push(out.join("particles.pvd"));
    }
    write_provenance(
        &prov_path, scene_path, &scene_sha, &scene, &info, &sim, &files,
    )?;
    Ok(RunSummary {
        steps: sim.step,
        dt_s: info.dt_s,
        resumed_from_step: resumed_from,
        already_complete: false,
        wall_s,
        state_checksum: sim.state_checksum(),
    })
}

fn write_outputs(s: &mut Streams, sim: &Simulation, out: &Path, vtk: bool) -> Result<()> {
    if let Some(p) = &mut s.particles {
        particle_rows(p, sim)?;
    }
    let e = sim.energy();
    energy_row(&mut s.energy, sim, &e)?;
    wall_rows(&mut s.walls, sim)?;
    if vtk {
        let name = format!("vtk/particles_{:010}.vtu", sim.step);
        write_vtu(&out.join(&name), sim)?;
        s.vtk.push((sim.time, name));
    }
    Ok(())
}

fn write_provenance(
    path: &Path,
    scene_path: &Path,
    scene_sha: &str,
    scene: &Scene,
    info: &BuiltInfo,
    sim: &Simulation,
    files: &[PathBuf],
) -> Result<()> {
    let mut outputs_sha256 = BTreeMap::new();
    for f in files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        outputs_sha256.insert(name, sha256_file(f)?);
    }
    let prov = RunProvenance {
        origin: stage::provenance::Origin::now(crate::CODE_VERSION),
        scene_file: scene_path.display().to_string(),
        scene_sha256: scene_sha.to_string(),
        seed: scene.seed,
        dt_s: info.dt_s,
        steps: info.steps,
        stability_limits: info.limits,
        damping_model: scene.contact.damping,
        fluid: scene.fluid.clone(),
        inputs_sha256: info.inputs_sha256.clone(),
        materials: scene.material.clone(),
        scaling_levers: "none applied by the engine; the materials above are what was simulated"
            .to_string(),
        threads: rayon::current_num_threads(),
        state_checksum: sim.state_checksum(),
        outputs_sha256,
    };
    Ok(stage::provenance::write(path, &prov)?)
}

/// `OUT/provenance.json` of a finished `dem run`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunProvenance {
    #[serde(flatten)]
    pub origin: stage::provenance::Origin,
    pub scene_file: String,
    pub scene_sha256: String,
    pub seed: u64,
    pub dt_s: f64,
    pub steps: u64,
    pub stability_limits: TimeStepLimits,
    pub damping_model: DampingModel,
    pub fluid: Option<FluidSpec>,
    /// Input files the scene read (closure files), with their SHA-256.
    pub inputs_sha256: InputHashes,
    pub materials: Vec<Material>,
    pub scaling_levers: String,
    /// Threads of the run (the results are the same bits for any count).
    pub threads: usize,
    pub state_checksum: String,
    pub outputs_sha256: BTreeMap<String, String>,
}
