//! `compactor run`: every binder (or one) through [`crate::run::run_binder`], with its CSV,
//! scene and provenance written atomically; a binder whose inputs are unchanged is skipped.
use crate::provenance::{
    BinderProvenance, CeilingRecord, FillingRecord, MixRecord, PartialProvenance, RunIdentity,
};
use crate::record::RunOptions;
use crate::record::{filling_binder, filling_dir, input_sha256, rows_csv, unchanged};
use crate::run::run_binder;
use anyhow::{bail, Context, Result};
use stage::provenance::Origin;
use stage::{atomic_write, sha256_bytes, sha256_file};
use std::collections::BTreeMap;
use std::path::Path;

/// Runs the binders; returns whether every one finished (false after a simulated kill).
pub fn run_all(config: &Path, opts: &RunOptions) -> Result<bool> {
    let (preset, only, out, quiet) = (
        opts.preset.as_deref(),
        opts.binder.as_deref(),
        opts.out.as_path(),
        opts.quiet,
    );
    let crate::config::LoadedConfig {
        text,
        coarse: cfg,
        binders,
        closure_path,
        closure,
    } = crate::config::load_file(config, preset, opts.closure.as_deref())?;
    let mut cfg = cfg;
    if let Some(seed) = opts.seed {
        cfg.seed = seed;
    }
    let closure_abs = std::fs::canonicalize(&closure_path)?;
    let mix = cfg.mix.summary()?;
    let geom = crate::mould::geometry(&cfg, &mix);
    let regime = cfg.regime(&mix, &closure.parameters, &binders)?;
    let chosen: Vec<_> = binders
        .iter()
        .filter(|b| only.is_none_or(|n| n == b.name))
        .collect();
    if chosen.is_empty() {
        bail!("no [[binder]] named {:?} in the config", only.unwrap_or(""));
    }
    // The coating against the closure's validity range (the same for every binder: the
    // binder changes eta_fl, not phi), before anything runs (`regime` has built every
    // binder's closure).
    let closure_range = crate::closure_range::ClosureRange::check(
        &closure,
        mix.fam_solid_fraction,
        cfg.levers.force,
    )?;
    let filling = filling_binder(&cfg.levers, &binders)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    // A bar per binder on a terminal; the gyration lines in a log.
    let reporter = stage::progress::Reporter::new(quiet);
    for b in chosen {
        let input_sha256 = input_sha256(&cfg, b, filling, &closure.content_sha256);
        let prov_path = out.join(format!("{}.provenance.json", b.name));
        if unchanged(
            &prov_path,
            &input_sha256,
            &out.join(format!("{}.csv", b.name)),
        ) {
            reporter.note(format!("binder {}: inputs unchanged, skipped", b.name));
            continue;
        }
        reporter.note(format!(
            "binder {}: {} coarse spheres, {} gyrations (E / {}, gyration x {}; build {})",
            b.name,
            geom.count,
            cfg.gyrations,
            cfg.levers.stiffness_reduction,
            cfg.levers.gyration_speedup,
            // In the log, so that a run resumed over several builds names each one.
            stage::build_commit()
        ));
        // One line per gyration (log-friendly) with the ETA from the last gyration's time.
        let mut last_wall: Option<f64> = None;
        // Each regime warning is printed once per binder.
        let mut warned = [false; 2];
        let total = cfg.gyrations;
        let mut bar = reporter
            .bar(format!("binder {}: gyration", b.name), total as u64)
            .without_log_lines();
        let dir = out.join(&b.name);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        // The rows so far, after every gyration (a 150 mm binder runs for hours): the final
        // CSV's columns, with a provenance beside them; both go when the binder finishes.
        let (partial, partial_prov) =
            (dir.join("partial.csv"), dir.join("partial.provenance.json"));
        // What both provenance files (the rows so far and the curve's) say of the run.
        let identity = RunIdentity {
            engine_version: dem::CODE_VERSION.to_string(),
            model_version: crate::MODEL_VERSION,
            config_file: config.display().to_string(),
            config_sha256: sha256_bytes(text.as_bytes()),
            preset: preset.map(str::to_string),
            seed: cfg.seed,
            binder: b.clone(),
            filling_binder: filling.unwrap_or(b).clone(),
            levers: cfg.levers.clone(),
            closure_content_sha256: closure.content_sha256.clone(),
            input_sha256: input_sha256.clone(),
        };
        let partial_meta = PartialProvenance {
            origin: Origin::now(crate::CODE_VERSION),
            identity: identity.clone(),
            what: format!("the rows so far of binder {}'s run (running, or killed and to be resumed); {}.csv replaces them when it finishes", b.name, b.name),
        };
        let mut meta_written = false;
        let mut report = |rows: &[crate::record::GyrationRow]| -> Result<()> {
            let r = rows.last().expect("called after a gyration");
            // Once per invocation (a resumed run may come from another config path).
            if !meta_written {
                stage::provenance::write(&partial_prov, &partial_meta)?;
                meta_written = true;
            }
            atomic_write(&partial, &rows_csv(rows)?)?;
            bar.set(r.gyration as u64, String::new);
            if !quiet {
                let eta = last_wall
                    .map(|w| format!("{:.0} s", (r.wall_s - w) * (total - r.gyration) as f64))
                    .unwrap_or_else(|| "-".into());
                let ratio = r
                    .lubrication_to_contact_force
                    .map(|x| format!("{x:.2e}"))
                    .unwrap_or_else(|| "-".into());
                let capped = match (
                    r.shear_rate_ceiling_pair_fraction,
                    r.shear_rate_ceiling_force_change,
                ) {
                    (Some(f), Some(c)) => format!("{f:.2e} of pairs, force change/contact {c:.2e}"),
                    _ => "-".into(),
                };
                let coating = match (r.binder_share_median, r.coating_stokes_number_median) {
                    (Some(s), Some(st)) => format!("binder share {s:.4} St {st:.2e}"),
                    _ => "-".into(),
                };
                reporter.note(format!(
                    "  {} gyration {:>4}/{total}: phi_coarse {:.4} height {:.4e} m pressure {:.4e} Pa I {:.2e} overlap/d {:.2e} lub/contact {ratio} coating {coating} above ceiling {capped} wall {:.0} s ETA {eta}",
                    b.name, r.gyration, r.phi_coarse, r.height_m, r.plate_pressure_pa, r.inertial_number, r.mean_overlap_fraction, r.wall_s
                ));
                let l = &cfg.levers;
                let mut once = |k: usize, hit: bool, msg: &dyn Fn() -> String| {
                    if hit && !warned[k] {
                        reporter.note(format!("  {}: {}", b.name, msg()));
                        warned[k] = true;
                    }
                };
                once(0, r.inertial_number > l.max_inertial_number, &|| {
                    format!(
                    "warning: measured inertial number {:.2e} above coarse.levers.max_inertial_number = {} (the nominal estimate passed; the column inertial_number records every gyration)",
                    r.inertial_number, l.max_inertial_number
                )
                });
                once(1, r.mean_overlap_fraction > l.max_overlap_fraction, &|| {
                    format!(
                    "warning: measured mean overlap/d {:.2e} above coarse.levers.max_overlap_fraction = {} (the estimate (p/E)^(2/3) passed; the column mean_overlap_fraction records every gyration)",
                    r.mean_overlap_fraction, l.max_overlap_fraction
                )
                });
            }
            last_wall = Some(r.wall_s);
            Ok(())
        };
        let vtk = (cfg.snapshot_every_gyrations > 0).then(|| dir.join("vtk"));
        let ctl = crate::run::RunControl {
            checkpoint: Some(dir.join("checkpoint.bin")),
            input_sha256: input_sha256.clone(),
            stop_after_gyrations: opts.stop_after_gyrations,
            snapshot_dir: vtk,
            verbose: !quiet,
            filling_dir: filling_dir(opts, filling),
        };
        let fill = filling.unwrap_or(b);
        let o = match run_binder(
            &cfg,
            &mix,
            b,
            fill,
            &regime,
            &closure_abs,
            &ctl,
            &mut report,
        )? {
            crate::run::BinderRun::Done(o) => o,
            crate::run::BinderRun::Stopped => {
                reporter.note(format!(
                    "binder {}: stopped as asked (stop after gyrations); {} resumes it",
                    b.name,
                    dir.join("checkpoint.bin").display()
                ));
                return Ok(false);
            }
        };
        bar.finish();
        let bytes = rows_csv(&o.rows)?;
        atomic_write(&dir.join("scene.toml"), o.scene.as_bytes())?;
        let csv_path = out.join(format!("{}.csv", b.name));
        atomic_write(&csv_path, &bytes)?;
        let prov = BinderProvenance {
            origin: Origin::now(crate::CODE_VERSION),
            identity,
            filling: FillingRecord {
                key_sha256: o.filling_key_sha256.clone(),
                source: if o.filling_reused { "read from the filling file (same key: bit for bit the filling this run would simulate)" } else { "simulated" }.to_string(),
            },
            closure_file: cfg.closure_file.clone(),
            closure_file_sha256: sha256_file(&closure_path)?,
            regime: regime.clone(),
            closure_range: closure_range.clone(),
            mix: MixRecord {
                fam_solid_fraction: mix.fam_solid_fraction,
                fine_diameter_m: mix.fine_diameter_m,
                coating_thickness_m: mix.coating_thickness_m,
                thin_film_thickness_m: mix.thin_film_thickness_m,
                lubrication_scales: cfg.mix.lubrication_scales,
                h_min_m: mix.h_min_m,
                h_max_m: mix.h_max_m,
                wall_h_max_m: mix.wall_h_max_m,
                fam_to_coarse_volume: mix.fam_to_coarse_volume(),
            },
            density: "phi_coarse = V_coarse / (pi R^2 H / cos(angle)), H the plate gap along the axis; the FAM has no volume in this model, so no %Gmm is reported".to_string(),
            measured_regime: regime_summary(&o.rows),
            particles: o.particles,
            coarse_volume_m3: o.coarse_volume_m3,
            dt_s: o.dt_s,
            fill_dt_s: o.fill_dt_s,
            steps: o.steps,
            fill_time_s: o.fill_time_s,
            lubrication_shear_rate_ceiling_1_s: CeilingRecord {
                filling: o.fill_shear_rate_ceiling_1_s,
                compaction: o.shear_rate_ceiling_1_s,
            },
            csv_sha256: sha256_bytes(&bytes),
        };
        stage::provenance::write(&prov_path, &prov)?;
        // Finished: the checkpoint and the rows so far are no longer needed.
        for f in [dir.join("checkpoint.bin"), partial, partial_prov] {
            let _ = std::fs::remove_file(f);
        }
        reporter.note(format!("binder {}: {}", b.name, csv_path.display()));
    }
    // One binder (a cluster task, or one of several run at once): the summary is left to
    // `compactor summary` or a run over every binder, so that tasks never race on it.
    if only.is_none() {
        crate::summary::write_summary(&cfg, &binders, out)?;
    }
    Ok(true)
}

