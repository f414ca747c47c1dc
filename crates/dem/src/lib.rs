//! `dem`: the discrete element engine shared by the shear cell and the compactor.
//!
//! Shape (DESIGN.md section 4): one folder per kind of concept, one file per concept, so
//! that a new contact law or wall type touches one file and its tests. A contact is taken
//! in the three steps Yade names (geometry, the pair's constants, the law) and the folders
//! follow them.
//! - [`physics`]: the laws. Materials and the pair constants they give
//!   ([`physics::material`], alpha(e) of Eq. 2), the Hertz-Mindlin contact
//!   ([`physics::hertz_mindlin`], Eqs. 1-2 as corrected in DESIGN.md section 2), the
//!   coating's lubrication ([`physics::lubrication`], Eqs. 3-5, and its viscosity sources),
//!   and a sphere against a wall ([`physics::wall_contact`]).
//! - [`geometry`]: what the laws act on. Sphere storage ([`geometry::particles`]), the box
//!   and its periodic images ([`geometry::domain`]), wall shapes ([`geometry::walls`]) and
//!   the motion of walls and rigid groups ([`geometry::bodies`]).
//! - [`search`]: who meets whom. The cell grid and Verlet half list with per-pair history
//!   ([`search::neighbour`]) and the fixed-order blocks that make threaded force assembly
//!   bit-identical ([`search::block_assembly`]).
//! - [`engine`]: the step. The state and its velocity-Verlet step ([`engine::simulation`]),
//!   the batched pair kernel ([`engine::pair_kernel`]), the wall force pass
//!   ([`engine::wall_pass`]), the stability limits ([`engine::timestep`]) and the overlap
//!   guard ([`engine::overlap_guard`]).
//! - [`io`]: files. The TOML scene (schema, checks, build: [`io::scene`]), CSV/VTK outputs
//!   ([`io::output`]), restartable state ([`io::checkpoint`]) and `dem run`'s driver with
//!   resume ([`io::runner`]).
//! - [`setup`]: starting states: random packings in boxes and cylinders ([`setup::packing`]).
//! - [`diagnostics`]: what a run measures without changing it. The bulk stress tensor
//!   ([`diagnostics::bulk_stress`]), energies ([`diagnostics::energy`]) and the per-pair
//!   probes: overlaps, contact counts, force splits, shear rates, the state checksum
//!   ([`diagnostics::probes`]).
//!
//! [`error`] is the one error type. What every stage's binary shares beside the engine (the
//! CLI runner, atomic files and hashes, Slurm scripts, statistics) is the `stage` crate; the
//! benchmark scenes are the `dem-bench` crate.

pub mod diagnostics;
pub mod engine;
pub mod error;
pub mod geometry;
pub mod io;
pub mod physics;
pub mod search;
pub mod setup;

/// All vectors are SI, double precision.
pub type Vec3 = nalgebra::Vector3<f64>;

pub use error::DemError;

/// Code version recorded in every output's provenance.
pub const CODE_VERSION: &str = concat!(env!("CARGO_PKG_NAME"), " ", env!("CARGO_PKG_VERSION"));
