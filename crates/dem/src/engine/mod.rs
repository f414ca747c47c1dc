//! The step: state, integrator, pair kernel, wall pass, time step limits, overlap guard.
pub mod overlap_guard;
pub mod pair_kernel;
pub mod simulation;
pub mod timestep;
pub(crate) mod wall_pass;
