//! `compactor run`: every binder (or one) through [`crate::run::run_binder`], with its CSV,
//! scene and provenance written atomically; a binder whose inputs are unchanged is skipped.
use crate::run::run_binder;
use anyhow::{bail, Context, Result};
use dem::output::{atomic_write, sha256_bytes, sha256_file};
use std::path::Path;

pub fn run_all(
    config: &Path,
    preset: Option<&str>,
    only: Option<&str>,
    out: &Path,
    quiet: bool,
) -> Result<()> {
    let text =
        std::fs::read_to_string(config).with_context(|| format!("reading {}", config.display()))?;
    let (cfg, binders) = crate::config::load(&text, preset)?;
    let base = config.parent().unwrap_or(Path::new("."));
    let closure_path = base.join(&cfg.closure_file);
    let closure = gsr::ClosureFile::load(&closure_path)
        .with_context(|| format!("coarse.closure_file {}", closure_path.display()))?;
    let closure_abs = std::fs::canonicalize(&closure_path)?;
    let mix = cfg.mix.summary()?;
    let geom = crate::mould::geometry(&cfg, &mix);
    let d_mean = mix.coarse_mean_diameter_m;
    let regime = cfg.regime(d_mean)?;
    let chosen: Vec<_> = binders
        .iter()
        .filter(|b| only.is_none_or(|n| n == b.name))
        .collect();
    if chosen.is_empty() {
        bail!("no [[binder]] named {:?} in the config", only.unwrap_or(""));
    }
    // Every binder's closure inputs are checked before anything runs.
    for b in &chosen {
        let coating = gsr::Coating {
            eta_fl_pa_s: b.eta_fl_pa_s / cfg.levers.gyration_speedup,
            fine_diameter_m: mix.fine_diameter_m,
            density_kg_m3: cfg.mix.aggregate_density_kg_m3,
            solid_fraction: mix.fam_solid_fraction,
        };
        gsr::closure::Closure::new(closure.parameters, coating)
            .with_context(|| format!("binder {}: the closure refuses the coating", b.name))?;
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for b in chosen {
        let inputs = serde_json::json!({
            "code": crate::CODE_VERSION,
            "model": crate::MODEL_VERSION,
            "engine": dem::CODE_VERSION,
            "coarse": cfg,
            "binder": b,
            "closure_sha256": closure.content_sha256,
        });
        let input_sha256 = sha256_bytes(inputs.to_string().as_bytes());
        let prov_path = out.join(format!("{}.provenance.json", b.name));
        if let Ok(old) = std::fs::read_to_string(&prov_path) {
            let old: serde_json::Value = serde_json::from_str(&old).unwrap_or_default();
            if old["input_sha256"] == input_sha256 && out.join(format!("{}.csv", b.name)).exists() {
                if !quiet {
                    eprintln!("binder {}: inputs unchanged, skipped", b.name);
                }
                continue;
            }
        }
        if !quiet {
            eprintln!(
                "binder {}: {} coarse spheres, {} gyrations (E / {}, gyration x {})",
                b.name,
                geom.count,
                cfg.gyrations,
                cfg.levers.stiffness_reduction,
                cfg.levers.gyration_speedup
            );
        }
        let mut report = |r: &crate::run::GyrationRow| {
            if !quiet {
                eprintln!(
                    "  {} gyration {:>4}: %Gmm {:.2} phi_coarse {:.4} pressure {:.4e} Pa overlap/d {:.2e} wall {:.0} s",
                    b.name, r.gyration, r.gmm_percent, r.phi_coarse, r.plate_pressure_pa, r.mean_overlap_fraction, r.wall_s
                );
            }
        };
        let o = run_binder(&cfg, &mix, b, &regime, &closure_abs, &mut report)?;
        let mut w = csv::Writer::from_writer(Vec::new());
        for r in &o.rows {
            w.serialize(r)?;
        }
        let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
        let dir = out.join(&b.name);
        std::fs::create_dir_all(&dir)?;
        atomic_write(&dir.join("scene.toml"), o.scene.as_bytes())?;
        let csv_path = out.join(format!("{}.csv", b.name));
        atomic_write(&csv_path, &bytes)?;
        let prov = serde_json::json!({
            "code_version": crate::CODE_VERSION,
            "engine_version": dem::CODE_VERSION,
            "model_version": crate::MODEL_VERSION,
            "config_file": config.display().to_string(),
            "config_sha256": sha256_bytes(text.as_bytes()),
            "preset": preset,
            "seed": cfg.seed,
            "binder": b,
            "closure_file": cfg.closure_file,
            "closure_file_sha256": sha256_file(&closure_path)?,
            "closure_content_sha256": closure.content_sha256,
            "levers": cfg.levers,
            "regime": regime,
            "mix": {
                "fam_solid_fraction": mix.fam_solid_fraction,
                "fine_diameter_m": mix.fine_diameter_m,
                "coating_thickness_m": mix.coating_thickness_m,
                "h_min_m": mix.h_min_m,
                "h_max_m": mix.h_max_m,
                "fam_to_coarse_volume": mix.fam_volume_m3_per_kg / mix.coarse_volume_m3_per_kg,
                "gmm_definition": "100 (V_coarse + V_FAM) / V_specimen, FAM void-free, V_FAM = (FAM/coarse volume ratio of the mix) x V_coarse simulated, V_specimen = pi R^2 H / cos(angle)",
            },
            "particles": o.particles,
            "coarse_volume_m3": o.coarse_volume_m3,
            "dt_s": o.dt_s,
            "fill_time_s": o.fill_time_s,
            "csv_sha256": sha256_bytes(&bytes),
            "input_sha256": input_sha256,
        });
        atomic_write(&prov_path, serde_json::to_string_pretty(&prov)?.as_bytes())?;
        if !quiet {
            eprintln!("binder {}: {}", b.name, csv_path.display());
        }
    }
    Ok(())
}
