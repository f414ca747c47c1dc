//! Who meets whom: the neighbour list and the fixed-order blocks of threaded assembly.
pub(crate) mod block_assembly;
pub mod neighbour;
