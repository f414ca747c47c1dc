//! The `[coarse]` and `[[binder]]` sections of `pipeline.toml` (issue 6). Units are in every
//! key; the gyration angle and rate are given in the units the standard uses (deg, rpm) and
//! converted here, at the edge.
use crate::mix::{MixDesign, MixSummary};
use anyhow::{bail, Context, Result};
use dem::engine::simulation::Simulation;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoarseConfig {
    #[serde(default = "default_name")]
    pub name: String,
    #[serde(default = "one")]
    pub seed: u64,
    /// Closure file (path relative to the config file): any valid one, e.g. the paper's
    /// transcribed Table 2 or the one `make fit` writes.
    pub closure_file: String,
    #[serde(default)]
    pub eta_mapping: gsr::EtaMapping,
    /// Mould inside diameter (AASHTO T 312: 150 mm, or 100 mm).
    #[serde(default = "mould")]
    pub mould_diameter_m: f64,
    /// External angle 1.25 deg (the original specification and the paper); the current
    /// specification's internal angle is 1.16 deg.
    #[serde(default = "angle")]
    pub gyration_angle_deg: f64,
    #[serde(default = "rpm")]
    pub gyration_rate_rpm: f64,
    #[serde(default = "pressure")]
    pub pressure_pa: f64,
    #[serde(default = "gyrations")]
    pub gyrations: u32,
    /// Mix mass of the specimen (coarse + FAM); about 4.7 kg for 150 x 115 mm.
    pub specimen_mass_kg: f64,
    pub mix: MixDesign,
    #[serde(default)]
    pub levers: Levers,
    #[serde(default = "restitution")]
    pub restitution: f64,
    #[serde(default = "friction")]
    pub friction: f64,
    /// Young's modulus of the aggregate (Table 1, granite) and of the steel mould.
    #[serde(default = "e_granite")]
    pub youngs_modulus_pa: f64,
    #[serde(default = "e_steel")]
    pub mould_youngs_modulus_pa: f64,
    #[serde(default = "safety")]
    pub dt_safety: f64,
    /// Filling ends when the kinetic energy falls below this fraction of M g <d>.
    #[serde(default = "settle")]
    pub settle_energy_fraction: f64,
    /// Gyrations over which the pressure is ramped up before the gyration starts.
    #[serde(default = "ramp")]
    pub ramp_gyrations: f64,
    /// Particle snapshots (VTK, ParaView) after filling and every this many gyrations
    /// (and after the last); 0: none.
    #[serde(default = "snapshots")]
    pub snapshot_every_gyrations: u32,
}

/// The scaling levers (DESIGN.md section 3), recorded in every output.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Levers {
    /// E used = youngs_modulus_pa / stiffness_reduction (and the mould's likewise).
    #[serde(default = "reduction")]
    pub stiffness_reduction: f64,
    /// Gyration rate used = gyration_rate_rpm x gyration_speedup S; the coating's
    /// viscosities follow `viscosity_time_scaling`.
    #[serde(default = "speedup")]
    pub gyration_speedup: f64,
    /// How the coating's viscosities follow the speed-up (`ViscosityTimeScaling`).
    #[serde(default)]
    pub viscosity_time_scaling: ViscosityTimeScaling,
    /// Bound on the nominal binder share of eta_1 (`Regime::nominal_binder_share`).
    #[serde(default = "binder_share")]
    pub min_binder_share: f64,
    /// Bound on the estimated mean overlap (p / E)^(2/3) as a fraction of d.
    #[serde(default = "overlap")]
    pub max_overlap_fraction: f64,
    /// Bound on the nominal inertial number angle x rate x <d> sqrt(rho / p).
    #[serde(default = "inertial")]
    pub max_inertial_number: f64,
    /// Run outside the bounds (recorded).
    #[serde(default)]
    pub force: bool,
    /// Shear-rate ceiling of the coating's viscosity (engine: `dem::physics::lubrication`):
    /// `"contact_step"` (default since model 5) sets it, on the loose column and again on
    /// the settled specimen, to the highest rate at which the explicit lubrication limit is
    /// not below the contact time step, so the time step is the contacts'; `"none"` evaluates
    /// Eqs. 12-13 at every pair's own rate and lowers the time step to the lubrication limit
    /// at the fill's impact speed (model 4, 4-15x more steps); a number is a fixed ceiling
    /// in 1/s. The share of lubricated pairs sheared above it is measured every gyration
    /// (`shear_rate_ceiling_pair_fraction`).
    #[serde(default)]
    pub lubrication_max_shear_rate_1_s: CeilingLever,
    /// The binder whose coating acts during the filling (a `[[binder]]` name), for every
    /// binder's run: each then compacts the same specimen, so that the difference between
    /// two binders' curves is the binder's effect on the gyrations alone, without the
    /// filling-to-filling scatter (which dominates single runs: README). Unset (default):
    /// each binder fills its own specimen. The filling binder's own run is unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filling_binder: Option<String>,
    /// Multiple time stepping of the coating during the gyrations (engine:
    /// `dem::engine::simulation::Simulation::lubrication_every_steps`): the lubrication
    /// between spheres acts every k-th step as k steps' impulse. 1 (default): every step.
    /// The filling always runs at 1, so fillings stay shared. Not a default until its
    /// error on the ensemble is measured (docs/performance.md).
    #[serde(default = "every_step", skip_serializing_if = "is_every_step")]
    pub lubrication_every_steps: u32,
    /// The gyrations' time step as this fraction of the contact limits (min of the Rayleigh
    /// and Hertz limits of the smallest sphere at the mould's impact speed), in (0, 1]; the
    /// settled specimen's lubrication limit still caps it. Unset (default): the filling's
    /// time step (`[time] dt_safety` 0.2 of the same limits). A numerical lever: its error
    /// on the ensemble is in docs/performance.md.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyration_dt_safety: Option<f64>,
}

