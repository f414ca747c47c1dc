//! `dem-bench`: the scenes `dem bench` times, kept out of the engine crate (a benchmark is a
//! user of the engine, not part of it).
//! - [`reference_bed`]: the reference bed (`bench/README.md`), loaded exactly as the
//!   LIGGGHTS deck loads it, and the scene the benchmark steps.
//! - [`settled_bed`]: beds of any size distribution poured and settled under gravity, written
//!   in the reference bed's format (`dem make-bed`).

pub mod reference_bed;
pub mod settled_bed;
