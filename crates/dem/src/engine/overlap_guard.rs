//! The overlap guard (issue 9): a run whose largest overlap passes a fraction of the
//! smaller diameter has left the regime the Hertz law describes (a material too soft for
//! its impact speeds, a time step too long for the stiffness, a blown-up packing) and stops
//! with a diagnostic, like the speed guard.
//!
//! It is checked every [`GUARD_EVERY_STEPS`] steps by one read-only pass over the pair
//! list and the walls, outside the force kernel, so it changes no result and costs about
//! one pair walk per 64 steps. An overlap that grows past the bound between two checks is
//! still caught at the next one: a failing run does not heal.
//!
//! The pass asks only whether any overlap passes the bound, on every thread (a yes/no has
//! no summation order, so any thread count gives the same answer); the deepest overlap,
//! with the first of equals in list order as before, is looked for only to write the
//! message of a failing run. Run on one thread, the check was the last serial piece of the
//! step: 0.7 % of a 1-thread step at 180,000 spheres (perf), so about 1.5 % of a
//! 2-thread one.
use crate::engine::simulation::Simulation;
use crate::error::{DemError, Result};
use crate::search::neighbour::CHUNK;
use rayon::prelude::*;

/// Steps between two checks.
pub const GUARD_EVERY_STEPS: u64 = 64;

/// Default bound, as a fraction of the smaller diameter. The guard is for runs that went
/// wrong, which pass any bound within steps; a sound but soft scene must get through: the
/// compactor's small test mould (reduced stiffness, forced) reaches 0.10 and the stability
/// matrix's 1 MPa box with 1 m/s collisions 0.16, both stable. Hertz theory stopped holding
/// long before; the output columns (`mean_overlap_fraction`) and the drivers' own bounds
/// (0.005 d of mean overlap) are where that is checked.
pub const DEFAULT_MAX_OVERLAP_FRACTION: f64 = 0.25;

/// The deepest overlap of a state.
#[derive(Debug, Clone, PartialEq)]
pub struct WorstOverlap {
    /// Overlap over the smaller diameter (a wall's counts as infinitely large).
    pub fraction: f64,
    pub overlap_m: f64,
    /// Particle id.
    pub a: u32,
    /// The other particle's id, or the wall's name.
    pub b: String,
}

impl Simulation {
    /// The deepest particle-particle or particle-wall overlap, relative to the smaller
    /// diameter (None with no contact at all). Non-finite states are the speed guard's.
    pub fn worst_overlap(&self) -> Option<WorstOverlap> {
        let p = &self.particles;
        let mut worst: Option<WorstOverlap> = None;
        let mut consider = |fraction: f64, overlap_m: f64, a: u32, b: &dyn Fn() -> String| {
            if worst.as_ref().is_none_or(|w| fraction > w.fraction) {
                worst = Some(WorstOverlap {
                    fraction,
                    overlap_m,
                    a,
                    b: b(),
                });
            }
        };
        for (i, j, overlap) in self.pair_overlaps() {
            let fraction = self.overlap_fraction(i, j, overlap);
            consider(fraction, overlap, p.id[i], &|| {
                format!("particle {}", p.id[j])
            });
        }
        for w in &self.walls {
            let placed = w.placed(self.time);
            for i in 0..p.len() {
                if let Some(t) = placed.touch(&p.pos[i], p.radius[i]) {
                    let fraction = t.overlap / (2.0 * p.radius[i]);
                    consider(fraction, t.overlap, p.id[i], &|| {
                        format!("wall `{}`", w.body.name)
                    });
                }
            }
        }
        worst
    }

    /// Whether any pair or wall overlap passes `bound` (or is not a number), decided on
    /// all threads.
    pub fn any_overlap_above(&self, bound: f64) -> bool {
        let p = &self.particles;
        let placed: Vec<_> = self.walls.iter().map(|w| w.placed(self.time)).collect();
        let above = |fraction: f64| fraction > bound || fraction.is_nan();
        (0..p.len()).into_par_iter().with_min_len(CHUNK).any(|i| {
            self.row_overlaps(i)
                .any(|(i, j, ov)| above(self.overlap_fraction(i, j, ov)))
                || placed.iter().any(|pl| {
                    pl.touch(&p.pos[i], p.radius[i])
                        .is_some_and(|t| above(t.overlap / (2.0 * p.radius[i])))
                })
        })
    }