impl Levers {
    /// The gyrations' contact time step under `gyration_dt_safety` for the specimen in
    /// `sim` at impact speed `v` (None: the lever is unset, the filling's step is kept).
    pub fn gyration_contact_step(&self, sim: &Simulation, v: f64) -> Option<f64> {
        let s = self.gyration_dt_safety?;
        let lim = dem::engine::timestep::limits(&sim.particles, &sim.materials, &sim.pair_table, v);
        // Never above the engine's hard contact limit (the Hertz limit halved for damped
        // contacts in a packing), which a safety near 1 would pass.
        Some((s * lim.rayleigh_s.min(lim.hertz_s)).min(lim.limit_s()))
    }
}

fn every_step() -> u32 {
    1
}
fn is_every_step(k: &u32) -> bool {
    *k == 1
}

/// `coarse.levers.viscosity_time_scaling`: what the gyration speed-up S does to the coating.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ViscosityTimeScaling {
    /// eta_sim(gamma_dot) = eta(gamma_dot / S) / S (model 7): eta_fl / S and the inertial
    /// term / S^2, so every lubrication force is the same function of the physical state
    /// (`gsr::closure`). The filling, which gravity drives in physical time, uses S = 1.
    #[default]
    Similarity,
    /// eta_fl / S alone, filling included (models 1-6): keeps J, inflates the inertial
    /// term S^2-fold and dilutes the binder's share of eta_1; kept to compare with them.
    EtaFlOnly,
}

