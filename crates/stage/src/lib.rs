//! `stage`: what the pipeline's stages (the engine's `dem run`, the shear cell, the fit, the
//! compactor, the stress matrix) share beside the physics. It depends on no other crate of
//! the workspace, so the engine can use it too.
//! - [`cli`]: every binary's main inside a rayon pool, and the build stamp recorded in
//!   every provenance file.
//! - [`files`]: nothing half-written (temporary file and rename) and SHA-256 hashes, the
//!   two things every provenance chain is made of.
//! - [`provenance`]: the typed provenance files' common origin, their schema version, and
//!   the one writer and reader.
//! - [`progress`]: bars on a terminal, timed lines in a log, for every long loop.
//! - [`slurm`]: job-array submission scripts for `plan --format slurm`.
//! - [`stats`]: the one line fit and the Student t quantile every analysis uses.

pub mod cli;
pub mod files;
pub mod progress;
pub mod provenance;
pub mod slurm;
pub mod stats;

pub use cli::{build_commit, run_cli, UNSTAMPED};
pub use files::{atomic_write, atomic_write_via, part_path, sha256_bytes, sha256_file, FileError};
