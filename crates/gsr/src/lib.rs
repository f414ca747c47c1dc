//! `gsr`: the granular-slurry rheology of the fine aggregate matrix and the closure that
//! carries it to the coarse scale (paper Sec. 2.2-2.3, DESIGN.md section 2).
//!
//! - [`numbers`]: I, J, K (Eqs. 6-7, Eq. 6 corrected: I = gamma_dot d sqrt(rho/sigma)).
//! - [`rheology`]: the fitted forms mu_eff(K) (Eq. 8), phi(K) (Eq. 9), f(phi) (Eq. 10).
//! - [`closure`]: eta_1, eta_2 of the coating (Eqs. 12-13).
//! - [`closure_file`]: the versioned, self-hashing TOML closure file.

pub mod closure;
pub mod closure_file;
pub mod numbers;
pub mod rheology;

pub use closure::{Closure, Coating, EtaMapping};
pub use closure_file::ClosureFile;
pub use rheology::GsrParams;

use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum GsrError {
    /// A value outside its allowed range; `field` names it.
    #[error("invalid value for `{field}`: {message}")]
    Invalid { field: String, message: String },
    #[error("cannot parse closure file {path}: {message}")]
    Parse { path: String, message: String },
    #[error("closure file {path}: `content_sha256` does not match the content (recorded {recorded}, computed {computed}): the file was edited after it was written")]
    Tampered {
        path: String,
        recorded: String,
        computed: String,
    },
    #[error("I/O error on {path}: {message}")]
    Io { path: String, message: String },
}

impl GsrError {
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        GsrError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }
}

pub type Result<T> = std::result::Result<T, GsrError>;

/// Check that `v` is finite and > 0, naming `field` otherwise.
pub(crate) fn positive(v: f64, field: &str) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(GsrError::invalid(
            field,
            format!("must be finite and > 0, got {v}"),
        ))
    }
}
