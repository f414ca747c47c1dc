//! The `[fine]` section of `pipeline.toml`: the cell, the measurement windows and the sweep.
//!
//! A sweep point is either a physical triple (eta_fl, sigma, v_wall) as in the paper's
//! Table 2, or a target (I, J) from which [`resolve`] picks the cheapest physical
//! parameters (see there). Presets (`[fine.preset.NAME]`) override any key of `[fine]`.
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FineConfig {
    #[serde(default = "default_name")]
    pub name: String,
    #[serde(default = "one")]
    pub seed: u64,
    /// Free (sheared) spheres.
    pub particle_count: usize,
    /// Diameters uniform in mean +- half_range (paper: 1.25 +- 0.25 mm).
    #[serde(default = "d_mean")]
    pub diameter_mean_m: f64,
    #[serde(default = "d_half")]
    pub diameter_half_range_m: f64,
    /// Gap between the rough walls, in mean diameters.
    #[serde(default = "gap")]
    pub gap_diameters: f64,
    #[serde(default = "half")]
    pub restitution: f64,
    #[serde(default = "mu")]
    pub friction: f64,
    #[serde(default = "rho")]
    pub density_kg_m3: f64,
    /// Material modulus (Table 1); the stiffness lever may lower it.
    #[serde(default = "e_granite")]
    pub youngs_modulus_pa: f64,
    #[serde(default = "nu")]
    pub poisson_ratio: f64,
    /// Lever: allow E below the material value, down to stiffness_floor x sigma.
    #[serde(default = "yes")]
    pub reduce_stiffness: bool,
    /// Minimum stiffness number kappa = E / sigma.
    #[serde(default = "kappa")]
    pub stiffness_floor: f64,
    /// Largest allowed mean overlap / d, estimated as (sigma / E)^(2/3).
    #[serde(default = "overlap")]
    pub max_overlap_fraction: f64,
    /// sigma used for (I, J) targets that do not give one.
    #[serde(default = "sigma")]
    pub target_sigma_pa: f64,
    #[serde(default = "transient")]
    pub transient_strain: f64,
    /// Strain-adaptive transient (default 12: the slosh at I ~ 0.3 lasts about 8, and a
    /// window that fails there needs room for a second one): while the bulk phi still drifts or the two walls' stresses
    /// still differ (the packing's momentum changes) at the end of the transient window, the
    /// window is extended by 0.5, up to this strain (rules: `transient::TRANSIENT_PHI_DRIFT`).
    /// Viscous points (J >= 0.1) dilate for several units of strain and inertial ones
    /// (I ~ 0.4) slosh for about 8 (results/validation/). A measurement window that then
    /// fails the steady tests is also taken as transient and a new one started, as long as
    /// it starts within this strain. Equal to `transient_strain`: off (one fixed window).
    #[serde(default = "max_transient")]
    pub max_transient_strain: f64,
    /// Keep the slip control steering through the adaptive transient (gently: at most one
    /// correction per unit of strain, only when the bulk rate is more than 10 % off the
    /// target; crate::slip_control). Default false: the speed is frozen after the nominal
    /// transient, as in every run before this key existed (left out of the points' input
    /// hash when false, so those runs stay valid). For (I, J) targets whose packing keeps
    /// dilating after the nominal transient (K >= 0.3): without it, the K = 1 target of the
    /// validation cell ended at K = 0.52. Needs max_transient_strain > transient_strain.
    #[serde(default, skip_serializing_if = "is_false")]
    pub rate_control_adaptive: bool,
    #[serde(default = "measure")]
    pub measure_strain: f64,
    #[serde(default = "blocks")]
    pub blocks: usize,
    #[serde(default = "samples")]
    pub samples_per_strain: usize,
    #[serde(default = "safety")]
    pub dt_safety: f64,
    #[serde(default)]
    pub point: Vec<PhysicalPoint>,
    #[serde(default)]
    pub target: Vec<TargetPoint>,
}

