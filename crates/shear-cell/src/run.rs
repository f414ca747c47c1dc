//! One sweep point: build the cell, compress it to sigma, shear through the transient and
//! measurement windows, and reduce the samples to one row.
use crate::cell::scene_text;
use crate::config::{FineConfig, ResolvedPoint};
use crate::measure::{
    block_stats, bulk_phi, bulk_shear_rate, drifts, sample, wall_stresses, wall_surfaces,
    walls_balanced, window_drift, Profile, Sample,
};
use crate::slip_control::{
    adaptive_judgement, corrected_speed, settled, steers_adaptively, Judgement,
    ADAPTIVE_HORIZON_SAMPLES, ADAPTIVE_RATE_TOLERANCE, ADAPTIVE_SETTLE_STRAIN,
    CONTROL_SAMPLE_STRAIN, CONTROL_STRAIN,
};
use crate::transient::{transient_unfinished, Probe, PHI_PROBE_STRAIN, TRANSIENT_EXTENSION};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Largest inertial number of the compression: the top wall descends no faster than
/// I_c H sqrt(sigma/rho) / d, so the packing is compressed quasi-statically.
const COMPRESSION_INERTIAL_NUMBER: f64 = 0.01;
/// Steady flag: drift across the measurement window a steady point may carry (when the
/// t-test finds one): phi by 2e-3 (the scatter of phi between the ratios J/I^2 at one K),
/// mu_eff by 3 % (its typical block error).
pub const STEADY_PHI_DRIFT: f64 = 2e-3;
pub const STEADY_MU_DRIFT: f64 = 0.03;

/// One row of sweep.csv.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SweepRow {
    pub point_id: String,
    pub eta_fl_pa_s: f64,
    pub sigma_pa: f64,
    pub sigma_measured_pa: f64,
    pub v_wall_m_s: f64,
    pub shear_rate_1_s: f64,
    pub inertial_number: f64,
    pub viscous_number: f64,
    pub k_number: f64,
    pub mu_eff: f64,
    pub mu_eff_stderr: f64,
    /// Cross-check: <tau> / <sigma> of the bulk stress tensor over the same window.
    pub mu_eff_bulk: f64,
    pub tau_bulk_pa: f64,
    pub sigma_bulk_pa: f64,
    /// Fitted change of mu_eff and phi across the measurement window (block-mean slope).
    #[serde(default)]
    pub mu_eff_drift: f64,
    #[serde(default)]
    pub phi_drift: f64,
    /// Measurement windows run: a window that fails the steady tests is discarded as
    /// transient and a new one started, while the strain stays within max_transient_strain.
    #[serde(default)]
    pub measurement_windows: u32,
    /// Mean (top - bottom) / mean wall stress over the window: zero in a steady state.
    #[serde(default)]
    pub tau_wall_imbalance: f64,
    #[serde(default)]
    pub sigma_wall_imbalance: f64,
    pub phi: f64,
    pub phi_stderr: f64,
    pub strain: f64,
    /// Transient strain actually used (differs from the config's with max_transient_strain).
    #[serde(default)]
    pub transient_strain_used: Option<f64>,
    pub steady: bool,
    pub steps: u64,
    pub wall_s: f64,
    pub particles: usize,
    pub diameter_mean_m: f64,
    pub density_kg_m3: f64,
    pub youngs_modulus_pa: f64,
    pub stiffness_number: f64,
    pub a_coefficient: f64,
    pub target_inertial_number: Option<f64>,
    pub target_viscous_number: Option<f64>,
    pub input_sha256: String,
}

pub struct PointOutcome {
    pub row: SweepRow,
    pub samples: Vec<Sample>,
    pub profile: Profile,
    pub scene: String,
}

