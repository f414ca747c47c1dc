//! The closure file: one versioned TOML schema for fitted and transcribed closures.
//!
//! Every number the compactor uses comes from here, so the file carries the parameters
//! with their standard errors and covariance, the fit statistics, the validity ranges of
//! the data, and provenance. `content_sha256` is the SHA-256 of the file's canonical TOML
//! serialisation with that field empty: any edit that changes a value is detected at load
//! (comments and layout are free). A transcribed closure (the paper's Table 2) has no data
//! hashes and no statistics, and says so in `provenance.source`.
use crate::numbers::{inertial_number, k_number, viscous_number};
use crate::{GsrError, GsrParams, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

pub const SCHEMA: &str = "gsr-closure";
pub const SCHEMA_VERSION: u32 = 1;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Validity {
    pub k: Range,
    pub phi: Range,
    pub inertial_number: Range,
    pub viscous_number: Range,
    /// Where the ranges come from.
    pub basis: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Covariance {
    pub names: Vec<String>,
    pub matrix: Vec<Vec<f64>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitStatistics {
    pub points_used: u64,
    pub r_squared: f64,
    pub residual_rms: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Statistics {
    pub mu_eff: FitStatistics,
    pub phi: FitStatistics,
    pub f_phi: FitStatistics,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Regressed from shear-cell data by closure-fit.
    Fit,
    /// Typed in from a publication; nothing to re-hash or refit.
    Transcribed,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    pub source: Source,
    pub code_version: String,
    /// SHA-256 of each input data file, by file name.
    #[serde(default)]
    pub data_sha256: BTreeMap<String, String>,
    pub config_sha256: Option<String>,
    pub seed: Option<u64>,
    pub created_utc: String,
    pub note: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClosureFile {
    pub schema: String,
    pub schema_version: u32,
    pub parameters: GsrParams,
    /// Standard errors, one per parameter, under the parameters' names.
    pub standard_errors: Option<GsrParams>,
    pub covariance: Option<Covariance>,
    pub statistics: Option<Statistics>,
    pub validity: Validity,
    pub provenance: Provenance,
    /// How a fitted closure was made (absent in a transcribed one).
    pub fit: Option<FitRecord>,
    pub content_sha256: String,
}

/// How K is formed from the data: a fixed a (Eq. 7, 0.03 in the paper) or a fitted by the
/// best collapse of mu_eff and phi on K.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AMode {
    #[default]
    Fixed,
    Collapse,
}

/// The options of a fit, exactly as used, so that an audit can refit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitOptions {
    pub a_mode: AMode,
    /// a when `a_mode = "fixed"`; the starting value otherwise.
    pub a_fixed: f64,
    /// Keep points the shear cell flagged as not steady (default false: they are dropped).
    pub include_unsteady: bool,
    /// Bootstrap resamples for the confidence intervals (0: none).
    pub bootstrap_samples: u64,
    /// Seed of the bootstrap resampling.
    pub seed: u64,
    /// Fit range in K (computed with `a_fixed`): points outside are dropped, with reason.
    pub k_min: Option<f64>,
    pub k_max: Option<f64>,
    /// K_0 of Eq. 8 held at this value instead of fitted (only mu_1 and mu_2 are fitted;
    /// its standard error is recorded as 0). For data that never bend toward the plateau
    /// mu_2, where K_0 is not identifiable (closure-fit refuses the three-parameter fit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_0_held: Option<f64>,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            a_mode: AMode::Fixed,
            a_fixed: 0.03,
            include_unsteady: false,
            bootstrap_samples: 0,
            seed: 1,
            k_min: None,
            k_max: None,
            k_0_held: None,
        }
    }
}

/// A data row left out of the fit, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DroppedPoint {
    pub file: String,
    pub point_id: String,
    /// Which fits it was left out of (`all`, or `eq10`).
    pub fits: String,
    pub reason: String,
}

/// Convergence record of one regression.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Convergence {
    pub equation: String,
    pub solver: String,
    pub iterations: u64,
    pub termination: String,
    pub chi2: f64,
    pub degrees_of_freedom: u64,
    pub chi2_reduced: f64,
    /// |grad chi2| at the optimum relative to chi2 (the convergence check).
    pub relative_gradient: f64,
}

