//! Fit options: the optional `[fit]` section of a config (`--config pipeline.toml`), then
//! command-line overrides. Unknown keys are refused by name.
use crate::{FitError, Result};
use gsr::closure_file::{AMode, FitOptions};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitSection {
    /// `"fixed"` (default) or `"collapse"`.
    pub a_mode: Option<AMode>,
    /// a of Eq. 7 when fixed (default 0.03, paper Sec. 2.2); with `collapse` it is only
    /// used for the K-range check and a is searched in `fit::A_RANGE`.
    pub a: Option<f64>,
    pub include_unsteady: Option<bool>,
    pub bootstrap_samples: Option<u64>,
    pub seed: Option<u64>,
    /// Fit range in K = J + a I^2 (with the fixed a); points outside are dropped.
    pub k_min: Option<f64>,
    pub k_max: Option<f64>,
    /// Hold K_0 of Eq. 8 at this value (fit mu_1 and mu_2 only): for data that do not
    /// reach the plateau mu_2, where K_0 is not identifiable.
    pub k_0_held: Option<f64>,
}

#[derive(Debug, Deserialize)]
struct ConfigFile {
    fit: Option<FitSection>,
    // Other sections belong to other stages.
    #[serde(flatten)]
    _rest: toml::Table,
}

impl FitSection {
    /// The `[fit]` section of `path` (absent section: all defaults).
    pub fn from_config(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| FitError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The `[fit]` section of a config's text; `origin` names it in messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        // The whole message: its excerpt of the document shows the offending key.
        let c: ConfigFile = toml::from_str(text)
            .map_err(|e| FitError::Refused(format!("config {origin}: [fit]: {e}")))?;
        Ok(c.fit.unwrap_or_default())
    }

    /// Later values win.
    pub fn overridden_by(self, o: FitSection) -> FitSection {
        FitSection {
            a_mode: o.a_mode.or(self.a_mode),
            a: o.a.or(self.a),
            include_unsteady: o.include_unsteady.or(self.include_unsteady),
            bootstrap_samples: o.bootstrap_samples.or(self.bootstrap_samples),
            seed: o.seed.or(self.seed),
            k_min: o.k_min.or(self.k_min),
            k_max: o.k_max.or(self.k_max),
            k_0_held: o.k_0_held.or(self.k_0_held),
        }
    }

    /// Resolve against the defaults and check ranges, naming the field.
    pub fn resolve(&self) -> Result<FitOptions> {
        let d = FitOptions::default();
        let o = FitOptions {
            a_mode: self.a_mode.unwrap_or(d.a_mode),
            a_fixed: self.a.unwrap_or(d.a_fixed),
            include_unsteady: self.include_unsteady.unwrap_or(d.include_unsteady),
            bootstrap_samples: self.bootstrap_samples.unwrap_or(d.bootstrap_samples),
            seed: self.seed.unwrap_or(d.seed),
            k_min: self.k_min,
            k_max: self.k_max,
            k_0_held: self.k_0_held,
        };
        for (v, n) in [
            (o.k_min, "fit.k_min"),
            (o.k_max, "fit.k_max"),
            (o.k_0_held, "fit.k_0_held"),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(FitError::Refused(format!(
                        "{n} = {v} must be finite and > 0"
                    )));
                }
            }
        }
        if let (Some(lo), Some(hi)) = (o.k_min, o.k_max) {
            if lo >= hi {
                return Err(FitError::Refused(format!(
                    "fit.k_min = {lo} must be < fit.k_max = {hi}"
                )));
            }
        }
        if !(o.a_fixed.is_finite() && o.a_fixed >= 0.0 && o.a_fixed <= 10.0) {
            return Err(FitError::Refused(format!(
                "fit.a = {} must be in [0, 10]",
                o.a_fixed
            )));
        }
        if o.bootstrap_samples > 100_000 {
            return Err(FitError::Refused(format!(
                "fit.bootstrap_samples = {} must be <= 100000",
                o.bootstrap_samples
            )));
        }
        Ok(o)
    }
}