/// How a point's run is cut into resumable pieces.
#[derive(Debug, Clone, Default)]
pub struct PointControl {
    /// Checkpoint file of the point (None: no checkpoints).
    pub checkpoint: Option<std::path::PathBuf>,
    /// Checkpoint every this many steps (tests) ...
    pub checkpoint_every_steps: Option<u64>,
    /// ... or every this many seconds of wall time (default 300).
    pub checkpoint_every_s: f64,
    /// Stop (as if killed) after this many steps of this invocation.
    pub stop_after_steps: Option<u64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Phase {
    Compress { chunk: u64, last_z: f64 },
    Shear,
}

/// Everything the driver needs besides the simulation: saved with it in checkpoints.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Driver {
    phase: Phase,
    settled: bool,
    fluid: Option<dem::physics::lubrication::LubricationLaw>,
    v_wall: f64,
    strain: f64,
    /// End of the transient window (grows with the adaptive transient).
    transient_end: f64,
    /// Probes of the transient, for the adaptive end.
    probes: Vec<Probe>,
    next_phi_probe: f64,
    next_sample: f64,
    next_control: f64,
    next_control_sample: f64,
    control_rates: Vec<f64>,
    /// Strain of the last correction of the adaptive stage (`rate_control_adaptive`).
    last_adaptive_correction: f64,
    samples: Vec<Sample>,
    profile: Option<Profile>,
    /// Measurement windows started (the last one is the one reported).
    windows: u32,
    wall_s: f64,
}

#[derive(Serialize, Deserialize)]
struct PointCheckpoint {
    input_sha256: String,
    sim: dem::engine::simulation::Simulation,
    driver: Driver,
}

/// Reduction of one measurement window.
struct WindowStats {
    mu: f64,
    mu_se: f64,
    mu_drift: f64,
    phi: f64,
    phi_se: f64,
    phi_drift: f64,
    rate: f64,
    sigma: f64,
    tau_bulk: f64,
    sigma_bulk: f64,
    tau_imbalance: f64,
    sigma_imbalance: f64,
    /// No drift of mu_eff or phi that matters, and momentum balance (the walls agree).
    steady: bool,
}

/// mu_eff = <tau> / <sigma> per block (block error over the block ratios), phi, the profile
/// shear rate, the bulk-tensor cross-check and the steadiness tests of one window.
fn window_stats(samples: &[Sample], blocks: usize) -> WindowStats {
    let col = |f: fn(&Sample) -> f64| samples.iter().map(f).collect::<Vec<f64>>();
    let (_, _, tau_blocks) = block_stats(&col(|s| s.tau_pa), blocks);
    let (sigma, _, sigma_blocks) = block_stats(&col(|s| s.sigma_pa), blocks);
    let mu_blocks: Vec<f64> = tau_blocks
        .iter()
        .zip(&sigma_blocks)
        .map(|(t, s)| t / s)
        .collect();
    let (mu, mu_se, _) = block_stats(&mu_blocks, mu_blocks.len());
    let (phi, phi_se, phi_blocks) = block_stats(&col(|s| s.phi), blocks);
    let (rate, _, _) = block_stats(&col(|s| s.shear_rate_1_s), blocks);
    let mean =
        |f: fn(&Sample) -> f64| samples.iter().map(f).sum::<f64>() / samples.len().max(1) as f64;
    let tau = mean(|s| s.tau_pa);
    let (tau_diff, _, tau_diff_blocks) = block_stats(&col(|s| s.tau_wall_diff_pa), blocks);
    let (sigma_diff, _, sigma_diff_blocks) = block_stats(&col(|s| s.sigma_wall_diff_pa), blocks);
    let steady = !drifts(&mu_blocks, STEADY_MU_DRIFT * mu.abs())
        && !drifts(&phi_blocks, STEADY_PHI_DRIFT)
        && walls_balanced(&tau_diff_blocks, tau)
        && walls_balanced(&sigma_diff_blocks, sigma);
    WindowStats {
        mu,
        mu_se,
        mu_drift: window_drift(&mu_blocks),
        phi,
        phi_se,
        phi_drift: window_drift(&phi_blocks),
        rate,
        sigma,
        tau_bulk: mean(|s| s.tau_bulk_pa),
        sigma_bulk: mean(|s| s.sigma_bulk_pa),
        tau_imbalance: tau_diff / tau,
        sigma_imbalance: sigma_diff / sigma,
        steady,
    }
}

