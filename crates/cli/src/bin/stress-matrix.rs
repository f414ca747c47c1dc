//! `stress-matrix [--out DIR] [--quick]`: run the numerical-stability matrix (issue 9) and
//! write DIR/matrix.csv, DIR/matrix.md and DIR/provenance.json (default DIR results/stress).
//! Exits 1 when a cell fails silently (ends out of bounds unnoticed, or is refused without
//! naming the limit); cells stopped by a guard are listed, not failed.
use anyhow::{Context, Result};
use clap::Parser;
use rayon::prelude::*;
use std::path::PathBuf;
use stress::matrix::{run_cell, Axes, CSV_HEADER};

#[derive(Parser)]
#[command(about = "Numerical-stability matrix: viscosity x dt x E x size ratio (issue 9)")]
struct Args {
    #[arg(long, default_value = "results/stress")]
    out: PathBuf,
    /// Only the matrix's corners (the extreme value of every axis): seconds, not minutes.
    #[arg(long)]
    quick: bool,
    /// Replace an axis (comma-separated values).
    #[arg(long, value_delimiter = ',')]
    viscosities: Option<Vec<f64>>,
    #[arg(long, value_delimiter = ',')]
    dt_factors: Option<Vec<f64>>,
    #[arg(long, value_delimiter = ',')]
    moduli: Option<Vec<f64>>,
    #[arg(long, value_delimiter = ',')]
    size_ratios: Option<Vec<f64>>,
    /// Only this case (`two_particles`, `fast_pair` or `sheared_box`).
    #[arg(long)]
    case: Option<String>,
    /// The overlap guard of every cell (default the engine's).
    #[arg(long)]
    max_overlap_fraction: Option<f64>,
}

fn main() -> std::process::ExitCode {
    let a = Args::parse();
    // The matrix runs its cells in parallel over the default pool: no --threads.
    stage::run_cli(None, env!("BUILD_COMMIT"), || matrix(a))
}

fn matrix(a: Args) -> Result<()> {
    let mut axes = Axes::default();
    if let Some(v) = a.viscosities.clone() {
        axes.viscosities = v;
    }
    if let Some(v) = a.dt_factors.clone() {
        axes.dt_factors = v;
    }
    if let Some(v) = a.moduli.clone() {
        axes.moduli = v;
    }
    if let Some(v) = a.size_ratios.clone() {
        axes.size_ratios = v;
    }
    if let Some(f) = a.max_overlap_fraction {
        axes.max_overlap_fraction = f;
    }
    if let Some(c) = &a.case {
        axes.cases.retain(|k| k.name() == c);
        anyhow::ensure!(
            !axes.cases.is_empty(),
            "--case must be two_particles, fast_pair or sheared_box, got {c}"
        );
    }
    let mut cells = axes.cells();
    if a.quick {
        cells.retain(|c| {
            [
                c.viscosity_pa_s == 0.0 || c.viscosity_pa_s == 10.0,
                c.youngs_modulus_pa != 1e8,
                c.size_ratio != 3.0,
            ]
            .iter()
            .all(|x| *x)
        });
    }
    let n = cells.len();
    eprintln!("stress-matrix: {n} cells");
    // Cells are independent; results are collected in matrix order.
    let results: Vec<_> = cells
        .into_par_iter()
        .map(|c| {
            let r = run_cell(c);
            eprintln!("  {}", r.csv_row());
            r
        })
        .collect();
    let mut csv = format!("{CSV_HEADER}\n");
    for r in &results {
        csv += &r.csv_row();
        csv.push('\n');
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    // Cells per verdict.
    let count = |name: &str| results.iter().filter(|r| r.verdict.name() == name).count();
    let (bounded, refused, stopped, failed) = (
        count("bounded"),
        count("refused"),
        count("stopped"),
        count("failed"),
    );
    let md = stress::matrix::markdown(&results);
    let prov = serde_json::to_string_pretty(&stress::matrix::MatrixProvenance {
        origin: stage::provenance::Origin::now(stress::matrix::CODE_VERSION),
        dem_version: dem::CODE_VERSION.to_string(),
        command: std::env::args().collect::<Vec<_>>().join(" "),
        axes: format!("{axes:?}"),
        cells: n,
        bounded,
        refused,
        stopped,
        failed,
        matrix_csv_sha256: stage::sha256_bytes(csv.as_bytes()),
    })? + "\n";
    for (name, text) in [
        ("matrix.csv", &csv),
        ("matrix.md", &md),
        ("provenance.json", &prov),
    ] {
        stage::atomic_write(&a.out.join(name), text.as_bytes())?;
    }
    eprintln!(
        "stress-matrix: {bounded} bounded, {refused} refused up front, {stopped} stopped by a guard, {failed} failed silently -> {}",
        a.out.display()
    );
    if failed > 0 {
        std::process::exit(1);
    }
    Ok(())
}
