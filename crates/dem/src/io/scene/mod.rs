//! Scene files (TOML) for the `dem` binary: the schema here, the `[fluid]` law in
//! [`fluid`], the checks and the assembly into a simulation in [`build`].
//!
//! Every key carries its unit. Unknown keys, missing fields and out-of-range values are
//! errors naming the TOML path; see README "Scene files" for the schema with examples.
use crate::engine::simulation::Simulation;
use crate::engine::timestep::TimeStepLimits;
use crate::error::{DemError, Result};
use crate::geometry::bodies::{Load, Precession};
use crate::geometry::particles::FREE;
use crate::physics::material::{DampingModel, Material};
use crate::setup::packing::SizeDistribution;
use serde::{Deserialize, Serialize};

mod build;
mod fluid;

pub const SCHEMA_VERSION: u32 = 1;

/// Opening of a generated scene file (the drivers of shear-cell and compactor write one
/// per run, so it can be rerun with `dem run`): a comment line, schema, seed, and the
/// `[time]` and `[output]` sections of a driver-controlled run.
pub fn generated_preamble(
    comment: &str,
    seed: u64,
    dt_safety: f64,
    impact_speed_m_s: f64,
) -> String {
    format!(
        "# {comment}\nschema_version = {SCHEMA_VERSION}\nseed = {seed}\n\n[time]\nduration_s = 1.0\n\
         dt_safety = {dt_safety}\nmax_impact_speed_m_s = {impact_speed_m_s:e}\n\n[output]\nprogress = false\n"
    )
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub schema_version: u32,
    #[serde(default)]
    pub seed: u64,
    pub time: TimeSpec,
    #[serde(default)]
    pub output: OutputSpec,
    pub domain: DomainSpec,
    #[serde(default)]
    pub contact: ContactSpec,
    #[serde(default = "default_materials")]
    pub material: Vec<Material>,
    #[serde(default)]
    pub wall: Vec<WallSpec>,
    #[serde(default)]
    pub group: Vec<GroupSpec>,
    #[serde(default)]
    pub particle: Vec<ParticleSpec>,
    #[serde(default)]
    pub packing: Vec<PackingSpec>,
    /// Interstitial fluid or coating acting through lubrication forces.
    pub fluid: Option<FluidSpec>,
    /// Folder of the scene file: relative paths (closure files) resolve against it.
    #[serde(skip)]
    pub base_dir: std::path::PathBuf,
}

/// `[fluid]`: exactly one of `viscosity_pa_s` (constant, eta_N = eta_T) or `closure_file`
/// (with `coating`: the GSR closure, Eqs. 12-13).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    pub viscosity_pa_s: Option<f64>,
    pub closure_file: Option<String>,
    pub coating: Option<gsr::Coating>,
    #[serde(default)]
    pub eta_mapping: gsr::EtaMapping,
    /// Default <d>/10 (mean simulated diameter).
    pub h_min_m: Option<f64>,
    /// Default <d>.
    pub h_max_m: Option<f64>,
    /// Reach of the lubrication between a sphere and a wall (default h_max_m): a coated
    /// sphere meets a bare wall at one coating's thickness, two coated spheres at two.
    pub wall_h_max_m: Option<f64>,
    #[serde(default)]
    pub log_coefficient: crate::physics::lubrication::LogCoefficient,
    /// Shear-rate ceiling of the viscosity source (none by default; `crate::physics::lubrication`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_shear_rate_1_s: Option<crate::physics::lubrication::ShearRateCeiling>,
    /// Multiple time stepping of the coating: the lubrication between spheres acts every
    /// k-th step as k steps' impulse (default 1, every step;
    /// `crate::engine::simulation::Simulation::lubrication_every_steps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lubrication_every_steps: Option<u32>,
}