/// Ranges over the gyrations of the measured regime (the levers' consequences).
fn regime_summary(rows: &[crate::record::GyrationRow]) -> BTreeMap<String, Option<[f64; 2]>> {
    let range = |f: &dyn Fn(&crate::record::GyrationRow) -> Option<f64>| {
        let v: Vec<f64> = rows.iter().filter_map(f).collect();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (!v.is_empty()).then_some([lo, hi])
    };
    type Probe = fn(&crate::record::GyrationRow) -> Option<f64>;
    let probes: [(&str, Probe); 8] = [
        ("inertial_number_min_max", |r| Some(r.inertial_number)),
        ("mean_overlap_fraction_min_max", |r| {
            Some(r.mean_overlap_fraction)
        }),
        ("lubrication_to_contact_force_min_max", |r| {
            r.lubrication_to_contact_force
        }),
        ("shear_rate_ceiling_pair_fraction_min_max", |r| {
            r.shear_rate_ceiling_pair_fraction
        }),
        ("shear_rate_ceiling_force_change_min_max", |r| {
            r.shear_rate_ceiling_force_change
        }),
        ("plate_pressure_pa_min_max", |r| Some(r.plate_pressure_pa)),
        ("binder_share_median_min_max", |r| r.binder_share_median),
        ("coating_stokes_number_median_min_max", |r| {
            r.coating_stokes_number_median
        }),
    ];
    probes
        .iter()
        .map(|(name, f)| (name.to_string(), range(f)))
        .collect()
}