/// Percentile bootstrap intervals (2.5 % and 97.5 %).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bootstrap {
    pub samples: u64,
    pub failed: u64,
    pub ci95_low: GsrParams,
    pub ci95_high: GsrParams,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitRecord {
    pub options: FitOptions,
    pub dropped: Vec<DroppedPoint>,
    pub convergence: Vec<Convergence>,
    pub bootstrap: Option<Bootstrap>,
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The non-blank, non-comment lines of the `[parameters]` table, trimmed.
fn parameter_lines(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        let t = line.split('#').next().unwrap_or("").trim();
        if t.starts_with('[') {
            inside = t == "[parameters]";
            continue;
        }
        if inside && !t.is_empty() {
            out.push(t.split_whitespace().collect::<Vec<_>>().join(" "));
        }
    }
    out
}

impl ClosureFile {
    /// SHA-256 of the canonical serialisation with `content_sha256` empty.
    pub fn compute_hash(&self) -> String {
        let mut c = self.clone();
        c.content_sha256 = String::new();
        sha256_hex(toml::to_string(&c).expect("closure serialises").as_bytes())
    }

    /// Fill in the content hash (call after every change).
    pub fn seal(mut self) -> Self {
        self.content_sha256 = self.compute_hash();
        self
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("closure serialises")
    }

