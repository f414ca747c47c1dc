//! `closure-fit`: fit, audit, eval and show closure files. Thin: the work is in the library.
use anyhow::{bail, Context};
use clap::{Parser, Subcommand, ValueEnum};
use closure_fit::closure_out::{closure_dir, closure_file, relative_to, residuals_csv};
use closure_fit::options::FitSection;
use closure_fit::{audit, fit, plots, report, sweep_data, CODE_VERSION};
use gsr::closure_file::AMode;
use gsr::ClosureFile;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "closure-fit",
    version,
    about = "Regress the GSR rheology (paper Eqs. 8-10) from shear-cell sweeps into auditable closure files"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum)]
enum AModeArg {
    Fixed,
    Collapse,
}

#[derive(clap::Args)]
struct FitArgs {
    #[arg(long, num_args = 1.., required = true)]
    sweep: Vec<PathBuf>,
    #[arg(long)]
    out: PathBuf,
    /// Also write the Fig. 5 / Fig. 6 PNGs here.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Read fit options from the [fit] section of this config (flags override).
    #[arg(long)]
    config: Option<PathBuf>,
    /// How a of K = J + a I^2 is chosen (default fixed).
    #[arg(long, value_enum)]
    a_mode: Option<AModeArg>,
    /// a when fixed (default 0.03).
    #[arg(long)]
    a: Option<f64>,
    /// Keep points flagged not steady.
    #[arg(long)]
    include_unsteady: bool,
    /// Bootstrap resamples for 95 % intervals (default 0).
    #[arg(long)]
    bootstrap: Option<u64>,
    #[arg(long)]
    seed: Option<u64>,
    /// Fit only points with K >= this (K with the fixed a).
    #[arg(long)]
    k_min: Option<f64>,
    /// Fit only points with K <= this.
    #[arg(long)]
    k_max: Option<f64>,
    /// Hold K_0 of Eq. 8 at this value (fit mu_1, mu_2 only): for data without a plateau.
    #[arg(long = "k-0-held")]
    k_0_held: Option<f64>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Fit Eqs. 8-10 to one or more sweep.csv files and write the closure file.
    Fit(FitArgs),
    /// Re-hash the data of a closure file and refit it; exit 0 only if everything reproduces.
    Audit { closure: PathBuf },
    /// Print K, mu_eff, eta_1 and eta_2 of a coating state (the compactor's numbers).
    Eval {
        closure: PathBuf,
        #[arg(long)]
        phi: f64,
        #[arg(long = "shear-rate-1-s")]
        shear_rate_1_s: f64,
        #[arg(long = "eta-fl-pa-s")]
        eta_fl_pa_s: f64,
        /// Mean fine diameter d of Eq. 12 (default 1.25 mm, Table 2).
        #[arg(long = "fine-diameter-m", default_value_t = 1.25e-3)]
        fine_diameter_m: f64,
        /// Density of the fines (default 2650 kg/m^3, Table 1).
        #[arg(long = "density-kg-m3", default_value_t = 2650.0)]
        density_kg_m3: f64,
    },
    /// A readable summary of a closure file next to the paper's Table 2.
    Show { closure: PathBuf },
}

fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    stage::atomic_write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