fn default_name() -> String {
    "default".into()
}
fn one() -> u64 {
    1
}
fn d_mean() -> f64 {
    1.25e-3
}
fn d_half() -> f64 {
    0.25e-3
}
fn gap() -> f64 {
    20.0
}
fn half() -> f64 {
    0.5
}
fn mu() -> f64 {
    0.1
}
fn rho() -> f64 {
    2650.0
}
fn e_granite() -> f64 {
    29e9
}
fn nu() -> f64 {
    0.2
}
fn yes() -> bool {
    true
}
fn is_false(b: &bool) -> bool {
    !*b
}
fn kappa() -> f64 {
    1e4
}
fn overlap() -> f64 {
    0.005
}
fn sigma() -> f64 {
    100.0
}
fn transient() -> f64 {
    0.5
}
fn max_transient() -> f64 {
    12.0
}
fn measure() -> f64 {
    1.0
}
fn blocks() -> usize {
    5
}
fn samples() -> usize {
    50
}
fn safety() -> f64 {
    0.2
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicalPoint {
    pub id: Option<String>,
    pub eta_fl_pa_s: f64,
    pub sigma_pa: f64,
    pub v_wall_m_s: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetPoint {
    pub id: Option<String>,
    pub inertial_number: f64,
    pub viscous_number: f64,
    pub sigma_pa: Option<f64>,
}

/// A point ready to run: physical parameters and the levers used to reach them.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ResolvedPoint {
    pub point_id: String,
    pub eta_fl_pa_s: f64,
    pub sigma_pa: f64,
    pub v_wall_m_s: f64,
    /// Modulus simulated (lever: below the material's when reduced).
    pub youngs_modulus_pa: f64,
    /// Targets, when the point was given as (I, J).
    pub target_inertial_number: Option<f64>,
    pub target_viscous_number: Option<f64>,
}

/// Largest `fine.particle_count` (see [`FineConfig::validate`]).
pub const MAX_PARTICLE_COUNT: usize = 50_000;

/// Parse `[fine]` of a pipeline config, applying `preset` if given.
pub fn load(text: &str, preset: Option<&str>) -> Result<FineConfig> {
    let doc: toml::Table = toml::from_str(text).context("pipeline config is not valid TOML")?;
    let Some(fine) = doc.get("fine") else {
        bail!("pipeline config has no [fine] section");
    };
    let mut fine = fine.as_table().context("[fine] must be a table")?.clone();
    let presets = fine.remove("preset");
    if let Some(name) = preset {
        let p = presets
            .as_ref()
            .and_then(|p| p.get(name))
            .with_context(|| format!("no [fine.preset.{name}] in the config"))?;
        // Named by its key (the fuzzer found `quick = nan` refused without one).
        let table = p.as_table().with_context(|| {
            format!(
                "fine.preset.{name} must be a table ([fine.preset.{name}]), got a {}",
                p.type_str()
            )
        })?;
        for (k, v) in table {
            fine.insert(k.clone(), v.clone());
        }
    }
    let cfg: FineConfig = toml::Value::Table(fine)
        .try_into()
        .map_err(|e| anyhow::anyhow!("[fine]: {e}"))?;
    cfg.validate()?;
    Ok(cfg)
}

impl FineConfig {
    pub fn validate(&self) -> Result<()> {
        let pos = |v: f64, f: &str| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bail!("fine.{f} must be finite and > 0, got {v}")
            }
        };
        // The upper bound: the rough-wall builder (cell.rs, ClearanceMap) is quadratic in
        // the cell's area, so planning takes ~0.2 s per point at 2,000 spheres, 1.6 s at
        // 8,000 and about a minute at 50,000; beyond, plan and run would spend hours before
        // the first step (found by the parser fuzzer). A local builder lifts it, at the cost
        // of new wall geometries, i.e. a model-version bump.
        if !(50..=MAX_PARTICLE_COUNT).contains(&self.particle_count) {
            bail!(
                "fine.particle_count must be in [50, {MAX_PARTICLE_COUNT}], got {}",
                self.particle_count
            );
        }
        // A bound, not only > 0: the cell's volumes go as count x d^3, which overflows for
        // a finite d near 1e100 (the fuzzer's 1e300 reached the wall builder as an
        // infinite cell and indexed out of bounds). [1 um, 1 m] is wider than any fine
        // aggregate (FAM spheres are below 2.36 mm) and keeps every derived length finite
        // (with particle_count <= 50,000 and gap_diameters >= 5), so geometry() needs no
        // check of its own.
        let d = self.diameter_mean_m;
        if !(1e-6..=1.0).contains(&d) {
            bail!("fine.diameter_mean_m must be in [1e-6, 1] m, got {d}");
        }
        if !(self.diameter_half_range_m >= 0.0 && self.diameter_half_range_m < self.diameter_mean_m)
        {
            bail!(
                "fine.diameter_half_range_m must be in [0, diameter_mean_m), got {}",
                self.diameter_half_range_m
            );
        }
        if self.gap_diameters.is_nan() || self.gap_diameters < 5.0 {
            bail!(
                "fine.gap_diameters must be >= 5, got {}",
                self.gap_diameters
            );
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            bail!(
                "fine.restitution must be in (0, 1], got {}",
                self.restitution
            );
        }
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            bail!("fine.friction must be >= 0, got {}", self.friction);
        }
        pos(self.density_kg_m3, "density_kg_m3")?;
        pos(self.youngs_modulus_pa, "youngs_modulus_pa")?;
        pos(self.stiffness_floor, "stiffness_floor")?;
        pos(self.max_overlap_fraction, "max_overlap_fraction")?;
        pos(self.target_sigma_pa, "target_sigma_pa")?;
        pos(self.transient_strain, "transient_strain")?;
        pos(self.measure_strain, "measure_strain")?;
        let m = self.max_transient_strain;
        if !(m.is_finite() && m >= self.transient_strain) {
            bail!(
                "fine.max_transient_strain must be finite and >= transient_strain = {} (equal: \
                 no adaptive transient), got {m}",
                self.transient_strain
            );
        }
        if self.rate_control_adaptive && m <= self.transient_strain {
            bail!(
                "fine.rate_control_adaptive = true needs an adaptive transient: \
                 fine.max_transient_strain must be > transient_strain = {}, got {m}",
                self.transient_strain
            );
        }
        if self.blocks < 2 {
            bail!("fine.blocks must be >= 2, got {}", self.blocks);
        }
        if self.samples_per_strain < 4 {
            bail!(
                "fine.samples_per_strain must be >= 4, got {}",
                self.samples_per_strain
            );
        }
        if !(self.dt_safety > 0.0 && self.dt_safety <= 1.0) {
            bail!("fine.dt_safety must be in (0, 1], got {}", self.dt_safety);
        }
        if self.point.is_empty() && self.target.is_empty() {
            bail!("the sweep is empty: give [[fine.point]] or [[fine.target]] entries");
        }
        for (k, p) in self.point.iter().enumerate() {
            if !(p.eta_fl_pa_s.is_finite() && p.eta_fl_pa_s >= 0.0) {
                bail!(
                    "fine.point[{k}].eta_fl_pa_s must be >= 0, got {}",
                    p.eta_fl_pa_s
                );
            }
            pos(p.sigma_pa, &format!("point[{k}].sigma_pa"))?;
            pos(p.v_wall_m_s, &format!("point[{k}].v_wall_m_s"))?;
        }
        for (k, t) in self.target.iter().enumerate() {
            pos(t.inertial_number, &format!("target[{k}].inertial_number"))?;
            if !(t.viscous_number.is_finite() && t.viscous_number >= 0.0) {
                bail!(
                    "fine.target[{k}].viscous_number must be >= 0, got {}",
                    t.viscous_number
                );
            }
            if let Some(s) = t.sigma_pa {
                pos(s, &format!("target[{k}].sigma_pa"))?;
            }
        }
        Ok(())
    }

    /// Gap height of the cell, m.
    pub fn gap_m(&self) -> f64 {
        self.gap_diameters * self.diameter_mean_m
    }

    /// The stiffness lever: the smallest E allowed at sigma (largest time step), or the
    /// material E when reduction is off. Errors when even the material E breaks a bound.
    pub fn modulus_for(&self, sigma_pa: f64, field: &str) -> Result<f64> {
        if !self.reduce_stiffness {
            check_bounds(self, self.youngs_modulus_pa, sigma_pa, field)?;
            return Ok(self.youngs_modulus_pa);
        }
        // kappa >= floor and (sigma/E)^(2/3) <= max overlap  =>  E >= sigma / max^(3/2).
        let e =
            (self.stiffness_floor * sigma_pa).max(sigma_pa / self.max_overlap_fraction.powf(1.5));
        if e > self.youngs_modulus_pa {
            bail!(
                "{field}: sigma = {sigma_pa} Pa cannot be reached: the stiffness floor and overlap bound need \
                 E >= {e:.3e} Pa, above the material's {:.3e} Pa",
                self.youngs_modulus_pa
            );
        }
        Ok(e)
    }

    /// Every point of the sweep, resolved to physical parameters.
    pub fn resolve(&self) -> Result<Vec<ResolvedPoint>> {
        let mut out = Vec::new();
        for (k, p) in self.point.iter().enumerate() {
            let field = format!("fine.point[{k}]");
            out.push(ResolvedPoint {
                point_id: p.id.clone().unwrap_or_else(|| format!("p{k:02}")),
                eta_fl_pa_s: p.eta_fl_pa_s,
                sigma_pa: p.sigma_pa,
                v_wall_m_s: p.v_wall_m_s,
                youngs_modulus_pa: self.modulus_for(p.sigma_pa, &field)?,
                target_inertial_number: None,
                target_viscous_number: None,
            });
        }
        for (k, t) in self.target.iter().enumerate() {
            out.push(resolve_target(self, t, k)?);
        }
        let mut ids: Vec<&str> = out.iter().map(|p| p.point_id.as_str()).collect();
        ids.sort();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            bail!("two sweep points share the id `{}`", w[0]);
        }
        Ok(out)
    }
}

