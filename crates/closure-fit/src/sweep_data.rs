//! Reading shear-cell `sweep.csv` files (polars, eager CSV) into checked data points.
//!
//! Checks, each refusing with the file, row and column named: the required columns exist;
//! no non-SI unit columns (`_cp`); every value finite, standard errors > 0, phi in (0, 1);
//! and the dimensionless numbers agree with the dimensional columns
//! (J = eta_fl |gamma_dot| / sigma, I = |gamma_dot| d sqrt(rho / sigma)), which catches a
//! viscosity written in cP or a stress in kPa. Non-steady points are dropped (unless asked
//! otherwise), each with its reason.
use crate::{FitError, Result};
use gsr::closure_file::{DroppedPoint, FitOptions};
use polars::prelude::*;
use std::path::{Path, PathBuf};

/// Columns a sweep file must have (shear-cell writes them all).
pub const REQUIRED: [&str; 14] = [
    "point_id",
    "eta_fl_pa_s",
    "sigma_measured_pa",
    "shear_rate_1_s",
    "inertial_number",
    "viscous_number",
    "mu_eff",
    "mu_eff_stderr",
    "phi",
    "phi_stderr",
    "steady",
    "diameter_mean_m",
    "density_kg_m3",
    "strain",
];

/// Relative tolerance of the I and J consistency checks: both are written with 17
/// significant digits from the same doubles, so only a units slip can exceed it.
const CONSISTENCY_RTOL: f64 = 1e-6;

#[derive(Debug, Clone, PartialEq)]
pub struct DataPoint {
    /// Index into [`SweepData::files`].
    pub file: usize,
    pub point_id: String,
    pub eta_fl_pa_s: f64,
    pub inertial_number: f64,
    pub viscous_number: f64,
    pub mu_eff: f64,
    pub mu_eff_stderr: f64,
    pub phi: f64,
    pub phi_stderr: f64,
}