/// `coarse.levers.lubrication_max_shear_rate_1_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "\"contact_step\", \"none\" or a shear rate in 1/s (> 0)"
)]
pub enum CeilingLever {
    Rate(f64),
    Rule(CeilingChoice),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CeilingChoice {
    ContactStep,
    None,
}

impl CeilingLever {
    /// The default rule: the ceiling follows the contact step (so the run keeps its dt).
    pub fn follows_contact_step(&self) -> bool {
        *self == CeilingLever::Rule(CeilingChoice::ContactStep)
    }
}

impl Default for CeilingLever {
    fn default() -> Self {
        CeilingLever::Rule(CeilingChoice::ContactStep)
    }
}

impl Default for Levers {
    fn default() -> Self {
        Levers {
            stiffness_reduction: reduction(),
            gyration_speedup: speedup(),
            viscosity_time_scaling: ViscosityTimeScaling::default(),
            min_binder_share: binder_share(),
            max_overlap_fraction: overlap(),
            max_inertial_number: inertial(),
            force: false,
            lubrication_max_shear_rate_1_s: CeilingLever::default(),
            filling_binder: None,
            lubrication_every_steps: every_step(),
            gyration_dt_safety: None,
        }
    }
}

fn reduction() -> f64 {
    10.0
}
fn speedup() -> f64 {
    50.0
}
/// The binder's eta_1 contrast in the run is at least 90 % of its physical contrast: with
/// share s, a binder change eta_fl -> x eta_fl moves eta_1 by 1 + s (x - 1) instead of x.
fn binder_share() -> f64 {
    0.9
}
fn overlap() -> f64 {
    0.005
}
fn inertial() -> f64 {
    1e-3
}
fn restitution() -> f64 {
    0.5
}
fn friction() -> f64 {
    0.1
}
fn e_granite() -> f64 {
    29e9
}
fn e_steel() -> f64 {
    200e9
}
fn safety() -> f64 {
    0.2
}
fn settle() -> f64 {
    1e-4
}
fn ramp() -> f64 {
    0.5
}
fn snapshots() -> u32 {
    10
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Binder {
    pub name: String,
    /// Effective binder (+ GNP) viscosity at compaction temperature (Table 3: 135 C).
    pub eta_fl_pa_s: f64,
    #[serde(default)]
    pub gnp_mass_percent: Option<f64>,
}

fn default_name() -> String {
    "default".into()
}
fn one() -> u64 {
    1
}
fn mould() -> f64 {
    0.150
}
fn angle() -> f64 {
    1.25
}
fn rpm() -> f64 {
    30.0
}
fn pressure() -> f64 {
    600e3
}
fn gyrations() -> u32 {
    100
}

#[derive(Debug, Clone, Deserialize)]
struct File {
    coarse: Option<toml::Value>,
    #[serde(default)]
    binder: Vec<Binder>,
    #[serde(flatten)]
    _rest: toml::Table,
}

/// A config file read with the closure file it names.
pub struct LoadedConfig {
    /// The file's text (hashed into provenance).
    pub text: String,
    pub coarse: CoarseConfig,
    pub binders: Vec<Binder>,
    /// `coarse.closure_file`, resolved against the config file's folder.
    pub closure_path: std::path::PathBuf,
    pub closure: gsr::ClosureFile,
}

/// Read `config`, its `[coarse]` / `[[binder]]` sections (with `preset`) and the closure
/// file, which must load and verify.
/// `closure` (a path from the working directory, e.g. `make fit`'s output) replaces
/// `coarse.closure_file`, and is what the outputs record.
pub fn load_file(
    config: &std::path::Path,
    preset: Option<&str>,
    closure: Option<&std::path::Path>,
) -> Result<LoadedConfig> {
    let text = std::fs::read_to_string(config)
        .with_context(|| format!("reading the config {}", config.display()))?;
    let (mut coarse, binders) =
        load(&text, preset).with_context(|| format!("config {}", config.display()))?;
    let base = config.parent().unwrap_or(std::path::Path::new("."));
    let (closure_path, what) = match closure {
        Some(c) => {
            coarse.closure_file = c.display().to_string();
            (c.to_path_buf(), "--closure")
        }
        None => (base.join(&coarse.closure_file), "coarse.closure_file"),
    };
    let closure = gsr::ClosureFile::load(&closure_path)
        .with_context(|| format!("{what} {}", closure_path.display()))?;
    Ok(LoadedConfig {
        text,
        coarse,
        binders,
        closure_path,
        closure,
    })
}

/// `[coarse]` (with `[coarse.preset.NAME]` overriding any of its keys) and the binders.
pub fn load(text: &str, preset: Option<&str>) -> Result<(CoarseConfig, Vec<Binder>)> {
    let file: File = toml::from_str(text).context("parsing the config")?;
    let Some(toml::Value::Table(mut coarse)) = file.coarse else {
        bail!("the config has no [coarse] section");
    };
    let presets = coarse.remove("preset");
    if let Some(name) = preset {
        let Some(p) = presets
            .as_ref()
            .and_then(|p| p.get(name))
            .and_then(|p| p.as_table())
        else {
            bail!("no [coarse.preset.{name}] in the config");
        };
        for (k, v) in p {
            match (coarse.get_mut(k), v) {
                // A preset may override single keys of [coarse.mix].
                (Some(toml::Value::Table(base)), toml::Value::Table(over)) => {
                    for (k2, v2) in over {
                        base.insert(k2.clone(), v2.clone());
                    }
                }
                _ => {
                    coarse.insert(k.clone(), v.clone());
                }
            }
        }
    }
    let cfg: CoarseConfig = toml::Value::Table(coarse)
        .try_into()
        .context("reading [coarse]")?;
    cfg.validate()?;
    if file.binder.is_empty() {
        bail!("the config has no [[binder]] entry");
    }
    let mut names = std::collections::BTreeSet::new();
    for (k, b) in file.binder.iter().enumerate() {
        if !(b.eta_fl_pa_s.is_finite() && b.eta_fl_pa_s > 0.0) {
            bail!(
                "binder[{k}].eta_fl_pa_s must be > 0 (Pa s; 240 cP = 0.24), got {}",
                b.eta_fl_pa_s
            );
        }
        let ok = !b.name.is_empty()
            && b.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c));
        if !ok {
            bail!("binder[{k}].name must be non-empty and only letters, digits, '.', '_', '-' (it names files), got {:?}", b.name);
        }
        if !names.insert(b.name.clone()) {
            bail!("binder[{k}].name {:?} appears twice", b.name);
        }
    }
    Ok((cfg, file.binder))
}