fn check_bounds(cfg: &FineConfig, e: f64, sigma: f64, field: &str) -> Result<()> {
    if e / sigma < cfg.stiffness_floor {
        bail!(
            "{field}: stiffness number E/sigma = {:.3e} is below fine.stiffness_floor = {:.3e}",
            e / sigma,
            cfg.stiffness_floor
        );
    }
    if (sigma / e).powf(2.0 / 3.0) > cfg.max_overlap_fraction {
        bail!("{field}: expected overlap (sigma/E)^(2/3) exceeds fine.max_overlap_fraction");
    }
    Ok(())
}

/// The cheapest parameters hitting (I, J): sigma as given (default `target_sigma_pa`); the
/// smallest E the stiffness floor and overlap bound allow (the largest time step);
/// gamma_dot = I / (d sqrt(rho/sigma)), hence v_wall = gamma_dot x gap; eta_fl = J sigma /
/// gamma_dot. The shortest physical time follows: the strain windows take strain / gamma_dot.
fn resolve_target(cfg: &FineConfig, t: &TargetPoint, k: usize) -> Result<ResolvedPoint> {
    let field = format!("fine.target[{k}]");
    let sigma = t.sigma_pa.unwrap_or(cfg.target_sigma_pa);
    let e = cfg.modulus_for(sigma, &field)?;
    let rate = t.inertial_number / (cfg.diameter_mean_m * (cfg.density_kg_m3 / sigma).sqrt());
    Ok(ResolvedPoint {
        point_id: t.id.clone().unwrap_or_else(|| format!("t{k:02}")),
        eta_fl_pa_s: t.viscous_number * sigma / rate,
        sigma_pa: sigma,
        v_wall_m_s: rate * cfg.gap_m(),
        youngs_modulus_pa: e,
        target_inertial_number: Some(t.inertial_number),
        target_viscous_number: Some(t.viscous_number),
    })
}
