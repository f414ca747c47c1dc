//! Files: the scene, outputs, checkpoints and `dem run`'s driver.
pub mod checkpoint;
pub mod output;
pub mod runner;
pub mod scene;
