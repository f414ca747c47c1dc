//! Checkpoints: the whole simulation state (particles in working order, the Verlet list
//! with its history, bodies, energy ledger) plus the output streams' lengths, so a resumed
//! run continues bit-identically to an uninterrupted one. postcard encoding, atomic write.
use crate::engine::simulation::Simulation;
use crate::error::{DemError, Result};
use serde::{Deserialize, Serialize};
use stage::atomic_write;
use std::path::Path;

// v2: the simulation carries its overlap guard (max_overlap_fraction).
// v3: the lubrication law carries its shear-rate ceiling (max_shear_rate_1_s).
// v4: the lubrication law carries the walls' reach (wall_h_max_m) and a closure coating its
// time compression.
// v5: the simulation carries the coating's multiple-time-stepping period
// (lubrication_every_steps).
const MAGIC: &str = "dem-checkpoint-v5";

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct StreamState {
    pub particles_len: Option<u64>,
    pub energy_len: u64,
    pub walls_len: u64,
    pub vtk: Vec<(f64, String)>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    pub magic: String,
    pub code_version: String,
    pub scene_sha256: String,
    pub streams: StreamState,
    pub sim: Simulation,
}

impl Checkpoint {
    pub fn new(sim: &Simulation, scene_sha256: &str, streams: StreamState) -> Self {
        Checkpoint {
            magic: MAGIC.into(),
            code_version: crate::CODE_VERSION.into(),
            scene_sha256: scene_sha256.into(),
            streams,
            sim: sim.clone(),
        }
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        let bytes = postcard::to_stdvec(self).map_err(|e| DemError::Checkpoint {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Ok(atomic_write(path, &bytes)?)
    }

    pub fn load(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| DemError::io(path, e))?;
        let err = |m: String| DemError::Checkpoint {
            path: path.display().to_string(),
            message: m,
        };
        let c: Checkpoint =
            postcard::from_bytes(&bytes).map_err(|e| err(format!("unreadable ({e})")))?;
        if c.magic != MAGIC {
            return Err(err(format!("not a {MAGIC} file")));
        }
        Ok(c)
    }
}