impl CoarseConfig {
    pub fn validate(&self) -> Result<()> {
        let pos = |v: f64, f: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bail!("coarse.{f} must be > 0, got {v}")
            }
        };
        pos(self.mould_diameter_m, "mould_diameter_m")?;
        pos(self.gyration_rate_rpm, "gyration_rate_rpm")?;
        pos(self.pressure_pa, "pressure_pa")?;
        pos(self.specimen_mass_kg, "specimen_mass_kg")?;
        if !(self.gyration_angle_deg > 0.0 && self.gyration_angle_deg < 10.0) {
            bail!(
                "coarse.gyration_angle_deg must be in (0, 10), got {}",
                self.gyration_angle_deg
            );
        }
        if self.gyrations == 0 {
            bail!("coarse.gyrations must be >= 1");
        }
        pos(self.youngs_modulus_pa, "youngs_modulus_pa")?;
        pos(self.mould_youngs_modulus_pa, "mould_youngs_modulus_pa")?;
        pos(self.settle_energy_fraction, "settle_energy_fraction")?;
        pos(self.ramp_gyrations, "ramp_gyrations")?;
        if !(self.dt_safety > 0.0 && self.dt_safety <= 1.0) {
            bail!("coarse.dt_safety must be in (0, 1], got {}", self.dt_safety);
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            bail!(
                "coarse.restitution must be in (0, 1], got {}",
                self.restitution
            );
        }
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            bail!("coarse.friction must be >= 0, got {}", self.friction);
        }
        let l = &self.levers;
        if !(l.stiffness_reduction >= 1.0 && l.stiffness_reduction.is_finite()) {
            bail!(
                "coarse.levers.stiffness_reduction must be >= 1, got {}",
                l.stiffness_reduction
            );
        }
        if !(l.gyration_speedup >= 1.0 && l.gyration_speedup.is_finite()) {
            bail!(
                "coarse.levers.gyration_speedup must be >= 1, got {}",
                l.gyration_speedup
            );
        }
        pos(l.max_overlap_fraction, "levers.max_overlap_fraction")?;
        if !(l.min_binder_share >= 0.0 && l.min_binder_share < 1.0) {
            bail!(
                "coarse.levers.min_binder_share must be in [0, 1), got {}",
                l.min_binder_share
            );
        }
        pos(l.max_inertial_number, "levers.max_inertial_number")?;
        if let CeilingLever::Rate(c) = l.lubrication_max_shear_rate_1_s {
            if !(c.is_finite() && c > 0.0) {
                bail!(
                    "coarse.levers.lubrication_max_shear_rate_1_s must be \"contact_step\", \"none\" or a rate > 0 (1/s), got {c}"
                );
            }
        }
        if let Err(e) =
            dem::engine::simulation::check_lubrication_every_steps(l.lubrication_every_steps)
        {
            bail!("coarse.levers.lubrication_every_steps {e}");
        }
        if let Some(s) = l.gyration_dt_safety {
            if !(s > 0.0 && s <= 1.0) {
                bail!("coarse.levers.gyration_dt_safety must be in (0, 1], got {s}");
            }
        }
        self.mix.validate()?;
        let dmax = self.mix.sieves_m[0];
        if self.mould_diameter_m < 4.0 * dmax {
            bail!(
                "coarse.mould_diameter_m = {} must be at least 4 x the largest sieve ({dmax} m)",
                self.mould_diameter_m
            );
        }
        Ok(())
    }

    pub fn gyration_angle_rad(&self) -> f64 {
        self.gyration_angle_deg.to_radians()
    }

    pub fn gyration_rate_rad_s(&self) -> f64 {
        self.gyration_rate_rpm * 2.0 * std::f64::consts::PI / 60.0
    }
}