/// The adaptive stage of the slip control at the end of a transient window: judge the bulk
/// rates sampled since the packing settled, and correct the wall speed when they call for
/// it (slip_control::adaptive_judgement). Returns why the transient is held, if it is.
fn steer_adaptively(
    dr: &mut Driver,
    sim: &mut dem::engine::simulation::Simulation,
    target: f64,
    nominal: f64,
    report: &mut dyn FnMut(PointEvent),
) -> Option<String> {
    let since = dr.strain - dr.last_adaptive_correction;
    if !settled(since) {
        // The packing is still answering the last correction: its rates are not judged.
        dr.control_rates.clear();
        return Some(format!(
            "the wall speed was corrected {since:.2} strain ago (needs {ADAPTIVE_SETTLE_STRAIN})"
        ));
    }
    let judged = adaptive_judgement(dr.v_wall, nominal, target, &dr.control_rates);
    if let Judgement::Correct { v_wall, estimate } = judged {
        report(PointEvent::Note(format!(
            "strain {:.2}: bulk shear rate {}; v_wall {:.4e} -> {:.4e} m/s",
            dr.strain,
            estimate.relative_to(target),
            dr.v_wall,
            v_wall
        )));
        dr.v_wall = v_wall;
        sim.groups[1].body.velocity = dem::Vec3::new(v_wall, 0.0, 0.0);
        dr.last_adaptive_correction = dr.strain;
        dr.control_rates.clear();
        return Some("the wall speed was corrected 0.00 strain ago".into());
    }
    // Left alone: judged again a window later on more samples (at most the horizon's worth
    // are kept).
    let n = dr.control_rates.len();
    dr.control_rates
        .drain(..n.saturating_sub(ADAPTIVE_HORIZON_SAMPLES));
    match judged {
        Judgement::Uncertain(e) => Some(format!(
            "the bulk shear rate is {}: more than {:.0} % off but within its noise, judged \
             again on more samples",
            e.relative_to(target),
            100.0 * ADAPTIVE_RATE_TOLERANCE
        )),
        _ => None,
    }
}

/// Speed cap of the loaded wall during compression (see COMPRESSION_INERTIAL_NUMBER).
pub fn compression_speed(cfg: &FineConfig, sigma_pa: f64) -> f64 {
    COMPRESSION_INERTIAL_NUMBER * cfg.gap_m() * (sigma_pa / cfg.density_kg_m3).sqrt()
        / cfg.diameter_mean_m
}

/// What [`run_point`] reports as it goes.
pub enum PointEvent {
    /// Fraction of the shear strain done (the total grows with the adaptive transient).
    Progress(f64),
    /// A decision of the driver, for the log: the shear started, the transient was extended
    /// (and why), the wall speed was corrected, the measurement started or was restarted.
    Note(String),
}

/// Outcome of [`run_point`]: finished, or stopped on request (simulated kill).
pub enum PointRun {
    Done(Box<PointOutcome>),
    Stopped,
}