    /// Stop when the deepest overlap passes `max_overlap_fraction`.
    pub(crate) fn check_overlaps(&self) -> Result<()> {
        if !self.any_overlap_above(self.max_overlap_fraction) {
            return Ok(());
        }
        match self.worst_overlap() {
            Some(w) if w.fraction > self.max_overlap_fraction || w.fraction.is_nan() => {
                Err(DemError::Unstable {
                    step: self.step,
                    message: format!(
                        "particle id {} and {} overlap by {:.4e} m, {:.4} of the smaller diameter \
                     (bound contact.max_overlap_fraction = {}): the material is too soft for \
                     the impact speeds, the time step too long, or the packing blew up",
                        w.a, w.b, w.overlap_m, w.fraction, self.max_overlap_fraction
                    ),
                })
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::error::DemError;
    use crate::io::scene::Scene;

    /// Two spheres meeting head-on at 1 m/s (examples/two_spheres.toml) reach a peak
    /// overlap of at most 3.0e-6 m, 1.49e-3 of the diameter (undamped Hertz,
    /// (15 m* v^2 / (16 E* sqrt(R*)))^(2/5); damping lowers it): a bound of 1e-3 stops the
    /// run at a check step naming both, and the default bound lets it through. The build
    /// refuses that bound at the declared 1 m/s (`Scene::build`'s collision check); declared
    /// at 0.5 m/s (8.6e-4 d), the scene builds and the guard has to catch the collision.
    fn two_spheres(time: &str, contact: &str) -> String {
        format!(
            "schema_version = 1\n[time]\nduration_s = 2.0e-5\ndt_s = 2.0e-9\n{time}\n{contact}\n[domain]\n\
             lo_m = [-0.01, -0.01, -0.01]\nhi_m = [0.01, 0.01, 0.01]\n[[material]]\nname = \"granite\"\n\
             [[particle]]\npos_m = [-0.0010025, 0.0, 0.0]\nvel_m_s = [0.5, 0.0, 0.0]\nradius_m = 0.001\n\
             [[particle]]\npos_m = [0.0010025, 0.0, 0.0]\nvel_m_s = [-0.5, 0.0, 0.0]\nradius_m = 0.001\n"
        )
    }

    fn run(text: &str) -> (Result<(), DemError>, f64) {
        let (mut sim, info) = Scene::from_toml(text, "t").unwrap().build().unwrap();
        let mut worst = 0.0f64;
        for _ in 0..info.steps {
            if let Some(w) = sim.worst_overlap() {
                worst = worst.max(w.fraction);
            }
            if let Err(e) = sim.step() {
                return (Err(e), worst);
            }
        }
        (Ok(()), worst)
    }

    #[test]
    fn a_deep_overlap_stops_the_run_at_a_check_step_naming_both_particles() {
        let (ok, worst) = run(&two_spheres("", ""));
        assert!(ok.is_ok());
        assert!(
            worst > 1.0e-3 && worst < 1.49e-3,
            "peak overlap fraction {worst}"
        );
        let tight = "[contact]\nmax_initial_overlap_fraction = 0.0\nmax_overlap_fraction = 1.0e-3";
        match Scene::from_toml(&two_spheres("", tight), "t")
            .unwrap()
            .build()
        {
            Err(DemError::CollisionOverlap {
                overlap_fraction, ..
            }) => assert!(
                (overlap_fraction - 1.493e-3).abs() < 1e-6,
                "{overlap_fraction}"
            ),
            other => panic!("not refused up front: {:?}", other.map(|_| ())),
        }
        let (err, _) = run(&two_spheres("max_impact_speed_m_s = 0.5", tight));
        match err {
            Err(DemError::Unstable { step, message }) => {
                assert_eq!(step % super::GUARD_EVERY_STEPS, 0);
                assert!(
                    message.contains("particle id 0 and particle 1")
                        || message.contains("particle id 1 and particle 0"),
                    "{message}"
                );
                assert!(
                    message.contains("contact.max_overlap_fraction = 0.001"),
                    "{message}"
                );
            }
            other => panic!("expected the overlap guard, got {other:?}"),
        }
    }

    /// The parallel yes/no agrees with the deepest overlap at every bound, for pairs and for
    /// the three wall shapes (the mini gyratory mould: cylinder, two discs), while the
    /// plate drives the spheres together, on one thread and on two.
    #[test]
    fn the_parallel_check_agrees_with_the_deepest_overlap() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/mini_gyratory.toml"
        );
        // Pushed harder and run longer than the example, so the bottom plate drives the
        // spheres into each other and the walls.
        let text = std::fs::read_to_string(path)
            .unwrap()
            .replace("duration_s = 5.0e-3", "duration_s = 1.0e-2")
            .replace("force_n = [0.0, 0.0, 0.05]", "force_n = [0.0, 0.0, 1.0]");
        let (mut sim, info) = Scene::from_toml(&text, "mini").unwrap().build().unwrap();
        let (mut checks, mut wall_worst, mut above) = (0, 0, 0);
        for step in 0..info.steps {
            sim.step().unwrap();
            if step % 100 != 0 {
                continue;
            }
            let worst = sim.worst_overlap();
            if let Some(w) = &worst {
                wall_worst += usize::from(w.b.starts_with("wall"));
            }
            let deepest = worst.map_or(0.0, |w| w.fraction);
            for bound in [0.0, 0.5 * deepest, deepest, 1.0e-3, 0.25] {
                let want = deepest > bound;
                above += usize::from(want);
                for threads in [1, 2] {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .unwrap();
                    let got = pool.install(|| sim.any_overlap_above(bound));
                    assert_eq!(got, want, "step {step}, bound {bound}, {threads} threads");
                    checks += 1;
                }
            }
        }
        // The test saw both answers, and deepest overlaps on walls as well as between spheres.
        assert!(
            checks > 0 && above > 0 && above < checks / 2,
            "{above} of {checks}"
        );
        assert!(wall_worst > 0, "no wall overlap was the deepest");
    }

    #[test]
    fn the_bound_is_checked_against_the_initial_one() {
        let e = Scene::from_toml(
            &two_spheres(
                "",
                "[contact]\nmax_initial_overlap_fraction = 0.02\nmax_overlap_fraction = 0.01",
            ),
            "t",
        )
        .unwrap()
        .build()
        .err()
        .unwrap();
        assert_eq!(
            e.to_string(),
            "invalid value for `contact.max_overlap_fraction`: must be in \
             [contact.max_initial_overlap_fraction = 0.02, 1], got 0.01"
        );
    }
}
