//! The filling (issue 6): the spheres settle under gravity in the tilted, still mould until
//! their kinetic energy falls below `coarse.settle_energy_fraction` x M g <d>, then the top
//! plate is put on the mix. Binders that fill alike (`coarse.levers.filling_binder`) share
//! the settled specimen through a file, so that the filling is simulated once: in the
//! 150 mm mould it is 2,185 s of the ~6 h a binder costs (model 6's gnp_0.0 run).
//!
//! The file is keyed by everything the filling depends on: the code and model versions, the
//! filling's scene (spheres, walls, seed, time step, the filling coating's lubrication) and
//! the settling threshold. A file of another key, or one that does not read, is ignored and
//! replaced, as a checkpoint is.
use crate::config::CoarseConfig;
use anyhow::{bail, Context, Result};
use dem::engine::simulation::Simulation;
use dem::geometry::walls::Shape;
use dem::Vec3;
use serde::{Deserialize, Serialize};
use stage::sha256_bytes;
use std::path::Path;

/// Filling runs at least this long, at most `FILL_MAX_S`.
const FILL_MIN_S: f64 = 0.05;
const FILL_MAX_S: f64 = 5.0;

/// The settled specimen as saved: the simulation with its top plate placed, before any
/// binder's own coating replaces the filling's.
#[derive(Serialize, Deserialize)]
struct SettledFile {
    key: String,
    sim: Simulation,
    z_top_m: f64,
}

/// Key of a filling: sha256 over what decides it.
pub fn key(fill_scene: &str, cfg: &CoarseConfig) -> String {
    let inputs = serde_json::json!({
        "code": crate::CODE_VERSION,
        "model": crate::MODEL_VERSION,
        "engine": dem::CODE_VERSION,
        "scene": fill_scene,
        "settle_energy_fraction": cfg.settle_energy_fraction,
        "fill_s": [FILL_MIN_S, FILL_MAX_S],
    });
    sha256_bytes(inputs.to_string().as_bytes())
}

/// The settled specimen in `path` if its key is `key`: the simulation and the top of the
/// mix (z of the top plate).
pub fn load(path: &Path, key: &str) -> Option<(Simulation, f64)> {
    let f: SettledFile = postcard::from_bytes(&std::fs::read(path).ok()?).ok()?;
    (f.key == key).then_some((f.sim, f.z_top_m))
}

/// Save the settled specimen, atomically and safely beside other processes saving the same
/// one (the binders of a cluster job array fill at once and finish within moments of each
/// other): each save writes its own temporary file, named by the process id and a count, and
/// renames it into place; the renames replace the file with the same bytes.
pub fn save(path: &Path, key: &str, sim: &Simulation, z_top_m: f64) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let f = SettledFile {
        key: key.to_string(),
        sim: sim.clone(),
        z_top_m,
    };
    let bytes = postcard::to_stdvec(&f)?;
    let mut tmp = path.as_os_str().to_owned();
    static SAVES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let count = SAVES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    tmp.push(format!(".{}-{count}.part", std::process::id()));
    let tmp = std::path::PathBuf::from(tmp);
    stage::atomic_write_via(path, &tmp, &bytes)?;
    Ok(())
}

/// Settle the mix in `sim` (gravity, still mould) until its kinetic energy is below
/// `threshold` (J) and put the top plate (wall `top`) on it;
/// returns the top of the mix. `name` and `wall` (the run's wall time so far) serve the
/// progress lines.
pub fn settle(
    sim: &mut Simulation,
    threshold: f64,
    top: usize,
    name: &str,
    verbose: bool,
    wall: &dyn Fn() -> f64,
) -> Result<f64> {
    let n = sim.particles.len();
    let chunk = ((0.005 / sim.dt).ceil() as u64).max(1);
    loop {
        for _ in 0..chunk {
            sim.step()?;
        }
        let ke = kinetic(sim);
        if sim.time >= FILL_MIN_S && ke < threshold {
            break;
        }
        if verbose && sim.step % (20 * chunk) < chunk {
            eprintln!(
                "  {name} filling: t {:.3} s, kinetic energy {ke:.3e} J (settled below {threshold:.3e} J), wall {:.0} s",
                sim.time,
                wall()
            );
        }
        if sim.time > FILL_MAX_S {
            bail!(
                "binder {name}: the mix did not settle within {FILL_MAX_S} s (kinetic energy \
                 {ke:.3e} J, threshold {threshold:.3e} J = coarse.settle_energy_fraction x M g <d>)"
            );
        }
    }
    if verbose {
        eprintln!(
            "  {name} settled after {:.3} s ({} steps of {:.3e} s), wall {:.0} s",
            sim.time,
            sim.step,
            sim.dt,
            wall()
        );
    }
    let p = &sim.particles;
    let z_top = (0..n)
        .map(|i| p.pos[i].z + p.radius[i])
        .fold(f64::MIN, f64::max);
    sim.walls[top].shape = Shape::Plane {
        point: Vec3::new(0.0, 0.0, z_top),
        normal: Vec3::new(0.0, 0.0, -1.0),
    };
    Ok(z_top)
}

fn kinetic(sim: &Simulation) -> f64 {
    let p = &sim.particles;
    (0..p.len())
        .map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> CoarseConfig {
        let text = format!(
            "[coarse]\nclosure_file = \"unused\"\nmould_diameter_m = 0.04\nspecimen_mass_kg = 0.02\n{}[[binder]]\nname = \"b240\"\neta_fl_pa_s = 0.24\n",
            include_str!("../tests/data/small_mould_mix.toml")
        );
        crate::config::load(&text, None).unwrap().0
    }

    #[test]
    fn saves_at_once_never_leave_a_torn_file_or_a_temporary() {
        // Two writers saving the same specimen at once, and a reader: with one shared
        // temporary name a writer renames the file the other is still writing (and the
        // other's rename then fails); with a name per save every read finds a whole file.
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("b240").join("filling.bin");
        let sim = crate::run::tests_support::two_spheres();
        save(&path, "k", &sim, 0.01).unwrap();
        let first = std::fs::read(&path).unwrap();
        std::thread::scope(|s| {
            for _ in 0..2 {
                s.spawn(|| {
                    for _ in 0..50 {
                        save(&path, "k", &sim, 0.01).unwrap();
                    }
                });
            }
            s.spawn(|| {
                for _ in 0..200 {
                    assert_eq!(std::fs::read(&path).unwrap(), first);
                }
            });
        });
        let (back, z) = load(&path, "k").unwrap();
        assert_eq!((back.particles.len(), z), (2, 0.01));
        assert!(load(&path, "other key").is_none());
        let names: Vec<_> = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["filling.bin"]);
    }

    #[test]
    fn the_key_follows_the_scene_and_the_threshold() {
        let c = cfg();
        let k = key("scene a", &c);
        assert_eq!(k, key("scene a", &c));
        assert_ne!(k, key("scene b", &c));
        let mut c2 = c.clone();
        c2.settle_energy_fraction *= 2.0;
        assert_ne!(k, key("scene a", &c2));
    }
}