fn default_materials() -> Vec<Material> {
    vec![Material::granite()]
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub duration_s: f64,
    /// Explicit step; if absent, dt = dt_safety x stability limit.
    pub dt_s: Option<f64>,
    #[serde(default = "default_safety")]
    pub dt_safety: f64,
    /// Fastest expected collision, for the Hertz limit; default from the scene
    /// (2 max |v|, free fall over the particles' height, wall speeds; at least 0.1 m/s).
    pub max_impact_speed_m_s: Option<f64>,
}

fn default_safety() -> f64 {
    0.2
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    #[serde(default = "default_interval")]
    pub interval_steps: u64,
    #[serde(default = "yes")]
    pub particles_csv: bool,
    #[serde(default = "yes")]
    pub vtk: bool,
    #[serde(default = "default_checkpoint")]
    pub checkpoint_interval_steps: u64,
    /// Print progress to stderr.
    #[serde(default = "yes")]
    pub progress: bool,
}

fn default_interval() -> u64 {
    1000
}
fn default_checkpoint() -> u64 {
    10_000
}
fn yes() -> bool {
    true
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            interval_steps: default_interval(),
            particles_csv: true,
            vtk: true,
            checkpoint_interval_steps: default_checkpoint(),
            progress: true,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    pub lo_m: [f64; 3],
    pub hi_m: [f64; 3],
    #[serde(default)]
    pub periodic: [bool; 3],
    #[serde(default)]
    pub gravity_m_s2: [f64; 3],
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    #[serde(default = "default_skin")]
    pub skin_m: f64,
    #[serde(default)]
    pub damping: DampingModel,
    /// Largest overlap allowed at start, as a fraction of the smaller diameter.
    #[serde(default = "default_overlap")]
    pub max_initial_overlap_fraction: f64,
    /// A free particle faster than this stops the run with a diagnostic.
    #[serde(default = "default_max_speed")]
    pub max_speed_m_s: f64,
    /// An overlap deeper than this fraction of the smaller diameter, during the run, stops
    /// it with a diagnostic (checked every 64 steps).
    #[serde(default = "default_max_overlap")]
    pub max_overlap_fraction: f64,
}

fn default_skin() -> f64 {
    1e-4
}
fn default_overlap() -> f64 {
    0.01
}
fn default_max_speed() -> f64 {
    100.0
}
fn default_max_overlap() -> f64 {
    crate::engine::overlap_guard::DEFAULT_MAX_OVERLAP_FRACTION
}

