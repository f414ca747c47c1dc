//! From a fit to the files users keep: the closure file and `residuals.csv`.
use crate::fit::Outcome;
use crate::sweep_data::SweepData;
use crate::{FitError, Result, CODE_VERSION};
use gsr::closure_file::{
    Convergence, Covariance, FitOptions, FitRecord, FitStatistics, Provenance, Source, Statistics,
    SCHEMA, SCHEMA_VERSION,
};
use gsr::ClosureFile;
use std::collections::BTreeMap;
use std::ffi::OsString;
use std::path::{Component, Path, PathBuf};

/// `path` relative to directory `base` (both made absolute), with `..` where needed, so a
/// closure file names its data the same way from any working directory.
pub fn relative_to(path: &Path, base: &Path) -> Result<PathBuf> {
    let parts = |p: &Path| -> Result<Vec<OsString>> {
        let abs = std::path::absolute(p).map_err(|e| FitError::Io {
            path: p.display().to_string(),
            message: e.to_string(),
        })?;
        let mut out = Vec::new();
        for c in abs.components() {
            match c {
                Component::CurDir => {}
                Component::ParentDir => {
                    out.pop();
                }
                c => out.push(c.as_os_str().to_os_string()),
            }
        }
        Ok(out)
    };
    let (p, b) = (parts(path)?, parts(base)?);
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut rel = PathBuf::new();
    for _ in common..b.len() {
        rel.push("..");
    }
    for c in &p[common..] {
        rel.push(c);
    }
    Ok(rel)
}

