//! The sweep: resolve the points, skip those already done with the same inputs, run the
//! rest, and write every finished point atomically.
//!
//! Layout of DIR: `points/ID/{row.json, timeseries.csv, profiles.csv, scene.toml}` per
//! point, `sweep.csv` (one row per point of the config, assembled from the row.json files)
//! and `provenance.json`. A point's `row.json` is its completion record: it is written last,
//! atomically, and carries the SHA-256 of the point's inputs. So a killed sweep loses no
//! finished point, a rerun skips unchanged points, and job-array tasks (`--point ID`) can
//! share one folder.
use crate::config::{load, FineConfig, ResolvedPoint};
use crate::run::{run_point, PointControl, PointEvent, PointOutcome, PointRun, SweepRow};
use crate::slip_control::{steers_adaptively, ADAPTIVE_CONTROL_VERSION};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use stage::{atomic_write, sha256_bytes};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub struct SweepOptions {
    pub out: PathBuf,
    pub preset: Option<String>,
    pub point: Option<String>,
    pub quiet: bool,
    /// Checkpoint points every this many steps (default: every 300 s of wall time).
    pub checkpoint_every_steps: Option<u64>,
    /// Stop after this many steps of a point, as if killed (restart tests).
    pub stop_after_steps: Option<u64>,
    /// Run nothing: assemble sweep.csv from the points finished with their inputs so far
    /// (to look at a sweep while a cluster array, or another machine, still runs the rest).
    pub assemble_only: bool,
}

impl SweepOptions {
    /// The whole sweep into `out`, no progress output, default checkpoints (tests, scripts).
    pub fn quiet(out: impl Into<PathBuf>) -> Self {
        SweepOptions {
            out: out.into(),
            preset: None,
            point: None,
            quiet: true,
            checkpoint_every_steps: None,
            stop_after_steps: None,
            assemble_only: false,
        }
    }
}

pub const CODE_VERSION: &str = concat!("shear-cell ", env!("CARGO_PKG_VERSION"));

/// Version of what a point computes (cell, driver, measurement). It is part of every
/// point's input hash, so bumping it reruns finished points: bump it with any change that
/// changes a point's numbers. (A digest of the source would rerun hour-long sweeps on a
/// comment edit.) 1: random wall layers. 2: the same with holes filled (leak-proof), the
/// momentum-balance rule in the adaptive transient (on by default) and in the steady flag.
pub const MODEL_VERSION: u32 = 2;

/// SHA-256 of everything that determines a point's result.
pub fn input_hash(cfg: &FineConfig, p: &ResolvedPoint) -> String {
    let mut v = hashed_inputs(cfg, p);
    // The adaptive stage's version only where it steers, so that a change of its rules
    // reruns those points alone.
    if steers_adaptively(cfg, p) {
        v["adaptive_control"] = ADAPTIVE_CONTROL_VERSION.into();
    }
    sha256_bytes(v.to_string().as_bytes())
}

/// The inputs every point's hash covers: versions, the cell (without the sweep's points and
/// name) and the point.
fn hashed_inputs(cfg: &FineConfig, p: &ResolvedPoint) -> serde_json::Value {
    let mut c = cfg.clone();
    c.point.clear();
    c.target.clear();
    c.name.clear();
    serde_json::json!({ "code": CODE_VERSION, "model": MODEL_VERSION, "engine": dem::CODE_VERSION, "cell": c, "point": p })
}

fn csv_bytes<F: FnOnce(&mut csv::Writer<Vec<u8>>) -> Result<()>>(f: F) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    f(&mut w)?;
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

fn write_point(dir: &Path, o: &PointOutcome) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    atomic_write(&dir.join("scene.toml"), o.scene.as_bytes())?;
    let ts = csv_bytes(|w| {
        w.write_record([
            "strain",
            "time_s",
            "tau_pa",
            "sigma_pa",
            "mu_eff",
            "phi",
            "shear_rate_1_s",
            "gap_m",
            "tau_bulk_pa",
            "sigma_bulk_pa",
            "tau_wall_diff_pa",
            "sigma_wall_diff_pa",
        ])?;
        for s in &o.samples {
            w.write_record(
                [
                    s.strain,
                    s.time_s,
                    s.tau_pa,
                    s.sigma_pa,
                    s.tau_pa / s.sigma_pa,
                    s.phi,
                    s.shear_rate_1_s,
                    s.gap_m,
                    s.tau_bulk_pa,
                    s.sigma_bulk_pa,
                    s.tau_wall_diff_pa,
                    s.sigma_wall_diff_pa,
                ]
                .map(|v| v.to_string()),
            )?;
        }
        Ok(())
    })?;
    atomic_write(&dir.join("timeseries.csv"), &ts)?;
    let pr = &o.profile;
    let prof = csv_bytes(|w| {
        w.write_record(["z_m", "vx_m_s", "phi"])?;
        for b in 0..pr.count.len() {
            let z = pr.z0 + (b as f64 + 0.5) * pr.bin;
            let vx = if pr.count[b] > 0.0 {
                pr.vx_sum[b] / pr.count[b]
            } else {
                f64::NAN
            };
            let phi = pr.solid[b] / (pr.samples.max(1) as f64 * pr.bin * pr.cell_area);
            w.write_record([z, vx, phi].map(|v| v.to_string()))?;
        }
        Ok(())
    })?;
    atomic_write(&dir.join("profiles.csv"), &prof)?;
    atomic_write(
        &dir.join("row.json"),
        serde_json::to_string_pretty(&o.row)?.as_bytes(),
    )?;
    Ok(())
}