/// The regime the levers give, and whether it is inside the bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Regime {
    pub youngs_modulus_pa: f64,
    pub overlap_fraction_estimate: f64,
    pub gyration_rate_rad_s: f64,
    pub inertial_number_estimate: f64,
    /// The nominal pair shear rate of the run, angle x rate x <D> / h_min: the bulk shear
    /// across one mean coarse diameter, over the closest gap (the fastest typical pair,
    /// so the smallest binder share).
    pub nominal_pair_shear_rate_1_s: f64,
    /// The smallest over the binders of eta_fl's share of eta_1 at that rate, as the run
    /// evaluates it (`gsr::Closure::binder_share`).
    pub nominal_binder_share: f64,
    /// rho <D>^2 gamma_dot / eta_1 at that rate in the run (largest over the binders), and
    /// in the physical system (gamma_dot / S, eta_1 physical): the coating's Stokes number
    /// grows by S^2 under any time compression (inertia by S^2, the similar viscous force not).
    pub nominal_coating_stokes_number: f64,
    pub physical_coating_stokes_number: f64,
    pub forced: bool,
}

impl CoarseConfig {
    /// The coating of binder `eta_fl_pa_s` as the gyration applies it (the lever's time
    /// scaling).
    pub fn gyration_coating(&self, mix: &MixSummary, eta_fl_pa_s: f64) -> gsr::Coating {
        let physical = mix.coating(eta_fl_pa_s, self.mix.aggregate_density_kg_m3);
        let s = self.levers.gyration_speedup;
        match self.levers.viscosity_time_scaling {
            ViscosityTimeScaling::Similarity => gsr::Coating {
                time_compression: s,
                ..physical
            },
            ViscosityTimeScaling::EtaFlOnly => gsr::Coating {
                eta_fl_pa_s: eta_fl_pa_s / s,
                ..physical
            },
        }
    }

    /// The coating of binder `eta_fl_pa_s` during the filling: physical time under the
    /// similarity (gravity is not sped up), the gyration's under the old lever.
    pub fn filling_coating(&self, mix: &MixSummary, eta_fl_pa_s: f64) -> gsr::Coating {
        match self.levers.viscosity_time_scaling {
            ViscosityTimeScaling::Similarity => {
                mix.coating(eta_fl_pa_s, self.mix.aggregate_density_kg_m3)
            }
            ViscosityTimeScaling::EtaFlOnly => self.gyration_coating(mix, eta_fl_pa_s),
        }
    }