/// Run one point, resuming from its checkpoint when one of the same inputs exists.
/// `report` gets the fraction of the shear strain done now and then, and the driver's decisions.
pub fn run_point(
    cfg: &FineConfig,
    p: &ResolvedPoint,
    input_sha256: &str,
    ctl: &PointControl,
    report: &mut dyn FnMut(PointEvent),
) -> Result<PointRun> {
    let (scene, geom) = scene_text(cfg, p)?;
    let d = cfg.diameter_mean_m;
    let area = geom.area_m2;
    let resumed = ctl.checkpoint.as_ref().and_then(|path| {
        let bytes = std::fs::read(path).ok()?;
        let c: PointCheckpoint = postcard::from_bytes(&bytes).ok()?;
        (c.input_sha256 == input_sha256).then_some(c)
    });
    let (mut sim, mut dr) = match resumed {
        Some(c) => (c.sim, c.driver),
        None => {
            let sc = dem::io::scene::Scene::from_toml(&scene, &format!("point {}", p.point_id))?;
            let (mut sim, _info) = sc
                .build()
                .with_context(|| format!("building the cell of point {}", p.point_id))?;
            // Compression is dry: the viscous creep of a wet compression costs much and the
            // transient strain window re-equilibrates the packing anyway. The neighbour
            // list already covers the lubrication range, so switching the fluid is free.
            let fluid = sim.lubrication.take();
            let last_z = sim.groups[1].body.displacement.z;
            (
                sim,
                Driver {
                    phase: Phase::Compress { chunk: 0, last_z },
                    settled: false,
                    fluid,
                    v_wall: p.v_wall_m_s,
                    strain: 0.0,
                    transient_end: cfg.transient_strain,
                    probes: Vec::new(),
                    next_phi_probe: 0.0,
                    next_sample: cfg.transient_strain,
                    next_control: CONTROL_STRAIN,
                    next_control_sample: 0.2 * CONTROL_STRAIN,
                    control_rates: Vec::new(),
                    last_adaptive_correction: f64::NEG_INFINITY,
                    samples: Vec::new(),
                    profile: None,
                    windows: 1,
                    wall_s: 0.0,
                },
            )
        }
    };
    let start = Instant::now();
    let wall_s0 = dr.wall_s;
    let t_inertial = d * (cfg.density_kg_m3 / p.sigma_pa).sqrt();
    let chunk_steps = ((t_inertial / sim.dt).ceil() as u64).max(1);
    // The loaded top wall descends no faster than this during compression.
    let v_cap = compression_speed(cfg, p.sigma_pa);
    // Slip control for (I, J) targets (crate::slip_control): corrections every
    // CONTROL_STRAIN of the nominal transient, then frozen, or with `rate_control_adaptive`
    // gentle corrections through the adaptive transient. The row records the speed used and
    // the I actually measured.
    let target_rate = p
        .target_inertial_number
        .map(|i| i / (d * (cfg.density_kg_m3 / p.sigma_pa).sqrt()));
    // The target of the adaptive stage, when it is on.
    let steer = target_rate.filter(|_| steers_adaptively(cfg, p));
    let total = |dr: &Driver| dr.transient_end + cfg.measure_strain;
    let sample_every = 1.0 / cfg.samples_per_strain as f64;
    let mut steps_this_run = 0u64;
    let mut last_ckpt = Instant::now();
    let mut last_ckpt_step = 0u64;
    let mut last_report = dr.strain;
    // The first Progress event of this run is sent when shearing starts (or resumes), so the
    // sweep's ETA counts the rate from there, not from the compression or the checkpoint load.
    let mut shear_reported = false;
    loop {
        match dr.phase.clone() {
            // Compression, dry, speed-capped; done when the top wall has stopped (< 1e-3 d
            // per inertial time) after at least 5 inertial times, or after 2000 of them.
            Phase::Compress { chunk, last_z } => {
                for _ in 0..chunk_steps {
                    sim.step()?;
                    let b = &mut sim.groups[1].body;
                    b.axial_velocity = b.axial_velocity.clamp(-v_cap, v_cap);
                }
                steps_this_run += chunk_steps;
                let z = sim.groups[1].body.displacement.z;
                if chunk >= 5 && (z - last_z).abs() < 1e-3 * d {
                    dr.settled = true;
                }
                if dr.settled || chunk + 1 >= 2000 {
                    // Shear: the top wall moves at v_wall in x, still loaded in z; fluid on.
                    sim.lubrication = dr.fluid;
                    sim.groups[1].body.velocity = dem::Vec3::new(dr.v_wall, 0.0, 0.0);
                    let (z_lo, z_hi) = wall_surfaces(&sim);
                    // Start from the linear profile the steady state has: the shear front
                    // then need not diffuse in from the moving wall (measured: a 20 d cell
                    // is still localized near the top after a strain of 1.5 without this).
                    for k in 0..sim.particles.len() {
                        if sim.particles.group[k] == dem::geometry::particles::FREE {
                            let z = sim.particles.pos[k].z;
                            sim.particles.vel[k].x +=
                                dr.v_wall * ((z - z_lo) / (z_hi - z_lo)).clamp(0.0, 1.0);
                        }
                    }
                    dr.profile = Some(Profile::new(z_lo - d, z_hi + d, 0.5 * d, area));
                    dr.phase = Phase::Shear;
                    report(PointEvent::Note(format!(
                        "compressed in {} inertial times{}, gap {:.1} d; shearing at v_wall {:.4e} m/s",
                        chunk + 1,
                        if dr.settled { "" } else { " (not settled)" },
                        (z_hi - z_lo) / d,
                        dr.v_wall
                    )));
                } else {
                    dr.phase = Phase::Compress {
                        chunk: chunk + 1,
                        last_z: z,
                    };
                }
            }
            Phase::Shear => {
                if !shear_reported {
                    shear_reported = true;
                    report(PointEvent::Progress(dr.strain / total(&dr)));
                }
                if dr.strain >= total(&dr) {
                    // A window that is not steady was still transient: start a new one,
                    // as long as the new window starts within max_transient_strain.
                    let w = window_stats(&dr.samples, cfg.blocks);
                    let restart = cfg.max_transient_strain > cfg.transient_strain
                        && dr.strain <= cfg.max_transient_strain + 1e-12
                        && !w.steady;
                    if !restart {
                        break;
                    }
                    report(PointEvent::Note(format!(
                        "strain {:.2}: measurement window {} not steady (drift of mu_eff {:+.3}, \
                         of phi {:+.4}; walls apart by {:+.0} % in tau, {:+.0} % in sigma): \
                         a new window starts",
                        dr.strain,
                        dr.windows,
                        w.mu_drift,
                        w.phi_drift,
                        100.0 * w.tau_imbalance,
                        100.0 * w.sigma_imbalance
                    )));
                    dr.transient_end = dr.strain;
                    dr.next_sample = dr.strain;
                    dr.samples.clear();
                    // The new window starts at once (no transient rule on stale probes).
                    dr.probes.clear();
                    dr.next_phi_probe = dr.strain;
                    dr.profile = dr.profile.as_ref().map(Profile::cleared);
                    dr.windows += 1;
                }
                sim.step()?;
                steps_this_run += 1;
                let (z_lo, z_hi) = wall_surfaces(&sim);
                dr.strain += dr.v_wall * sim.dt / (z_hi - z_lo);
                if let Some(target) = target_rate {
                    // Sample the bulk rate ten times per control window, skipping its first 20 %.
                    if dr.strain < cfg.transient_strain && dr.strain >= dr.next_control_sample {
                        dr.control_rates.push(bulk_shear_rate(&sim, 2.0 * d, d));
                        dr.next_control_sample += CONTROL_SAMPLE_STRAIN;
                    }
                    if dr.strain >= dr.next_control && dr.strain < cfg.transient_strain {
                        let measured = dr.control_rates.iter().sum::<f64>()
                            / dr.control_rates.len().max(1) as f64;
                        if measured > 0.0 {
                            dr.v_wall = corrected_speed(dr.v_wall, p.v_wall_m_s, target, measured);
                            sim.groups[1].body.velocity = dem::Vec3::new(dr.v_wall, 0.0, 0.0);
                        }
                        dr.control_rates.clear();
                        dr.next_control += CONTROL_STRAIN;
                        dr.next_control_sample = dr.next_control - 0.8 * CONTROL_STRAIN;
                    }
                }
                let max_t = cfg.max_transient_strain;
                if max_t > cfg.transient_strain {
                    if dr.samples.is_empty() && dr.strain >= dr.next_phi_probe {
                        // phi and the wall forces only: the full sample (bulk stress over
                        // every pair) is not needed.
                        let (tt, tb, st, sb) = wall_stresses(&sim, area);
                        dr.probes.push(Probe {
                            strain: dr.strain,
                            phi: bulk_phi(&sim, area, 2.0 * d),
                            tau_pa: 0.5 * (tt + tb),
                            sigma_pa: 0.5 * (st + sb),
                            tau_wall_diff_pa: tt - tb,
                            sigma_wall_diff_pa: st - sb,
                        });
                        // Only the last unit of strain before the (growing) end is ever read.
                        let keep_from = dr.transient_end - 1.0;
                        dr.probes.retain(|p| p.strain > keep_from);
                        dr.next_phi_probe += PHI_PROBE_STRAIN;
                    }
                    // The adaptive stage of the slip control (rate_control_adaptive): the
                    // bulk rate sampled through each transient window, judged at its end.
                    if steer.is_some()
                        && dr.samples.is_empty()
                        && dr.strain >= cfg.transient_strain
                        && dr.strain >= dr.next_control_sample
                    {
                        dr.control_rates.push(bulk_shear_rate(&sim, 2.0 * d, d));
                        dr.next_control_sample = dr.strain + CONTROL_SAMPLE_STRAIN;
                    }
                    let at_transient_end = dr.samples.is_empty() && dr.strain >= dr.next_sample;
                    // Why the adaptive stage holds the transient, if it does.
                    let hold = match (steer, at_transient_end) {
                        (Some(target), true) => {
                            steer_adaptively(&mut dr, &mut sim, target, p.v_wall_m_s, report)
                        }
                        _ => None,
                    };
                    if at_transient_end {
                        let why =
                            hold.or_else(|| transient_unfinished(&dr.probes, dr.transient_end));
                        let extend = why.is_some()
                            && dr.transient_end + TRANSIENT_EXTENSION <= max_t + 1e-12;
                        if !extend {
                            // The measurement's own samples are not steered on; a window
                            // restart starts the judgement afresh.
                            dr.control_rates.clear();
                        }
                        let msg = match why {
                            Some(why) if extend => {
                                dr.transient_end += TRANSIENT_EXTENSION;
                                dr.next_sample = dr.transient_end;
                                format!("transient extended to {:.2}: {why}", dr.transient_end)
                            }
                            Some(why) => {
                                format!("transient at its limit {max_t}, measuring although {why}")
                            }
                            None => "transient over, measuring".to_string(),
                        };
                        report(PointEvent::Note(format!("strain {:.2}: {msg}", dr.strain)));
                    }
                }
                if dr.strain >= dr.next_sample {
                    dr.samples.push(sample(&sim, area, 2.0 * d, d, dr.strain));
                    if let Some(pr) = &mut dr.profile {
                        pr.add(&sim);
                    }
                    dr.next_sample += sample_every;
                }
                if dr.strain - last_report > 0.02 * total(&dr) {
                    last_report = dr.strain;
                    report(PointEvent::Progress(dr.strain / total(&dr)));
                }
            }
        }
        if let Some(path) = &ctl.checkpoint {
            let due = match ctl.checkpoint_every_steps {
                Some(n) => steps_this_run - last_ckpt_step >= n,
                None => last_ckpt.elapsed().as_secs_f64() >= ctl.checkpoint_every_s,
            };
            if due {
                dr.wall_s = wall_s0 + start.elapsed().as_secs_f64();
                let c = PointCheckpoint {
                    input_sha256: input_sha256.to_string(),
                    sim: sim.clone(),
                    driver: dr.clone(),
                };
                stage::atomic_write(path, &postcard::to_stdvec(&c)?)?;
                last_ckpt = Instant::now();
                last_ckpt_step = steps_this_run;
            }
        }
        if let Some(n) = ctl.stop_after_steps {
            if steps_this_run >= n {
                return Ok(PointRun::Stopped);
            }
        }
    }
    let Driver {
        settled,
        v_wall,
        strain,
        transient_end,
        samples,
        profile,
        windows,
        ..
    } = dr.clone();
    let profile = profile.expect("profile exists in the shear phase");

    let w = window_stats(&samples, cfg.blocks);
    let (mu, mu_se, phi, phi_se, rate, sigma_m) = (w.mu, w.mu_se, w.phi, w.phi_se, w.rate, w.sigma);
    let (tau_bulk, sigma_bulk) = (w.tau_bulk, w.sigma_bulk);
    let steady = settled && w.steady;
    let rate_abs = rate.abs().max(f64::MIN_POSITIVE);
    let i_num = rate_abs * d * (cfg.density_kg_m3 / sigma_m.max(f64::MIN_POSITIVE)).sqrt();
    let j_num = p.eta_fl_pa_s * rate_abs / sigma_m;
    let a = gsr::numbers::DEFAULT_A;
    let row = SweepRow {
        point_id: p.point_id.clone(),
        eta_fl_pa_s: p.eta_fl_pa_s,
        sigma_pa: p.sigma_pa,
        sigma_measured_pa: sigma_m,
        v_wall_m_s: v_wall,
        shear_rate_1_s: rate,
        inertial_number: i_num,
        viscous_number: j_num,
        k_number: gsr::numbers::k_number(j_num, i_num, a),
        mu_eff: mu,
        mu_eff_stderr: mu_se,
        mu_eff_bulk: tau_bulk / sigma_bulk,
        tau_bulk_pa: tau_bulk,
        sigma_bulk_pa: sigma_bulk,
        mu_eff_drift: w.mu_drift,
        phi_drift: w.phi_drift,
        tau_wall_imbalance: w.tau_imbalance,
        sigma_wall_imbalance: w.sigma_imbalance,
        measurement_windows: windows,
        phi,
        phi_stderr: phi_se,
        strain,
        transient_strain_used: Some(transient_end),
        steady,
        steps: sim.step,
        wall_s: wall_s0 + start.elapsed().as_secs_f64(),
        particles: cfg.particle_count,
        diameter_mean_m: d,
        density_kg_m3: cfg.density_kg_m3,
        youngs_modulus_pa: p.youngs_modulus_pa,
        stiffness_number: p.youngs_modulus_pa / p.sigma_pa,
        a_coefficient: a,
        target_inertial_number: p.target_inertial_number,
        target_viscous_number: p.target_viscous_number,
        input_sha256: input_sha256.to_string(),
    };
    Ok(PointRun::Done(Box::new(PointOutcome {
        row,
        samples,
        profile,
        scene,
    })))
}
