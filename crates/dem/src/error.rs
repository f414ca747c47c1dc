//! One error type for the engine: every variant names what was wrong and, for input, the field.
use thiserror::Error;

#[derive(Debug, Error)]
pub enum DemError {
    /// A config value outside its allowed range. `field` is the TOML path.
    #[error("invalid value for `{field}`: {message}")]
    Invalid { field: String, message: String },
    /// A scene file that does not parse (unknown key, missing field, wrong type).
    #[error("cannot parse {path}: {message}")]
    Parse { path: String, message: String },
    /// The requested time step is above the stability limit.
    #[error(
        "time step dt_s = {dt_s:.4e} s is above the stability limit {limit_s:.4e} s \
         (Rayleigh limit {rayleigh_s:.4e} s, Hertz limit {hertz_s:.4e} s x 0.5 for damped \
         contacts in a packing, lubrication limit {lubrication_s:.4e} s; the Hertz and \
         lubrication limits at impact speed {impact_speed_m_s:.4e} m/s, \
         time.max_impact_speed_m_s or twice the fastest initial speed)"
    )]
    TimeStep {
        dt_s: f64,
        impact_speed_m_s: f64,
        limit_s: f64,
        rayleigh_s: f64,
        hertz_s: f64,
        lubrication_s: f64,
    },
    /// The scene's fastest expected collision would reach the overlap guard.
    #[error(
        "a head-on Hertz collision of two of the smallest spheres (d = {diameter_m:.4e} m) at \
         the impact speed {impact_speed_m_s:.4e} m/s (time.max_impact_speed_m_s or twice the \
         fastest initial speed) overlaps {overlap_fraction:.4} of their diameter, above \
         contact.max_overlap_fraction = {allowed}, where the run would stop: the material is \
         too soft for that speed (raise youngs_modulus_pa or lower the speeds)"
    )]
    CollisionOverlap {
        diameter_m: f64,
        impact_speed_m_s: f64,
        overlap_fraction: f64,
        allowed: f64,
    },
    /// Two particles overlap more than allowed at start.
    #[error(
        "particles {a} and {b} overlap by {overlap_fraction:.4} of the smaller diameter at start \
         (allowed: contact.max_initial_overlap_fraction = {allowed})"
    )]
    InitialOverlap {
        a: u32,
        b: u32,
        overlap_fraction: f64,
        allowed: f64,
    },
    /// The run produced a non-finite or out-of-bounds quantity.
    #[error("run stopped at step {step}: {message}")]
    Unstable { step: u64, message: String },
    #[error("checkpoint {path}: {message}")]
    Checkpoint { path: String, message: String },
    /// The OS's message is in the text and not chained as a `source`: anyhow prints the
    /// chain, and a chained source printed it twice ("...: No space left on device (os
    /// error 28): No space left on device (os error 28)").
    #[error("I/O error on {path}: {cause}")]
    Io { path: String, cause: std::io::Error },
}

impl DemError {
    /// Whether the error is about the scene's content (a field, the time step, the start
    /// state): the caller then names the file. (`Parse` and `Io` name it already; a run's
    /// `Unstable` stop and a `Checkpoint` are not about the file.)
    pub fn is_about_the_input(&self) -> bool {
        matches!(
            self,
            DemError::Invalid { .. }
                | DemError::TimeStep { .. }
                | DemError::CollisionOverlap { .. }
                | DemError::InitialOverlap { .. }
        )
    }

    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        DemError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }
    pub fn io(path: impl AsRef<std::path::Path>, source: std::io::Error) -> Self {
        DemError::Io {
            path: path.as_ref().display().to_string(),
            cause: source,
        }
    }
}

/// A failed file operation of the shared helpers ([`stage::files`]), as the engine reports it.
impl From<stage::FileError> for DemError {
    fn from(e: stage::FileError) -> Self {
        DemError::io(e.path, e.cause)
    }
}

pub type Result<T> = std::result::Result<T, DemError>;
