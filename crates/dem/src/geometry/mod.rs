//! What the laws act on: spheres, the box, walls and the bodies that move them.
pub mod bodies;
pub mod domain;
pub mod particles;
pub mod walls;
