//! `compactor bench-scene` (issue 41): a binder's run, taken from its checkpoint during the
//! gyrations, as one self-contained `dem` scene. `dem run` on it continues the gyrations
//! from that state, and so can the engine of another commit: `scripts/bench_coated.py`
//! times two builds on the one scene, side by side (docs/performance.md).
//!
//! What the scene holds: the binder's gyration scene (`crate::mould::scene_text`: materials,
//! domain, coating, walls) with its packing replaced by the spheres as they are (positions,
//! velocities and spins, in id order), the walls where they are (each body's displacement
//! folded into its point and its motion's phase moved to the scene's t = 0), the plate's
//! load, the run's time step and the shear-rate ceiling it evaluates the coating at.
//! What it cannot hold: the contact histories (tangential springs) and the plate's axial
//! velocity, which start from zero; both builds start alike, so a timing is unaffected.
use crate::config::{Binder, CoarseConfig, Regime};
use crate::mix::MixSummary;
use crate::mould::{scene_text, MouldPhase};
use anyhow::{bail, Context, Result};
use dem::engine::simulation::Simulation;
use dem::geometry::walls::Shape;
use toml::{Table, Value};

fn floats(v: [f64; 3]) -> Value {
    Value::Array(v.iter().map(|&x| Value::Float(x)).collect())
}

fn table<const N: usize>(entries: [(&str, Value); N]) -> Value {
    Value::Table(
        entries
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
    )
}

/// The scene of `binder`'s gyrations continued from `sim` (a run's state past its ramp)
/// for `gyrations` gyrations (> 0, checked by [`export`]), as TOML text.
pub fn gyration_scene(
    cfg: &CoarseConfig,
    mix: &MixSummary,
    binder: &Binder,
    regime: &Regime,
    closure_path: &std::path::Path,
    sim: &Simulation,
    gyrations: f64,
) -> Result<String> {
    let (text, _) = scene_text(cfg, mix, binder, regime, closure_path, MouldPhase::Gyration)?;
    let mut doc: Table = text
        .parse()
        .context("parsing the binder's own gyration scene")?;
    let t = sim.time;
    // The spheres, in id order (the engine keeps them in its working order).
    let materials: Vec<String> = match doc.get("material") {
        Some(Value::Array(ms)) => ms
            .iter()
            .map(|m| {
                m.get("name")
                    .and_then(Value::as_str)
                    .unwrap_or("")
                    .to_string()
            })
            .collect(),
        _ => bail!("the gyration scene has no [[material]]"),
    };
    let p = &sim.particles;
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&k| p.id[k]);
    let mut spheres = Vec::with_capacity(p.len());
    for k in order {
        let Some(material) = materials.get(p.material[k] as usize) else {
            bail!(
                "sphere {} has material {}, not in the scene",
                p.id[k],
                p.material[k]
            );
        };
        spheres.push(table([
            ("pos_m", floats(p.pos[k].into())),
            ("radius_m", Value::Float(p.radius[k])),
            ("vel_m_s", floats(p.vel[k].into())),
            ("omega_rad_s", floats(p.omega[k].into())),
            ("material", Value::String(material.clone())),
        ]));
    }
    doc.remove("packing");
    doc.insert("particle".into(), Value::Array(spheres));
    // The walls where they are, moving as they move now.
    let Some(Value::Array(walls)) = doc.get_mut("wall") else {
        bail!("the gyration scene has no [[wall]]");
    };
    if walls.len() != sim.walls.len() {
        bail!(
            "the run has {} walls, its scene {}: the checkpoint is of another mould",
            sim.walls.len(),
            walls.len()
        );
    }
    for (w, spec) in sim.walls.iter().zip(walls.iter_mut()) {
        let Value::Table(spec) = spec else {
            bail!("a [[wall]] of the gyration scene is not a table");
        };
        let b = &w.body;
        if spec.get("name").and_then(Value::as_str) != Some(b.name.as_str()) {
            bail!("the run's wall {} is not the scene's", b.name);
        }
        let d = b.displacement;
        match w.shape {
            Shape::Plane { point, .. } => spec.insert("point_m".into(), floats((point + d).into())),
            Shape::Disc { center, .. } | Shape::Cylinder { center, .. } => {
                spec.insert("center_m".into(), floats((center + d).into()))
            }
        };
        spec.insert("velocity_m_s".into(), floats(b.velocity.into()));
        spec.remove("load");
        if let Some(l) = b.load {
            let load = table([
                ("force_n", floats(l.force_n)),
                ("mass_kg", Value::Float(l.mass_kg)),
            ]);
            spec.insert("load".into(), load);
        }
        // The precession's pivot moves with its body; the orbit's stays the precession's.
        spec.remove("precession");
        if let Some(q) = b.precession {
            let pivot = dem::Vec3::from(q.pivot_m) + d;
            let precession = table([
                ("tilt_rad", Value::Float(q.tilt_rad)),
                ("rate_rad_s", Value::Float(q.rate_rad_s)),
                ("phase_rad", Value::Float(q.phase_rad + q.rate_rad_s * t)),
                ("pivot_m", floats(pivot.into())),
            ]);
            spec.insert("precession".into(), precession);
        }
        spec.remove("orbit");
        if let Some(o) = b.orbit {
            let orbit = table([
                ("tilt_rad", Value::Float(o.tilt_rad)),
                ("rate_rad_s", Value::Float(o.rate_rad_s)),
                ("phase_rad", Value::Float(o.phase_rad + o.rate_rad_s * t)),
                ("pivot_m", floats(o.pivot_m)),
            ]);
            spec.insert("orbit".into(), orbit);
        }
    }
    // The run's time step and shear-rate ceiling; the lever of the coating's time stepping.
    let period = 2.0 * std::f64::consts::PI / regime.gyration_rate_rad_s;
    let steps_per_gyration = (period / sim.dt).round().max(1.0);
    let Some(Value::Table(time)) = doc.get_mut("time") else {
        bail!("the gyration scene has no [time]");
    };
    time.insert("dt_s".into(), Value::Float(sim.dt));
    time.insert(
        "duration_s".into(),
        Value::Float(gyrations * steps_per_gyration * sim.dt),
    );
    let Some(Value::Table(fluid)) = doc.get_mut("fluid") else {
        bail!("the gyration scene has no [fluid]");
    };
    match sim.lubrication.and_then(|l| l.max_shear_rate_1_s) {
        Some(c) => fluid.insert("max_shear_rate_1_s".into(), Value::Float(c)),
        None => fluid.remove("max_shear_rate_1_s"),
    };
    if sim.lubrication_every_steps() > 1 {
        let k = i64::from(sim.lubrication_every_steps());
        fluid.insert("lubrication_every_steps".into(), Value::Integer(k));
    }
    // The spheres overlap as a loaded specimen does (3 % of a diameter at 600 kPa and E / 10
    // in the 50 mm mould): the start check allows what the run's overlap guard allowed.
    let contact = match doc.entry("contact").or_insert(Value::Table(Table::new())) {
        Value::Table(c) => c,
        _ => bail!("[contact] of the gyration scene is not a table"),
    };
    let guard = contact
        .get("max_overlap_fraction")
        .and_then(Value::as_float)
        .unwrap_or(dem::engine::overlap_guard::DEFAULT_MAX_OVERLAP_FRACTION);
    contact.insert("max_initial_overlap_fraction".into(), Value::Float(guard));
    // Energy and walls once a gyration, no particle snapshots, a checkpoint a gyration.
    let every = Value::Integer(steps_per_gyration as i64);
    let output = table([
        ("interval_steps", every.clone()),
        ("checkpoint_interval_steps", every),
        ("particles_csv", Value::Boolean(false)),
        ("vtk", Value::Boolean(false)),
        ("progress", Value::Boolean(false)),
    ]);
    doc.insert("output".into(), output);
    let header = format!(
        "# Gyrations of binder `{}` continued from its run's state at t = {t:e} s ({} spheres; \
         generated by `compactor bench-scene`: contact histories start from zero).\n",
        binder.name,
        p.len()
    );
    Ok(header + &toml::to_string(&doc)?)
}