fn read_row(dir: &Path) -> Option<SweepRow> {
    let text = std::fs::read_to_string(dir.join("row.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Run (or resume) the sweep of `config_path`; returns the rows of sweep.csv.
pub fn run_sweep(config_path: &Path, opts: &SweepOptions) -> Result<Vec<SweepRow>> {
    let text = std::fs::read_to_string(config_path)
        .with_context(|| format!("reading the config {}", config_path.display()))?;
    let cfg = load(&text, opts.preset.as_deref())
        .with_context(|| format!("config {}", config_path.display()))?;
    let mut points = cfg.resolve()?;
    crate::cell::geometry(&cfg)?;
    if let Some(id) = &opts.point {
        if opts.assemble_only {
            bail!("--assemble-only gathers the whole sweep: it takes no --point (got {id})");
        }
        points.retain(|p| &p.point_id == id);
        if points.is_empty() {
            bail!("--point {id}: no such point in the sweep (see `shear-cell plan`)");
        }
    }
    let out = &opts.out;
    std::fs::create_dir_all(out.join("points"))
        .with_context(|| format!("creating {}", out.display()))?;
    let sweep_start = Instant::now();
    let mut todo: Vec<&ResolvedPoint> = points
        .iter()
        .filter(|p| {
            read_row(&out.join("points").join(&p.point_id)).map(|r| r.input_sha256)
                != Some(input_hash(&cfg, p))
        })
        .collect();
    if !opts.quiet {
        eprintln!(
            "shear-cell: {} point(s), {} already done with the same inputs, {} {}",
            points.len(),
            points.len() - todo.len(),
            todo.len(),
            if opts.assemble_only {
                "unfinished (not run: --assemble-only)"
            } else {
                "to run"
            }
        );
    }
    if opts.assemble_only {
        todo.clear();
    }
    // Progress: bars on a terminal (sweep and point, with ETA), a line every 10 s in logs.
    let reporter = stage::progress::Reporter::new(opts.quiet);
    let mut sweep_bar = reporter.bar("shear-cell: sweep, points", todo.len() as u64);
    for (k, p) in todo.iter().enumerate() {
        let hash = input_hash(&cfg, p);
        let id = p.point_id.clone();
        // The strain in thousandths of the planned one; the plan grows when the transient
        // is extended, so the count can stand still or fall. The bar's rate starts at the
        // first event (run_point sends one as shearing starts), so neither compression nor
        // loading a checkpoint counts.
        let mut point_bar = reporter.bar(
            format!(
                "shear-cell: point {id} ({}/{}), strain in 1/1000",
                k + 1,
                todo.len()
            ),
            1000,
        );
        let mut progress = |e: PointEvent| match e {
            PointEvent::Progress(f) => point_bar.set((1000.0 * f) as u64, || {
                format!("sweep elapsed {:.0} s", sweep_start.elapsed().as_secs_f64())
            }),
            PointEvent::Note(n) => reporter.note(format!("shear-cell: point {id}: {n}")),
        };
        let dir = out.join("points").join(&p.point_id);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let ctl = PointControl {
            checkpoint: Some(dir.join("checkpoint.bin")),
            checkpoint_every_steps: opts.checkpoint_every_steps,
            checkpoint_every_s: 300.0,
            stop_after_steps: opts.stop_after_steps,
        };
        let outcome = match run_point(&cfg, p, &hash, &ctl, &mut progress)? {
            PointRun::Done(o) => o,
            PointRun::Stopped => return Ok(Vec::new()),
        };
        write_point(&dir, &outcome)?;
        let _ = std::fs::remove_file(dir.join("checkpoint.bin"));
        point_bar.finish();
        sweep_bar.inc(String::new);
        let r = &outcome.row;
        reporter.note(format!(
            "shear-cell: point {} done in {:.1} s: I {:.3e}, J {:.3e}, mu_eff {:.4} +- {:.4}, phi {:.4} +- {:.4}{}",
            r.point_id,
            r.wall_s,
            r.inertial_number,
            r.viscous_number,
            r.mu_eff,
            r.mu_eff_stderr,
            r.phi,
            r.phi_stderr,
            if r.steady { "" } else { "  (NOT steady)" }
        ));
    }
    sweep_bar.finish();
    // A single point (a cluster task) writes only its own folder: tasks running at once
    // must not race on sweep.csv; the run without --point assembles it.
    if opts.point.is_some() {
        return Ok(points
            .iter()
            .filter_map(|p| read_row(&out.join("points").join(&p.point_id)))
            .collect());
    }
    // Assemble sweep.csv from every point of the config that has finished with its inputs.
    let all = cfg.resolve()?;
    let rows: Vec<SweepRow> = all
        .iter()
        .filter_map(|p| {
            read_row(&out.join("points").join(&p.point_id))
                .filter(|r| r.input_sha256 == input_hash(&cfg, p))
        })
        .collect();
    let bytes = csv_bytes(|w| {
        for r in &rows {
            w.serialize(r)?;
        }
        Ok(())
    })?;
    // Unchanged rows: nothing is rewritten (the provenance stays that of the run that
    // wrote this sweep.csv; downstream stages key on its bytes).
    if std::fs::read(out.join("sweep.csv")).ok().as_deref() == Some(bytes.as_slice())
        && out.join("provenance.json").exists()
    {
        return Ok(rows);
    }
    atomic_write(&out.join("sweep.csv"), &bytes)?;
    let prov = SweepProvenance {
        origin: stage::provenance::Origin::now(CODE_VERSION),
        engine_version: dem::CODE_VERSION.to_string(),
        model_version: MODEL_VERSION,
        adaptive_control_version: cfg
            .rate_control_adaptive
            .then_some(ADAPTIVE_CONTROL_VERSION),
        config_file: config_path.display().to_string(),
        config_sha256: sha256_bytes(text.as_bytes()),
        preset: opts.preset.clone(),
        seed: cfg.seed,
        levers: SweepLevers {
            reduce_stiffness: cfg.reduce_stiffness,
            stiffness_floor: cfg.stiffness_floor,
            max_overlap_fraction: cfg.max_overlap_fraction,
            particle_count: cfg.particle_count,
            transient_strain: cfg.transient_strain,
            measure_strain: cfg.measure_strain,
            max_transient_strain: cfg.max_transient_strain,
            note: "per-point youngs_modulus_pa and stiffness_number are in sweep.csv".to_string(),
        },
        points_in_config: all.len(),
        points_finished: rows.len(),
        sweep_csv_sha256: sha256_bytes(&bytes),
    };
    stage::provenance::write(&out.join("provenance.json"), &prov)?;
    Ok(rows)
}

/// The sweep's levers as recorded (per-point moduli are in sweep.csv).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepLevers {
    pub reduce_stiffness: bool,
    pub stiffness_floor: f64,
    pub max_overlap_fraction: f64,
    pub particle_count: usize,
    pub transient_strain: f64,
    pub measure_strain: f64,
    pub max_transient_strain: f64,
    pub note: String,
}

/// `OUT/provenance.json` of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepProvenance {
    #[serde(flatten)]
    pub origin: stage::provenance::Origin,
    pub engine_version: String,
    pub model_version: u32,
    pub adaptive_control_version: Option<u32>,
    pub config_file: String,
    pub config_sha256: String,
    pub preset: Option<String>,
    pub seed: u64,
    pub levers: SweepLevers,
    pub points_in_config: usize,
    pub points_finished: usize,
    pub sweep_csv_sha256: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    const CELL: &str = "[fine]\nparticle_count = 300\n\n[[fine.target]]\nid = \"p\"\n\
                        inertial_number = 0.01\nviscous_number = 0.01\n";

    fn hash_of(text: &str) -> String {
        let cfg = crate::config::load(text, None).unwrap();
        let p = cfg.resolve().unwrap();
        input_hash(&cfg, &p[0])
    }

    /// rate_control_adaptive = false is the behaviour of every run before the key existed,
    /// so it must leave the hash alone (those points stay finished); true must change it.
    #[test]
    fn the_adaptive_rate_control_key_enters_the_hash_only_when_on() {
        let absent = hash_of(CELL);
        let off = hash_of(&CELL.replace("[fine]\n", "[fine]\nrate_control_adaptive = false\n"));
        let on = hash_of(&CELL.replace("[fine]\n", "[fine]\nrate_control_adaptive = true\n"));
        assert_eq!(absent, off);
        assert_ne!(absent, on);
    }

    /// The adaptive stage's version is hashed into adaptive points only: any other point
    /// keeps the hash it had before the key existed (its finished rows stay finished when
    /// the stage's rules change).
    #[test]
    fn the_adaptive_control_version_enters_adaptive_points_hashes_only() {
        let without_version = |text: &str| {
            let cfg = crate::config::load(text, None).unwrap();
            let p = cfg.resolve().unwrap();
            sha256_bytes(hashed_inputs(&cfg, &p[0]).to_string().as_bytes())
        };
        let on = CELL.replace("[fine]\n", "[fine]\nrate_control_adaptive = true\n");
        assert_eq!(hash_of(CELL), without_version(CELL));
        assert_ne!(hash_of(&on), without_version(&on));
        // A physical point is not steered, adaptive config or not.
        let physical = "[fine]\nrate_control_adaptive = true\nparticle_count = 300\n\n\
                        [[fine.point]]\nid = \"q\"\neta_fl_pa_s = 0.1\nsigma_pa = 100.0\n\
                        v_wall_m_s = 0.01\n";
        assert_eq!(hash_of(physical), without_version(physical));
    }
}
