//! The compactor's provenance files, one type each, written and read through
//! `stage::provenance` (schema, origin, one writer and reader). Key names are the files'
//! keys; a change of them bumps `stage::provenance::PROVENANCE_SCHEMA`. A leaf: it imports
//! only the config's types (the study's own provenance is in `study.rs`, beside its spec).
use crate::closure_range::ClosureRange;
use crate::config::{Binder, Levers, Regime};
use serde::{Deserialize, Serialize};
use stage::provenance::Origin;
use std::collections::BTreeMap;

/// SHA-256 per file name.
pub type Hashes = BTreeMap<String, String>;

/// What a binder's run was made from: shared by the rows-so-far file and the curve's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunIdentity {
    pub engine_version: String,
    pub model_version: u32,
    pub config_file: String,
    pub config_sha256: String,
    pub preset: Option<String>,
    pub seed: u64,
    pub binder: Binder,
    /// The binder whose coating filled the mould (`coarse.levers.filling_binder`).
    pub filling_binder: Binder,
    pub levers: Levers,
    pub closure_content_sha256: String,
    pub input_sha256: String,
}

/// `DIR/BINDER/partial.provenance.json`: the rows so far of a running or killed run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartialProvenance {
    #[serde(flatten)]
    pub origin: Origin,
    #[serde(flatten)]
    pub identity: RunIdentity,
    pub what: String,
}

/// Where the filling came from.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FillingRecord {
    pub key_sha256: String,
    pub source: String,
}

/// The mix as the run used it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MixRecord {
    pub fam_solid_fraction: f64,
    pub fine_diameter_m: f64,
    pub coating_thickness_m: f64,
    pub thin_film_thickness_m: f64,
    pub lubrication_scales: crate::mix::LubricationScales,
    pub h_min_m: f64,
    pub h_max_m: f64,
    pub wall_h_max_m: f64,
    pub fam_to_coarse_volume: f64,
}

/// The lubrication shear-rate ceilings the run applied (None: none needed).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CeilingRecord {
    pub filling: Option<f64>,
    pub compaction: Option<f64>,
}

/// `DIR/BINDER.provenance.json`: a finished binder's curve.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BinderProvenance {
    #[serde(flatten)]
    pub origin: Origin,
    #[serde(flatten)]
    pub identity: RunIdentity,
    pub filling: FillingRecord,
    pub closure_file: String,
    pub closure_file_sha256: String,
    pub regime: Regime,
    pub closure_range: ClosureRange,
    pub mix: MixRecord,
    /// The definition of the density column.
    pub density: String,
    /// [min, max] over the gyrations of each regime probe (None where never measured).
    pub measured_regime: BTreeMap<String, Option<[f64; 2]>>,
    pub particles: usize,
    pub coarse_volume_m3: f64,
    pub dt_s: f64,
    pub fill_dt_s: f64,
    pub steps: u64,
    pub fill_time_s: f64,
    pub lubrication_shear_rate_ceiling_1_s: CeilingRecord,
    pub csv_sha256: String,
}

/// `DIR/summary.provenance.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SummaryProvenance {
    #[serde(flatten)]
    pub origin: Origin,
    pub curves_sha256: Hashes,
    pub summary_csv_sha256: String,
    pub slope: String,
}

/// The trend's and the pairs' CSVs (`viscosity_trend.provenance.json`, ...).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrendProvenance {
    #[serde(flatten)]
    pub origin: Origin,
    pub summary_csv_sha256: String,
    pub csv_sha256: String,
    pub paper_finding: String,
    pub method: String,
}

/// A figure: what it was drawn from (curves or the summary) and its own hash.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FigureProvenance {
    #[serde(flatten)]
    pub origin: Origin,
    pub input_sha256: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curves_sha256: Option<Hashes>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary_csv_sha256: Option<String>,
    pub png_sha256: String,
}

/// The keys a run or a summary is skipped by (read with `stage::provenance::recorded`, from
/// a file of any schema).
#[derive(Debug, Clone, Deserialize)]
pub struct Recorded {
    pub input_sha256: Option<String>,
    pub summary_csv_sha256: Option<String>,
    pub curves_sha256: Option<Hashes>,
}