    /// Levers applied: E, the overlap (p / E)^(2/3), the gyration rate, the nominal
    /// inertial number angle x rate x <D> sqrt(rho / p), and the coating's nominal binder
    /// share and Stokes number over `binders` under `params`; outside the bounds it is
    /// refused unless `levers.force` (then recorded as forced).
    pub fn regime(
        &self,
        mix: &MixSummary,
        params: &gsr::GsrParams,
        binders: &[Binder],
    ) -> Result<Regime> {
        let l = &self.levers;
        let mean_diameter_m = mix.coarse_mean_diameter_m;
        let e = self.youngs_modulus_pa / l.stiffness_reduction;
        let overlap = (self.pressure_pa / e).powf(2.0 / 3.0);
        let rate = self.gyration_rate_rad_s() * l.gyration_speedup;
        let rho = self.mix.aggregate_density_kg_m3;
        let inertial =
            self.gyration_angle_rad() * rate * mean_diameter_m * (rho / self.pressure_pa).sqrt();
        let pair_rate = self.gyration_angle_rad() * rate * mean_diameter_m / mix.h_min_m;
        let stokes_of = |eta_1: f64, g: f64| rho * mean_diameter_m.powi(2) * g / eta_1;
        let (mut share, mut stokes, mut stokes_physical) = (1.0f64, 0.0f64, 0.0f64);
        for b in binders {
            let run = gsr::Closure::new(*params, self.gyration_coating(mix, b.eta_fl_pa_s))
                .with_context(|| format!("binder {}: the closure refuses the coating", b.name))?;
            let physical = gsr::Closure::new(*params, mix.coating(b.eta_fl_pa_s, rho))
                .with_context(|| format!("binder {}: the closure refuses the coating", b.name))?;
            share = share.min(run.binder_share(pair_rate));
            stokes = stokes.max(stokes_of(run.viscosities(pair_rate).0, pair_rate));
            let g = pair_rate / l.gyration_speedup;
            stokes_physical = stokes_physical.max(stokes_of(physical.viscosities(g).0, g));
        }
        let mut out = Vec::new();
        if overlap > l.max_overlap_fraction {
            out.push(format!(
                "estimated overlap (p/E)^(2/3) = {overlap:.3e} above coarse.levers.max_overlap_fraction = {} (lower coarse.levers.stiffness_reduction = {})",
                l.max_overlap_fraction, l.stiffness_reduction
            ));
        }
        if inertial > l.max_inertial_number {
            out.push(format!(
                "inertial number {inertial:.3e} above coarse.levers.max_inertial_number = {} (lower coarse.levers.gyration_speedup = {})",
                l.max_inertial_number, l.gyration_speedup
            ));
        }
        if share < l.min_binder_share {
            out.push(format!(
                "the binder's share of eta_1 at the nominal pair shear rate {pair_rate:.3e} 1/s is {share:.3} in the run, below coarse.levers.min_binder_share = {} (coarse.levers.viscosity_time_scaling = {} inflates the closure's inertial term; \"similarity\" keeps the physical share)",
                l.min_binder_share,
                serde_json::to_string(&l.viscosity_time_scaling)?
            ));
        }
        if !out.is_empty() && !l.force {
            bail!(
                "{} (or set coarse.levers.force = true; it is recorded)",
                out.join("; ")
            );
        }
        Ok(Regime {
            youngs_modulus_pa: e,
            overlap_fraction_estimate: overlap,
            gyration_rate_rad_s: rate,
            inertial_number_estimate: inertial,
            nominal_pair_shear_rate_1_s: pair_rate,
            nominal_binder_share: share,
            nominal_coating_stokes_number: stokes,
            physical_coating_stokes_number: stokes_physical,
            forced: !out.is_empty(),
        })
    }
}

#[cfg(test)]
mod tests {
    /// A config whose `[coarse.levers]` holds `levers`; `load` validates it.
    fn with_levers(levers: &str) -> anyhow::Result<()> {
        let text = format!(
            "[coarse]\nclosure_file = \"x.toml\"\nmould_diameter_m = 0.04\nspecimen_mass_kg = 0.02\n[coarse.levers]\n{levers}\n{}\n[[binder]]\nname = \"b\"\neta_fl_pa_s = 0.24\n",
            include_str!("../tests/data/small_mould_mix.toml")
        );
        super::load(&text, None).map(|_| ())
    }

    #[test]
    fn the_time_stepping_levers_are_refused_outside_their_ranges_naming_the_key() {
        with_levers("").unwrap();
        with_levers("lubrication_every_steps = 10\ngyration_dt_safety = 0.4").unwrap();
        for (bad, message) in [
            (
                "lubrication_every_steps = 0",
                "coarse.levers.lubrication_every_steps must be an integer in 1..=100",
            ),
            (
                "lubrication_every_steps = 101",
                "coarse.levers.lubrication_every_steps must be an integer in 1..=100",
            ),
            (
                "gyration_dt_safety = 0.0",
                "coarse.levers.gyration_dt_safety must be in (0, 1]",
            ),
            (
                "gyration_dt_safety = 1.5",
                "coarse.levers.gyration_dt_safety must be in (0, 1]",
            ),
        ] {
            let e = format!("{:#}", with_levers(bad).unwrap_err());
            assert!(e.contains(message), "{bad}: {e}");
        }
    }
}