fn run_fit(args: FitArgs) -> anyhow::Result<()> {
    let FitArgs {
        sweep,
        out,
        plots: plots_dir,
        config,
        a_mode,
        a,
        include_unsteady,
        bootstrap,
        seed,
        k_min,
        k_max,
        k_0_held,
    } = args;
    let base = match &config {
        Some(c) => FitSection::from_config(c)?,
        None => FitSection::default(),
    };
    let flags = FitSection {
        a_mode: a_mode.map(|m| match m {
            AModeArg::Fixed => AMode::Fixed,
            AModeArg::Collapse => AMode::Collapse,
        }),
        a,
        include_unsteady: include_unsteady.then_some(true),
        bootstrap_samples: bootstrap,
        seed,
        k_min,
        k_max,
        k_0_held,
    };
    let opts = base.overridden_by(flags).resolve()?;
    // Files in the order of their recorded (relative) names, so `audit` refits identically.
    let dir = closure_dir(&out);
    let mut named: Vec<(String, PathBuf)> = sweep
        .iter()
        .map(|p| Ok((relative_to(p, &dir)?.display().to_string(), p.clone())))
        .collect::<closure_fit::Result<_>>()?;
    named.sort();
    if let Some(w) = named.windows(2).find(|w| w[0].0 == w[1].0) {
        bail!("sweep file {} given twice", w[0].1.display());
    }
    let paths: Vec<PathBuf> = named.into_iter().map(|(_, p)| p).collect();
    // The fit's own input hash (code, options, every sweep file's bytes, where it writes,
    // the figures' layout): when residuals.provenance.json records it and the outputs
    // exist, nothing is refitted or rewritten (`make pipeline` reruns a stage only when
    // its inputs changed).
    let prov_path = dir.join("residuals.provenance.json");
    let res_path = dir.join("residuals.csv");
    let input_sha256 = {
        let files: Vec<(String, String)> = paths
            .iter()
            .map(|p| Ok((p.display().to_string(), stage::sha256_file(p)?)))
            .collect::<anyhow::Result<_>>()?;
        let inputs = serde_json::json!({
            "code": CODE_VERSION,
            "options": opts,
            "sweeps": files,
            "out": out.display().to_string(),
            "plots": plots_dir.as_ref().map(|p| p.display().to_string()),
            "plots_layout": plots_dir.as_ref().map(|_| plots::LAYOUT),
        });
        stage::sha256_bytes(inputs.to_string().as_bytes())
    };
    let recorded = closure_fit::closure_out::recorded_input_sha256(&prov_path).as_deref()
        == Some(input_sha256.as_str());
    let plots_there = plots_dir
        .as_ref()
        .is_none_or(|pd| plots::FILES.iter().all(|f| pd.join(f).exists()));
    if recorded && out.exists() && res_path.exists() && plots_there {
        println!(
            "closure-fit: inputs unchanged (input sha256 {}), nothing rewritten: {}",
            &input_sha256[..12],
            out.display()
        );
        return Ok(());
    }
    let data = sweep_data::read_sweeps(&paths, &opts)?;
    for d in &data.dropped {
        eprintln!("dropped {} ({}): {}", d.point_id, d.file, d.reason);
    }
    let outcome = fit::run(&data, &opts)?;
    let closure = closure_file(&data, &outcome, &opts, &out)?;
    let residuals = residuals_csv(&data, &outcome)?;
    // Everything is computed before anything is written; each write is atomic.
    if let Some(pd) = &plots_dir {
        let footer = format!(
            "{CODE_VERSION} · closure sha256 {} · a = {:.4} ({:?}) · seed {} · {} points from {} file(s)",
            &closure.content_sha256[..16],
            outcome.params.a,
            opts.a_mode,
            opts.seed,
            data.points.len(),
            data.files.len()
        );
        plots::write_plots(pd, &data, &outcome, &footer)?;
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    write_atomic(&res_path, &residuals)?;
    write_atomic(&out, closure.to_toml().as_bytes())?;
    // Last, so that a run killed before it leaves no record claiming the outputs current.
    let prov = closure_fit::closure_out::FitProvenance {
        origin: stage::provenance::Origin::now(CODE_VERSION),
        closure_file: out.display().to_string(),
        closure_content_sha256: closure.content_sha256.clone(),
        data_sha256: closure.provenance.data_sha256.clone(),
        config_sha256: closure.provenance.config_sha256.clone(),
        seed: opts.seed,
        options: opts,
        input_sha256,
    };
    stage::provenance::write(&prov_path, &prov)?;
    print!("{}", report::show(&closure));
    println!("\nwrote {} and {}", out.display(), res_path.display());
    Ok(())
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    stage::run_cli(Some(1), env!("BUILD_COMMIT"), move || match cli.cmd {
        Cmd::Fit(args) => run_fit(args),
        Cmd::Audit { closure } => {
            let r = audit::audit(&closure)?;
            for c in &r.checked {
                println!("ok: {c}");
            }
            for m in &r.mismatches {
                println!("MISMATCH: {m}");
            }
            if r.passed() {
                println!("audit passed: {}", closure.display());
                Ok(())
            } else {
                bail!(
                    "audit failed: {} mismatch(es) in {}",
                    r.mismatches.len(),
                    closure.display()
                )
            }
        }
        Cmd::Eval {
            closure,
            phi,
            shear_rate_1_s,
            eta_fl_pa_s,
            fine_diameter_m,
            density_kg_m3,
        } => {
            let c = ClosureFile::load(&closure)?;
            let e = report::evaluate(
                &c,
                phi,
                shear_rate_1_s,
                eta_fl_pa_s,
                fine_diameter_m,
                density_kg_m3,
            )?;
            println!(
                "closure {} (content sha256 verified)\ninputs: phi = {phi}, shear_rate = {shear_rate_1_s} 1/s, eta_fl = {eta_fl_pa_s} Pa s, d = {fine_diameter_m} m, rho = {density_kg_m3} kg/m^3",
                closure.display()
            );
            print!("{}", report::format_evaluation(&e));
            for w in &e.warnings {
                eprintln!("warning: {w}");
            }
            Ok(())
        }
        Cmd::Show { closure } => {
            let c = ClosureFile::load(&closure)?;
            print!("{}", report::show(&c));
            Ok(())
        }
    })
}