impl Default for ContactSpec {
    fn default() -> Self {
        ContactSpec {
            skin_m: default_skin(),
            damping: DampingModel::default(),
            max_initial_overlap_fraction: default_overlap(),
            max_speed_m_s: default_max_speed(),
            max_overlap_fraction: default_max_overlap(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallType {
    Plane,
    Disc,
    Cylinder,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    pub name: Option<String>,
    #[serde(rename = "type")]
    pub kind: WallType,
    /// plane: a point on it; disc / cylinder: the centre.
    pub point_m: Option<[f64; 3]>,
    pub center_m: Option<[f64; 3]>,
    /// plane / disc: unit normal towards the particles.
    pub normal: Option<[f64; 3]>,
    /// cylinder: axis direction.
    pub axis: Option<[f64; 3]>,
    pub radius_m: Option<f64>,
    /// cylinder: length centred on the centre; absent = infinite.
    pub length_m: Option<f64>,
    pub material: Option<String>,
    #[serde(default)]
    pub velocity_m_s: [f64; 3],
    pub load: Option<Load>,
    pub precession: Option<Precession>,
    /// End plate following a precessing mould's axis (horizontal circular motion).
    pub orbit: Option<crate::geometry::bodies::Orbit>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupSpec {
    pub name: String,
    #[serde(default)]
    pub velocity_m_s: [f64; 3],
    pub load: Option<Load>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    pub pos_m: [f64; 3],
    pub radius_m: f64,
    #[serde(default)]
    pub vel_m_s: [f64; 3],
    #[serde(default)]
    pub omega_rad_s: [f64; 3],
    pub material: Option<String>,
    /// Moves forever with its given velocity (no forces act on it).
    #[serde(default)]
    pub fixed: bool,
    /// Member of this rigid group.
    pub group: Option<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PackingSpec {
    pub count: usize,
    pub box_lo_m: [f64; 3],
    pub box_hi_m: [f64; 3],
    pub diameter: SizeDistribution,
    pub material: Option<String>,
    #[serde(default)]
    pub velocity_m_s: [f64; 3],
    pub group: Option<String>,
    #[serde(default = "default_attempts")]
    pub max_attempts: u64,
    /// Also keep every sphere inside this cylinder (e.g. a tilted mould).
    pub within_cylinder: Option<crate::setup::packing::CylinderRegion>,
}

fn default_attempts() -> u64 {
    10_000_000
}

/// (path, SHA-256) of every input file a scene read.
pub type InputHashes = Vec<(String, String)>;

/// What a built scene tells the runner besides the simulation itself.
#[derive(Debug, Clone, Serialize)]
pub struct BuiltInfo {
    pub limits: TimeStepLimits,
    pub dt_s: f64,
    pub steps: u64,
    /// Input files the scene read (closure files), with their SHA-256.
    pub inputs_sha256: InputHashes,
}

impl Scene {
    pub fn from_toml(text: &str, path: &str) -> Result<Scene> {
        let scene: Scene = toml::from_str(text).map_err(|e| DemError::Parse {
            path: path.to_string(),
            message: e.to_string(),
        })?;
        if scene.schema_version != SCHEMA_VERSION {
            return Err(DemError::invalid(
                "schema_version",
                format!(
                    "this build reads schema {SCHEMA_VERSION}, got {}",
                    scene.schema_version
                ),
            ));
        }
        Ok(scene)
    }

    pub fn load(path: &std::path::Path) -> Result<(Scene, Vec<u8>)> {
        let bytes = std::fs::read(path).map_err(|e| DemError::io(path, e))?;
        let text = std::str::from_utf8(&bytes).map_err(|_| DemError::Parse {
            path: path.display().to_string(),
            message: "not UTF-8".into(),
        })?;
        let mut scene = Scene::from_toml(text, &path.display().to_string())?;
        scene.base_dir = path.parent().map(|p| p.to_path_buf()).unwrap_or_default();
        Ok((scene, bytes))
    }

    pub(super) fn material_index(&self, name: &Option<String>, field: &str) -> Result<u16> {
        match name {
            None => Ok(0),
            Some(n) => self
                .material
                .iter()
                .position(|m| &m.name == n)
                .map(|k| k as u16)
                .ok_or_else(|| DemError::invalid(field, format!("no [[material]] named `{n}`"))),
        }
    }

    pub(super) fn group_index(&self, name: &Option<String>, field: &str) -> Result<u32> {
        match name {
            None => Ok(FREE),
            Some(n) => self
                .group
                .iter()
                .position(|g| &g.name == n)
                .map(|k| k as u32 + 1)
                .ok_or_else(|| DemError::invalid(field, format!("no [[group]] named `{n}`"))),
        }
    }
}

/// Fastest plausible collision: twice the fastest particle, free fall over the particles'
/// extent along gravity, twice the fastest wall or group; at least 0.1 m/s.
pub fn default_impact_speed(sim: &Simulation) -> f64 {
    let p = &sim.particles;
    let vmax = p.vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let g = sim.gravity.norm();
    let fall = if g > 0.0 {
        let dir = sim.gravity / g;
        let (lo, hi) = p
            .pos
            .iter()
            .map(|x| x.dot(&dir))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        (2.0 * g * (hi - lo).max(0.0)).sqrt()
    } else {
        0.0
    };
    let vbody = sim.bodies().map(|b| b.velocity.norm()).fold(0.0, f64::max);
    (2.0 * vmax).max(fall).max(2.0 * vbody).max(0.1)
}