    /// Parse, validate everything and check the content hash. `path` is for messages.
    pub fn from_toml(text: &str, path: &str) -> Result<Self> {
        let c: ClosureFile = toml::from_str(text).map_err(|e| GsrError::Parse {
            path: path.to_string(),
            message: e.to_string(),
        })?;
        c.validate()?;
        // Each value has exactly one canonical (shortest round-trip) spelling, so an edit of
        // the parameter block either changes a value (the hash catches it) or leaves a
        // non-canonical spelling of the same value (caught here).
        if parameter_lines(text) != parameter_lines(&c.to_toml()) {
            return Err(GsrError::Tampered {
                path: path.to_string(),
                recorded: c.content_sha256.clone(),
                computed: "parameter block not in the canonical form closure files are written in"
                    .into(),
            });
        }
        let computed = c.compute_hash();
        if computed != c.content_sha256 {
            return Err(GsrError::Tampered {
                path: path.to_string(),
                recorded: c.content_sha256.clone(),
                computed,
            });
        }
        Ok(c)
    }

    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| GsrError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Schema, finiteness and admissibility of every field.
    pub fn validate(&self) -> Result<()> {
        if self.schema != SCHEMA {
            return Err(GsrError::invalid(
                "schema",
                format!("must be `{SCHEMA}`, got `{}`", self.schema),
            ));
        }
        if self.schema_version != SCHEMA_VERSION {
            return Err(GsrError::invalid(
                "schema_version",
                format!(
                    "this build reads version {SCHEMA_VERSION}, got {}",
                    self.schema_version
                ),
            ));
        }
        self.parameters.validate("parameters")?;
        if let Some(e) = &self.standard_errors {
            for (v, n) in e.named() {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(GsrError::invalid(
                        format!("standard_errors.{n}"),
                        format!("must be finite and >= 0, got {v}"),
                    ));
                }
            }
        }
        if let Some(c) = &self.covariance {
            let n = c.names.len();
            if c.matrix.len() != n || c.matrix.iter().any(|r| r.len() != n) {
                return Err(GsrError::invalid(
                    "covariance.matrix",
                    format!("must be {n} x {n} (one row per name)"),
                ));
            }
            if c.matrix.iter().flatten().any(|v| !v.is_finite()) {
                return Err(GsrError::invalid("covariance.matrix", "must be finite"));
            }
        }
        if let Some(s) = &self.statistics {
            for (f, n) in [(&s.mu_eff, "mu_eff"), (&s.phi, "phi"), (&s.f_phi, "f_phi")] {
                if !(f.r_squared.is_finite()
                    && f.r_squared <= 1.0
                    && f.residual_rms.is_finite()
                    && f.residual_rms >= 0.0)
                {
                    return Err(GsrError::invalid(
                        format!("statistics.{n}"),
                        "r_squared must be <= 1 and residual_rms >= 0, finite",
                    ));
                }
            }
        }
        let v = &self.validity;
        for (r, n) in [
            (&v.k, "k"),
            (&v.phi, "phi"),
            (&v.inertial_number, "inertial_number"),
            (&v.viscous_number, "viscous_number"),
        ] {
            if !(r.min.is_finite() && r.max.is_finite() && r.min >= 0.0 && r.max >= r.min) {
                return Err(GsrError::invalid(
                    format!("validity.{n}"),
                    format!("need 0 <= min <= max, got {} .. {}", r.min, r.max),
                ));
            }
        }
        if self.provenance.source == Source::Fit {
            if self.provenance.data_sha256.is_empty() {
                return Err(GsrError::invalid(
                    "provenance.data_sha256",
                    "a fitted closure must name its data files",
                ));
            }
            if self.standard_errors.is_none() || self.statistics.is_none() || self.fit.is_none() {
                return Err(GsrError::invalid(
                    "standard_errors",
                    "a fitted closure must carry standard errors, statistics and its [fit] record",
                ));
            }
        }
        Ok(())
    }

    /// The paper's Table 2 and Eq. 10 values, transcribed. Validity ranges are those implied
    /// by Table 2's input ranges (eta_fl 1e-4..1e4 cP, sigma 100..500 Pa, gamma_dot
    /// 0.16..46 1/s, d = 1.25 mm, rho = 2650 kg/m^3): the paper gives no data points.
    pub fn paper_table2() -> Self {
        let p = GsrParams::paper_table2();
        let (d, rho) = (1.25e-3, 2650.0);
        let i_min = inertial_number(0.16, d, rho, 500.0).unwrap();
        let i_max = inertial_number(46.0, d, rho, 100.0).unwrap();
        let j_min = viscous_number(1e-7, 0.16, 500.0).unwrap();
        let j_max = viscous_number(10.0, 46.0, 100.0).unwrap();
        let (k_min, k_max) = (k_number(j_min, i_min, p.a), k_number(j_max, i_max, p.a));
        ClosureFile {
            schema: SCHEMA.into(),
            schema_version: SCHEMA_VERSION,
            parameters: p,
            standard_errors: None,
            covariance: None,
            statistics: None,
            validity: Validity {
                k: Range { min: k_min, max: k_max },
                phi: Range {
                    min: p.phi_of_k(k_max),
                    max: p.phi_of_k(k_min),
                },
                inertial_number: Range { min: i_min, max: i_max },
                viscous_number: Range { min: j_min, max: j_max },
                basis: "implied by the input ranges of the paper's Table 2 (eta_fl 1e-4..1e4 cP, sigma 100..500 Pa, \
                        gamma_dot 0.16..46 1/s, d = 1.25 mm, rho = 2650 kg/m^3); the paper publishes no data points"
                    .into(),
            },
            fit: None,
            provenance: Provenance {
                source: Source::Transcribed,
                code_version: concat!("gsr ", env!("CARGO_PKG_VERSION")).into(),
                data_sha256: BTreeMap::new(),
                config_sha256: None,
                seed: None,
                created_utc: "2026-12-13T00:00:00Z".into(),
                note: "Transcribed from the paper: Table 2 (mu_1, mu_2, K_0, phi_m, b) with a = 0.03 (Sec. 2.2) and \
                       Eq. 10 (n = 5/2, A = 26). No standard errors were published."
                    .into(),
            },
            content_sha256: String::new(),
        }
        .seal()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_reference_matches_the_transcription() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reference/paper-table2.toml");
        let shipped = ClosureFile::load(&path).unwrap_or_else(|e| {
            panic!("{e}\nregenerate with: cargo run -p gsr --example paper_table2 > reference/paper-table2.toml")
        });
        assert_eq!(shipped, ClosureFile::paper_table2());
    }

    #[test]
    fn edit_is_detected_and_named() {
        let text = ClosureFile::paper_table2()
            .to_toml()
            .replace("phi_m = 0.62", "phi_m = 0.63");
        let e = ClosureFile::from_toml(&text, "x.toml").unwrap_err();
        assert!(matches!(e, GsrError::Tampered { .. }), "{e}");
    }

    #[test]
    fn invalid_values_name_their_field() {
        let mut c = ClosureFile::paper_table2();
        c.parameters.b = -1.0;
        let text = c.seal().to_toml();
        let e = ClosureFile::from_toml(&text, "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("parameters.b"), "{e}");
        let text = ClosureFile::paper_table2()
            .to_toml()
            .replace("schema_version = 1", "schema_version = 7");
        assert!(ClosureFile::from_toml(&text, "x")
            .unwrap_err()
            .to_string()
            .contains("schema_version"));
    }
}
