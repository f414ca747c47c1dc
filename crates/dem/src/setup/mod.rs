//! Starting states.
pub mod packing;