/// The directory a closure file's relative data paths start from.
pub fn closure_dir(closure_path: &Path) -> PathBuf {
    match closure_path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// SHA-256 of the options as recorded: the "config hash" of a fit.
pub fn options_sha256(opts: &FitOptions) -> String {
    stage::sha256_bytes(toml::to_string(opts).expect("options serialise").as_bytes())
}

fn convergence(f: &crate::least_squares::FitResult) -> Convergence {
    Convergence {
        equation: f.equation.into(),
        solver: "argmin nelder-mead, then argmin gauss-newton without line search (a step kept only where it lowers chi^2)".into(),
        iterations: f.iterations,
        termination: f.termination.clone(),
        chi2: f.chi2,
        degrees_of_freedom: f.dof as u64,
        chi2_reduced: f.chi2 / f.dof as f64,
        relative_gradient: f.relative_gradient,
    }
}

fn stats(f: &crate::least_squares::FitResult) -> FitStatistics {
    FitStatistics {
        points_used: (f.dof + f.names.len()) as u64,
        r_squared: f.r_squared,
        residual_rms: f.residual_rms,
    }
}

/// The 8 x 8 covariance in the order of `GsrParams::named()`. The three regressions are
/// separate estimators, so cross-equation blocks are zero by construction (Eq. 10 takes
/// phi_m from Eq. 9 as a fixed input; a fitted a enters as a fixed input to all three).
fn covariance(o: &Outcome) -> Covariance {
    let names: Vec<String> = o
        .params
        .named()
        .iter()
        .map(|(_, n)| n.to_string())
        .collect();
    let mut m = vec![vec![0.0; 8]; 8];
    let index = |n: &str| names.iter().position(|x| x == n).expect("known name");
    for f in [&o.eq8, &o.eq9, &o.eq10] {
        for (i, ni) in f.names.iter().enumerate() {
            for (j, nj) in f.names.iter().enumerate() {
                m[index(ni)][index(nj)] = f.covariance[i][j];
            }
        }
    }
    let ia = index("a");
    m[ia][ia] = o.standard_errors.a.powi(2);
    Covariance { names, matrix: m }
}

/// Build the sealed closure file for `outcome`, to be written at `closure_path`.
pub fn closure_file(
    data: &SweepData,
    outcome: &Outcome,
    opts: &FitOptions,
    closure_path: &Path,
) -> Result<ClosureFile> {
    let base = closure_dir(closure_path);
    let mut data_sha256 = BTreeMap::new();
    for f in &data.files {
        data_sha256.insert(
            relative_to(&f.path, &base)?.display().to_string(),
            f.sha256.clone(),
        );
    }
    let mut dropped = data.dropped.clone();
    dropped.extend(outcome.dropped_eq10.iter().cloned());
    let c = ClosureFile {
        schema: SCHEMA.into(),
        schema_version: SCHEMA_VERSION,
        parameters: outcome.params,
        standard_errors: Some(outcome.standard_errors),
        covariance: Some(covariance(outcome)),
        statistics: Some(Statistics {
            mu_eff: stats(&outcome.eq8),
            phi: stats(&outcome.eq9),
            f_phi: stats(&outcome.eq10),
        }),
        validity: outcome.validity.clone(),
        provenance: Provenance {
            source: Source::Fit,
            code_version: CODE_VERSION.into(),
            data_sha256,
            config_sha256: Some(options_sha256(opts)),
            seed: Some(opts.seed),
            created_utc: "not recorded: a fit is a pure function of its data and options (hashed here)".into(),
            note: format!(
                "Weighted least squares of Eq. 8 (mu_eff vs K), Eq. 9 (phi vs K) and Eq. 10 (ln(mu_eff/K) vs \
                 ln(phi_m - phi), phi_m from Eq. 9) on {} points; K = J + a I^2 with a {}; standard errors \
                 s^2 (J^T J)^-1 scaled by the residual variance; cross-equation covariances are zero by \
                 construction (separate regressions). Data paths are relative to this file.",
                data.points.len(),
                match opts.a_mode {
                    gsr::closure_file::AMode::Fixed => "fixed".to_string(),
                    gsr::closure_file::AMode::Collapse => format!(
                        "fitted by the best collapse of Eqs. 8 + 9 (chi^2 {:.4e})",
                        outcome.a_chi2.unwrap_or(f64::NAN)
                    ),
                }
            ),
        },
        fit: Some(FitRecord {
            options: *opts,
            dropped,
            convergence: [&outcome.eq8, &outcome.eq9, &outcome.eq10]
                .into_iter()
                .map(convergence)
                .collect(),
            bootstrap: outcome.bootstrap.clone(),
        }),
        content_sha256: String::new(),
    }
    .seal();
    c.validate().map_err(|e| FitError::Refused(e.to_string()))?;
    Ok(c)
}

/// `residuals.csv`: one row per point used, data next to the three fitted curves.
pub fn residuals_csv(data: &SweepData, o: &Outcome) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let p = &o.params;
    let io = |e: csv::Error| FitError::Io {
        path: "residuals.csv".into(),
        message: e.to_string(),
    };
    w.write_record([
        "file",
        "point_id",
        "inertial_number",
        "viscous_number",
        "ratio_j_over_i2",
        "k_number",
        "mu_eff",
        "mu_eff_stderr",
        "mu_eff_fit",
        "mu_eff_normalised_residual",
        "phi",
        "phi_stderr",
        "phi_fit",
        "phi_normalised_residual",
        "mu_over_k",
        "mu_over_k_fit",
        "ln_mu_over_k_residual",
    ])
    .map_err(io)?;
    for d in &data.points {
        let k = d.k(p.a);
        let mu_fit = p.mu_eff(k);
        let phi_fit = p.phi_of_k(k);
        let f = d.mu_eff / k;
        let f_fit = p.f_of_phi(d.phi).unwrap_or(f64::NAN);
        let rec = [
            data.files[d.file].path.display().to_string(),
            d.point_id.clone(),
            format!("{:e}", d.inertial_number),
            format!("{:e}", d.viscous_number),
            format!("{:e}", d.ratio()),
            format!("{k:e}"),
            format!("{}", d.mu_eff),
            format!("{}", d.mu_eff_stderr),
            format!("{mu_fit}"),
            format!("{}", (d.mu_eff - mu_fit) / d.mu_eff_stderr),
            format!("{}", d.phi),
            format!("{}", d.phi_stderr),
            format!("{phi_fit}"),
            format!("{}", (d.phi - phi_fit) / d.phi_stderr),
            format!("{f:e}"),
            format!("{f_fit:e}"),
            format!("{}", (f / f_fit).ln()),
        ];
        w.write_record(&rec).map_err(io)?;
    }
    w.into_inner().map_err(|e| FitError::Io {
        path: "residuals.csv".into(),
        message: e.to_string(),
    })
}
/// `residuals.provenance.json` beside a closure file: what the fit was made from, written
/// last so that a fit killed before it leaves no record claiming the outputs current.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FitProvenance {
    #[serde(flatten)]
    pub origin: stage::provenance::Origin,
    pub closure_file: String,
    pub closure_content_sha256: String,
    pub data_sha256: std::collections::BTreeMap<String, String>,
    pub config_sha256: Option<String>,
    pub seed: u64,
    pub options: gsr::closure_file::FitOptions,
    pub input_sha256: String,
}

/// The input hash a fit's provenance records, if it has one (files of any schema: the hash
/// holds the code version and every input).
pub fn recorded_input_sha256(provenance: &std::path::Path) -> Option<String> {
    #[derive(serde::Deserialize)]
    struct Recorded {
        input_sha256: Option<String>,
    }
    stage::provenance::recorded::<Recorded>(provenance)?.input_sha256
}
