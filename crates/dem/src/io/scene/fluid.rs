//! The `[fluid]` section: the coating's lubrication law (Eqs. 3-5) with its viscosity
//! source, gaps and shear-rate ceiling, checked field by field.
use super::{InputHashes, Scene};
use crate::engine::simulation::check_lubrication_every_steps;
use crate::error::{DemError, Result};
use crate::physics::lubrication::{
    ClosureViscosity, ConstantViscosity, LubricationLaw, ShearRateCeiling, Viscosity,
};

impl Scene {
    /// `fluid.lubrication_every_steps` (1 when unset or without a fluid), checked.
    pub(super) fn lubrication_every_steps(&self) -> Result<u32> {
        match self.fluid.as_ref().and_then(|f| f.lubrication_every_steps) {
            None => Ok(1),
            Some(k) => check_lubrication_every_steps(k)
                .map_err(|e| DemError::invalid("fluid.lubrication_every_steps", e)),
        }
    }

    /// The lubrication law of `[fluid]`, and the files it read.
    pub(super) fn lubrication(
        &self,
        mean_diameter: f64,
    ) -> Result<Option<(LubricationLaw, InputHashes)>> {
        let Some(f) = &self.fluid else {
            return Ok(None);
        };
        let mut inputs = Vec::new();
        let viscosity =
            match (f.viscosity_pa_s, &f.closure_file) {
                (Some(eta), None) => {
                    if !(eta.is_finite() && eta > 0.0) {
                        return Err(DemError::invalid(
                            "fluid.viscosity_pa_s",
                            format!("must be finite and > 0, got {eta}"),
                        ));
                    }
                    if f.coating.is_some() {
                        return Err(DemError::invalid(
                            "fluid.coating",
                            "only used with fluid.closure_file",
                        ));
                    }
                    Viscosity::Constant(ConstantViscosity { eta_pa_s: eta })
                }
                (None, Some(file)) => {
                    let path = self.base_dir.join(file);
                    let bytes = std::fs::read(&path).map_err(|e| DemError::io(&path, e))?;
                    let text = String::from_utf8_lossy(&bytes);
                    let cf = gsr::ClosureFile::from_toml(&text, &path.display().to_string())
                        .map_err(|e| DemError::invalid("fluid.closure_file", e.to_string()))?;
                    let coating = f.coating.ok_or_else(|| {
                        DemError::invalid("fluid.coating", "required with fluid.closure_file")
                    })?;
                    let closure = gsr::Closure::new(cf.parameters, coating)
                        .map_err(|e| DemError::invalid("fluid.coating", e.to_string()))?;
                    inputs.push((path.display().to_string(), stage::sha256_bytes(&bytes)));
                    Viscosity::Closure(ClosureViscosity {
                        closure,
                        mapping: f.eta_mapping,
                    })
                }
                _ => return Err(DemError::invalid(
                    "fluid",
                    "give exactly one of viscosity_pa_s (constant) or closure_file (with coating)",
                )),
            };
        let h_min = f.h_min_m.unwrap_or(0.1 * mean_diameter);
        let h_max = f.h_max_m.unwrap_or(mean_diameter);
        if !(h_min.is_finite() && h_min > 0.0) {
            return Err(DemError::invalid(
                "fluid.h_min_m",
                format!("must be > 0, got {h_min}"),
            ));
        }
        if !(h_max.is_finite() && h_max > h_min) {
            return Err(DemError::invalid(
                "fluid.h_max_m",
                format!("must exceed h_min_m = {h_min}, got {h_max}"),
            ));
        }
        let wall_h_max = f.wall_h_max_m.unwrap_or(h_max);
        if !(wall_h_max.is_finite() && wall_h_max > h_min) {
            return Err(DemError::invalid(
                "fluid.wall_h_max_m",
                format!("must exceed h_min_m = {h_min}, got {wall_h_max}"),
            ));
        }
        let max_shear_rate_1_s = match f.max_shear_rate_1_s {
            Some(ShearRateCeiling::Rate(c)) if !(c.is_finite() && c > 0.0) => {
                return Err(DemError::invalid(
                    "fluid.max_shear_rate_1_s",
                    format!("must be a rate > 0 (1/s) or \"contact_step\", got {c}"),
                ))
            }
            Some(ShearRateCeiling::Rate(c)) => Some(c),
            // Set at build, once the packing and the contact time step are known.
            Some(ShearRateCeiling::Rule(_)) | None => None,
        };
        Ok(Some((
            LubricationLaw {
                viscosity,
                h_min_m: h_min,
                h_max_m: h_max,
                wall_h_max_m: wall_h_max,
                log_coefficient: f.log_coefficient,
                max_shear_rate_1_s,
            },
            inputs,
        )))
    }
}
