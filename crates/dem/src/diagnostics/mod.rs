//! What a run measures without changing it.
pub mod bulk_stress;
pub mod energy;
pub mod probes;