/// Write the scene of `binder`'s run in `opts.out` (its checkpoint there) continued for
/// `gyrations` gyrations to `scene` (atomically); returns the state it wrote and the
/// gyrations the run had done.
pub fn export(
    config: &std::path::Path,
    opts: &crate::record::RunOptions,
    binder: &str,
    gyrations: f64,
    scene: &std::path::Path,
) -> Result<(Simulation, usize)> {
    if !(gyrations.is_finite() && gyrations > 0.0) {
        bail!("--gyrations must be a number > 0, got {gyrations}");
    }
    let crate::config::LoadedConfig {
        coarse: cfg,
        binders,
        closure_path,
        closure,
        ..
    } = crate::config::load_file(config, opts.preset.as_deref(), opts.closure.as_deref())?;
    let mix = cfg.mix.summary()?;
    let regime = cfg.regime(&mix, &closure.parameters, &binders)?;
    let Some(b) = binders.iter().find(|b| b.name == binder) else {
        bail!("no [[binder]] named {binder:?} in the config");
    };
    let filling = crate::record::filling_binder(&cfg.levers, &binders)?;
    let input = crate::record::input_sha256(&cfg, b, filling, &closure.content_sha256);
    let checkpoint = opts.out.join(&b.name).join("checkpoint.bin");
    let (sim, done) = crate::run::gyration_state(&checkpoint, &input)?;
    let closure_abs = std::fs::canonicalize(&closure_path)
        .with_context(|| format!("{}", closure_path.display()))?;
    let text = gyration_scene(&cfg, &mix, b, &regime, &closure_abs, &sim, gyrations)?;
    stage::atomic_write(scene, text.as_bytes())?;
    Ok((sim, done))
}