impl DataPoint {
    /// K = J + a I^2 (Eq. 7).
    pub fn k(&self, a: f64) -> f64 {
        gsr::numbers::k_number(self.viscous_number, self.inertial_number, a)
    }
    /// J / I^2, the ratio that labels a family of points (0 for dry points).
    pub fn ratio(&self) -> f64 {
        self.viscous_number / self.inertial_number.powi(2)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct DataFile {
    pub path: PathBuf,
    pub sha256: String,
    pub rows: usize,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct SweepData {
    pub files: Vec<DataFile>,
    pub points: Vec<DataPoint>,
    pub dropped: Vec<DroppedPoint>,
}

fn bad(path: &Path, msg: impl Into<String>) -> FitError {
    FitError::Input {
        file: path.display().to_string(),
        message: msg.into(),
    }
}

fn floats(df: &DataFrame, path: &Path, name: &str) -> Result<Vec<f64>> {
    let col = df
        .column(name)
        .map_err(|_| bad(path, format!("missing column `{name}`")))?;
    let cast = col
        .cast(&DataType::Float64)
        .map_err(|e| bad(path, format!("column `{name}` is not numeric: {e}")))?;
    let ca = cast
        .f64()
        .map_err(|e| bad(path, format!("column `{name}`: {e}")))?;
    ca.iter()
        .enumerate()
        .map(|(row, v)| match v {
            Some(x) if x.is_finite() => Ok(x),
            Some(x) => Err(bad(
                path,
                format!("row {}: `{name}` = {x} is not finite", row + 1),
            )),
            None => Err(bad(
                path,
                format!("row {}: `{name}` is empty or not a number", row + 1),
            )),
        })
        .collect()
}

fn strings(df: &DataFrame, path: &Path, name: &str) -> Result<Vec<String>> {
    let col = df
        .column(name)
        .map_err(|_| bad(path, format!("missing column `{name}`")))?;
    let cast = col
        .cast(&DataType::String)
        .map_err(|e| bad(path, format!("column `{name}`: {e}")))?;
    let ca = cast
        .str()
        .map_err(|e| bad(path, format!("column `{name}`: {e}")))?;
    ca.iter()
        .enumerate()
        .map(|(row, v)| {
            v.map(str::to_string)
                .ok_or_else(|| bad(path, format!("row {}: `{name}` is empty", row + 1)))
        })
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= CONSISTENCY_RTOL * a.abs().max(b.abs())
}

/// Read and check one sweep file; append its points (steady, or all if `include_unsteady`).
fn read_one(path: &Path, index: usize, include_unsteady: bool, out: &mut SweepData) -> Result<()> {
    let bytes = std::fs::read(path).map_err(|e| bad(path, format!("cannot read: {e}")))?;
    let sha256 = stage::sha256_bytes(&bytes);
    let df = CsvReadOptions::default()
        .with_has_header(true)
        .with_infer_schema_length(None)
        .into_reader_with_file_handle(std::io::Cursor::new(bytes))
        .finish()
        .map_err(|e| bad(path, format!("not a readable CSV: {e}")))?;
    let names: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    if let Some(c) = names.iter().find(|n| n.ends_with("_cp")) {
        return Err(bad(
            path,
            format!("column `{c}` is in cP; sweep files are SI (convert to `eta_fl_pa_s`, 1 cP = 1e-3 Pa s)"),
        ));
    }
    let missing: Vec<&str> = REQUIRED
        .iter()
        .copied()
        .filter(|r| !names.iter().any(|n| n == r))
        .collect();
    if !missing.is_empty() {
        return Err(bad(
            path,
            format!("missing columns: {}", missing.join(", ")),
        ));
    }
    let ids = strings(&df, path, "point_id")?;
    let steady = strings(&df, path, "steady")?;
    let f = |n: &str| floats(&df, path, n);
    let (eta, sigma, rate) = (
        f("eta_fl_pa_s")?,
        f("sigma_measured_pa")?,
        f("shear_rate_1_s")?,
    );
    let (i_num, j_num) = (f("inertial_number")?, f("viscous_number")?);
    let (mu, mu_se, phi, phi_se) = (
        f("mu_eff")?,
        f("mu_eff_stderr")?,
        f("phi")?,
        f("phi_stderr")?,
    );
    let (d, rho) = (f("diameter_mean_m")?, f("density_kg_m3")?);
    for row in 0..df.height() {
        let at = |m: String| bad(path, format!("row {} (`{}`): {m}", row + 1, ids[row]));
        if eta[row] < 0.0 {
            return Err(at(format!("`eta_fl_pa_s` = {} must be >= 0", eta[row])));
        }
        for (v, n) in [
            (sigma[row], "sigma_measured_pa"),
            (i_num[row], "inertial_number"),
            (mu_se[row], "mu_eff_stderr"),
            (phi_se[row], "phi_stderr"),
            (d[row], "diameter_mean_m"),
            (rho[row], "density_kg_m3"),
        ] {
            if v <= 0.0 {
                return Err(at(format!("`{n}` = {v} must be > 0")));
            }
        }
        if !(phi[row] > 0.0 && phi[row] < 1.0) {
            return Err(at(format!("`phi` = {} must be in (0, 1)", phi[row])));
        }
        let j_check = eta[row] * rate[row].abs() / sigma[row];
        if !close(j_num[row], j_check) {
            return Err(at(format!(
                "viscous_number {} != eta_fl_pa_s |shear_rate_1_s| / sigma_measured_pa = {j_check}: a unit slip (cP? kPa?)",
                j_num[row]
            )));
        }
        let i_check = rate[row].abs() * d[row] * (rho[row] / sigma[row]).sqrt();
        if !close(i_num[row], i_check) {
            return Err(at(format!(
                "inertial_number {} != |shear_rate_1_s| d sqrt(rho / sigma) = {i_check}: a unit slip?",
                i_num[row]
            )));
        }
        let is_steady = match steady[row].as_str() {
            "true" => true,
            "false" => false,
            s => return Err(at(format!("`steady` must be true or false, got `{s}`"))),
        };
        // A negative stress ratio is a failed measurement (the cell never reached a steady
        // shear), not a malformed file: dropped with its reason whatever the options.
        if mu[row] < 0.0 {
            out.dropped.push(DroppedPoint {
                file: path.display().to_string(),
                point_id: ids[row].clone(),
                fits: "all".into(),
                reason: format!("mu_eff = {} < 0: not a steady shear measurement", mu[row]),
            });
            continue;
        }
        if !is_steady && !include_unsteady {
            out.dropped.push(DroppedPoint {
                file: path.display().to_string(),
                point_id: ids[row].clone(),
                fits: "all".into(),
                reason: "flagged not steady by shear-cell (drift across the window or walls out of balance)".into(),
            });
            continue;
        }
        out.points.push(DataPoint {
            file: index,
            point_id: ids[row].clone(),
            eta_fl_pa_s: eta[row],
            inertial_number: i_num[row],
            viscous_number: j_num[row],
            mu_eff: mu[row],
            mu_eff_stderr: mu_se[row],
            phi: phi[row],
            phi_stderr: phi_se[row],
        });
    }
    out.files.push(DataFile {
        path: path.to_path_buf(),
        sha256,
        rows: df.height(),
    });
    Ok(())
}

/// Read every file; refuse an empty selection.
pub fn read_sweeps(paths: &[PathBuf], opts: &FitOptions) -> Result<SweepData> {
    if paths.is_empty() {
        return Err(FitError::Refused(
            "no sweep file given (--sweep FILE...)".into(),
        ));
    }
    let mut out = SweepData::default();
    for (k, p) in paths.iter().enumerate() {
        read_one(p, k, opts.include_unsteady, &mut out)?;
    }
    // The fit range, in K with the fixed a.
    let (lo, hi) = (
        opts.k_min.unwrap_or(0.0),
        opts.k_max.unwrap_or(f64::INFINITY),
    );
    let (keep, outside): (Vec<DataPoint>, Vec<DataPoint>) = std::mem::take(&mut out.points)
        .into_iter()
        .partition(|p| (lo..=hi).contains(&p.k(opts.a_fixed)));
    out.points = keep;
    for p in outside {
        out.dropped.push(DroppedPoint {
            file: out.files[p.file].path.display().to_string(),
            point_id: p.point_id.clone(),
            fits: "all".into(),
            reason: format!(
                "K = {:.4e} outside the fit range [{lo:e}, {hi:e}]",
                p.k(opts.a_fixed)
            ),
        });
    }
    Ok(out)
}
