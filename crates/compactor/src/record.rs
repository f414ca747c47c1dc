//! The compactor's records, a leaf of the crate (it imports only `config`'s types): one row
//! of a binder's curve (`GyrationRow`) and its CSV, what a run was asked for
//! (`RunOptions`, the filling it shares), its input hash, and the provenance checks that
//! decide whether an output is current. The orchestration (`outputs`), the runs (`run`),
//! the summaries and the study read and write through these.
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use stage::sha256_bytes;
use std::path::Path;

/// One row of `<binder>.csv`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct GyrationRow {
    pub gyration: u32,
    pub time_s: f64,
    /// Plate gap along the mould's axis.
    pub height_m: f64,
    /// Coarse solid volume over the specimen's volume (pi R^2 H / cos(angle)). The FAM has
    /// no volume in this model, so there is no %Gmm (issue 39).
    pub phi_coarse: f64,
    /// Mean over the gyration of the bottom plate's contact force / mould area.
    pub plate_pressure_pa: f64,
    /// Mean overlap / mean diameter of the pairs in contact, at the end of the gyration.
    pub mean_overlap_fraction: f64,
    pub contacts_per_particle: f64,
    /// Bulk shear rate |d v_h / dz| (mean of the gyration's samples, `probe::shear_rate`).
    pub shear_rate_1_s: f64,
    /// shear_rate x <d> sqrt(rho / plate pressure): the measured regime (levers applied).
    pub inertial_number: f64,
    /// Sum of |lubrication| over sum of |contact| pair forces (mean of the samples); empty
    /// when no pair touched.
    pub lubrication_to_contact_force: Option<f64>,
    /// Share of the lubricated pairs sheared above the viscosity's shear-rate ceiling (mean
    /// of the samples); empty without a ceiling. (Default: curves of model 4 lack it.)
    #[serde(default)]
    pub shear_rate_ceiling_pair_fraction: Option<f64>,
    /// What the ceiling changes: sum over pairs of |lubrication force without it - with it|
    /// over the sum of |contact force| (mean of the samples); empty without a ceiling.
    #[serde(default)]
    pub shear_rate_ceiling_force_change: Option<f64>,
    /// Median over the lubricated pairs of eta_fl's share of eta_1 (mean of the samples;
    /// `probe::coating_regime`).
    pub binder_share_median: Option<f64>,
    /// Median over the lubricated pairs of the coating's Stokes number rho D^2 gamma_dot /
    /// eta_1 in the run (mean of the samples); the physical system's is this / S^2.
    pub coating_stokes_number_median: Option<f64>,
    pub wall_s: f64,
}

/// What `compactor run` was asked for.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub preset: Option<String>,
    /// Closure file replacing `coarse.closure_file` (path from the working directory).
    pub closure: Option<std::path::PathBuf>,
    /// Only this binder (default: every one).
    pub binder: Option<String>,
    pub out: std::path::PathBuf,
    pub quiet: bool,
    /// Stop each binder after this many gyrations, as if killed (restart tests).
    pub stop_after_gyrations: Option<u32>,
    /// `coarse.seed` replaced (a study's seeds).
    pub seed: Option<u64>,
    /// Where fillings are shared (default with `levers.filling_binder`: OUT/fillings).
    pub filling_dir: Option<std::path::PathBuf>,
}

/// What a binder's run depends on, hashed: its checkpoint resumes, and its curve is current,
/// only while this is unchanged (`compactor status` checks the rows so far against it).
pub(crate) fn input_sha256(
    cfg: &crate::config::CoarseConfig,
    b: &crate::config::Binder,
    filling: Option<&crate::config::Binder>,
    closure_content_sha256: &str,
) -> String {
    let mut inputs = serde_json::json!({
        "code": crate::CODE_VERSION,
        "model": crate::MODEL_VERSION,
        "engine": dem::CODE_VERSION,
        "coarse": cfg,
        "binder": b,
        "closure_sha256": closure_content_sha256,
    });
    // Only when set, so that the runs without the lever keep their input hash.
    if let Some(f) = filling {
        inputs["filling_binder"] = serde_json::json!(f);
    }
    sha256_bytes(inputs.to_string().as_bytes())
}

/// A binder's rows from its CSV's bytes (`path` names it in the error).
pub(crate) fn parse_rows(bytes: &[u8], path: &Path) -> Result<Vec<GyrationRow>> {
    csv::Reader::from_reader(bytes)
        .deserialize()
        .collect::<std::result::Result<_, _>>()
        .with_context(|| format!("reading {}", path.display()))
}

/// A binder's rows as its CSV.
pub(crate) fn rows_csv(rows: &[GyrationRow]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// Where the run's filling is shared: the option's folder, else OUT/fillings for the binders
/// of a common filling (`levers.filling_binder`), else nowhere.
pub(crate) fn filling_dir(
    opts: &RunOptions,
    filling: Option<&crate::config::Binder>,
) -> Option<std::path::PathBuf> {
    opts.filling_dir
        .clone()
        .or_else(|| filling.map(|_| opts.out.join("fillings")))
}

/// The binder named by `coarse.levers.filling_binder` (None when unset).
pub(crate) fn filling_binder<'a>(
    levers: &crate::config::Levers,
    binders: &'a [crate::config::Binder],
) -> Result<Option<&'a crate::config::Binder>> {
    let Some(name) = &levers.filling_binder else {
        return Ok(None);
    };
    match binders.iter().find(|b| &b.name == name) {
        Some(b) => Ok(Some(b)),
        None => bail!(
            "coarse.levers.filling_binder = {name:?} names no [[binder]]; allowed: {}",
            binders
                .iter()
                .map(|b| format!("{:?}", b.name))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Whether `output` exists and the provenance file beside it records `input_sha256`: then
/// the output is current and is not rewritten.
pub(crate) fn unchanged(provenance: &Path, input_sha256: &str, output: &Path) -> bool {
    records_input(provenance, input_sha256) == Some(true) && output.exists()
}

/// Whether the provenance file records `input_sha256` (None: no readable provenance).
pub(crate) fn records_input(provenance: &Path, input_sha256: &str) -> Option<bool> {
    Some(recorded(provenance)?.input_sha256.as_deref() == Some(input_sha256))
}

/// Whether `path` holds `bytes` and the provenance file beside it records what `made_from`
/// checks (what the file was made from): then neither needs rewriting.
pub(crate) fn holds(
    path: &Path,
    bytes: &[u8],
    provenance: &Path,
    made_from: impl Fn(&crate::provenance::Recorded) -> bool,
) -> bool {
    std::fs::read(path).ok().as_deref() == Some(bytes)
        && recorded(provenance).is_some_and(|r| made_from(&r))
}

/// The skip keys of a provenance file (None: no readable provenance).
fn recorded(provenance: &Path) -> Option<crate::provenance::Recorded> {
    stage::provenance::recorded(provenance)
}
