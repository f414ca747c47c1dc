//! The batched pair kernel (`dem::engine::pair_kernel`) against the pair-by-pair evaluation of the
//! same laws (`Simulation::pair_force_now`), bit for bit: random polydisperse spheres in a
//! periodic box (several neighbour-grid levels, image shifts), random velocities, spins and
//! tangential histories (sticking and sliding contacts, rotated histories), one or two
//! materials (uniform and per-lane law constants, a frictionless pair type), both damping
//! maps, dry and lubricated, on one thread (scatter) and two or three (particle blocks with
//! cross pairs evaluated twice, `block_assembly`); and several steps on 1, 2 and 3 threads
//! (histories advancing) bit-identical.
mod common;
use common::granite;
use dem::engine::simulation::Simulation;
use dem::geometry::domain::Domain;
use dem::geometry::particles::{Particles, Sphere, FREE};
use dem::physics::lubrication::{ConstantViscosity, LogCoefficient, LubricationLaw, Viscosity};
use dem::physics::material::DampingModel;
use dem::Vec3;
use rand::{Rng, SeedableRng};

fn scene(materials: usize, damping: DampingModel, lubricated: bool, seed: u64) -> Simulation {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let l = 8e-3;
    let mut p = Particles::default();
    let mats = [granite(0.5, 0.1), granite(0.3, 0.0)];
    for _ in 0..700 {
        let r = rng.random_range(0.25e-3..0.9e-3);
        let v = |rng: &mut rand_chacha::ChaCha8Rng, s: f64| {
            Vec3::new(
                rng.random_range(-s..s),
                rng.random_range(-s..s),
                rng.random_range(-s..s),
            )
        };
        let s = Sphere {
            pos: v(&mut rng, l / 2.0) + Vec3::repeat(l / 2.0),
            vel: v(&mut rng, 3.0),
            omega: v(&mut rng, 50.0),
            radius: r,
            material: rng.random_range(0..materials) as u16,
            group: FREE,
        };
        p.push(s, mats[s.material as usize].density_kg_m3);
    }
    let domain = Domain {
        lo: Vec3::zeros(),
        hi: Vec3::repeat(l),
        periodic: [true, true, true],
    };
    let mut sim = Simulation::new(
        p,
        domain,
        mats[..materials].to_vec(),
        damping,
        vec![],
        vec![],
        Vec3::new(0.0, 0.0, -9.81),
        1e-7,
        0.1e-3,
        1e9,
    );
    if lubricated {
        sim.set_lubrication(LubricationLaw {
            viscosity: Viscosity::Constant(ConstantViscosity { eta_pa_s: 0.3 }),
            h_min_m: 0.05e-3,
            h_max_m: 0.6e-3,
            wall_h_max_m: 0.6e-3,
            log_coefficient: LogCoefficient::JeffreyOnishi,
            max_shear_rate_1_s: None,
        });
    }
    sim.initialize();
    // Histories of every size and direction: small ones stick, large ones slide, the
    // normal component exercises the rotation (series and exact root).
    for xi in sim.pairs.hist.iter_mut() {
        let m = rng.random_range(0.0..1.0f64).powi(3) * 2e-5;
        *xi = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * m;
    }
    sim.histories_edited();
    sim
}

/// Forces from the pair-by-pair path, scattered in list order as the engine does.
fn reference_forces(sim: &Simulation) -> Vec<Vec3> {
    let p = &sim.particles;
    let mut f: Vec<Vec3> = (0..p.len()).map(|i| p.mass[i] * sim.gravity).collect();
    for i in 0..p.len() {
        for q in sim.pairs.row(i) {
            if let Some(fq) = sim.pair_force_now(i, q) {
                let j = sim.pairs.partner[q] as usize;
                f[i] += fq;
                f[j] -= fq;
            }
        }
    }
    f
}

fn bits(v: &[Vec3]) -> Vec<[u64; 3]> {
    v.iter()
        .map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
        .collect()
}

#[test]
fn block_kernel_equals_pair_by_pair_bit_for_bit() {
    let mut checked = 0;
    for materials in [1, 2] {
        for damping in [DampingModel::TsujiClamped, DampingModel::Liggghts] {
            for lubricated in [false, true] {
                for threads in [1, 2, 3] {
                    let mut sim = scene(materials, damping, lubricated, 11);
                    let (contacts, _) = sim.contact_counts();
                    assert!(contacts > 1000, "scene too loose: {contacts} contacts");
                    let expect = reference_forces(&sim);
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .unwrap();
                    pool.install(|| sim.compute_forces(0.0));
                    let case = format!(
                        "materials {materials}, {damping:?}, lubricated {lubricated}, \
                         {threads} threads"
                    );
                    let got = bits(&sim.particles.force);
                    let want = bits(&expect);
                    let first = got.iter().zip(&want).position(|(a, b)| a != b);
                    assert!(
                        first.is_none(),
                        "{case}: particle {} differs: {:?} vs {:?}",
                        first.unwrap(),
                        sim.particles.force[first.unwrap()],
                        expect[first.unwrap()]
                    );
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 24);
}

fn state_bits(sim: &Simulation) -> Vec<Vec<[u64; 3]>> {
    let p = &sim.particles;
    vec![
        bits(&p.pos),
        bits(&p.vel),
        bits(&p.omega),
        bits(&p.force),
        bits(&p.torque),
        bits(&sim.pairs.hist),
    ]
}

#[test]
fn steps_on_one_two_and_three_threads_are_bit_identical() {
    // (lubricated, the coating every k steps): k = 3 skips the far pairs on two
    // steps of three.
    for (lubricated, every) in [(false, 1), (true, 1), (true, 3)] {
        let mut states = Vec::new();
        for threads in [1, 2, 3] {
            let mut sim = scene(2, DampingModel::TsujiClamped, lubricated, 5);
            if lubricated {
                sim.set_lubrication_every_steps(every);
            }
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                for _ in 0..20 {
                    sim.step().unwrap();
                }
            });
            let moving = sim.pairs.hist.iter().filter(|x| x.norm() > 0.0).count();
            assert!(moving > 100, "too few histories advance: {moving}");
            states.push(state_bits(&sim));
        }
        assert!(
            states[1] == states[0],
            "lubricated {lubricated}, every {every}: 2 threads differ"
        );
        assert!(
            states[2] == states[0],
            "lubricated {lubricated}, every {every}: 3 threads differ"
        );
    }
}

/// The coating applied every 3 steps (multiple time stepping): on the steps that are
/// multiples of 3 the forces are contact + 3 x lubrication of every pair, on the others the
/// contacts alone (the walk then visits only the pairs that can touch), bit for bit against
/// the pair-by-pair parts summed in list order, over six consecutive steps.
#[test]
fn a_coating_every_3_steps_acts_3_fold_on_every_third_step_and_not_between() {
    let mut sim = scene(2, DampingModel::TsujiClamped, true, 7);
    sim.set_lubrication_every_steps(3);
    let (mut on, mut off) = (0, 0);
    for _ in 0..6 {
        sim.step().unwrap();
        let impulse = if sim.step % 3 == 0 { 3.0 } else { 0.0 };
        let p = &sim.particles;
        let mut f: Vec<Vec3> = (0..p.len()).map(|i| p.mass[i] * sim.gravity).collect();
        let mut lubricated_pairs = 0;
        for (i, j, contact, lubrication) in sim.pair_force_split() {
            let touching = contact != Vec3::zeros();
            lubricated_pairs += (!touching) as usize;
            let fq = match (impulse == 0.0, touching) {
                (true, false) => continue,
                (true, true) => contact,
                (false, false) => impulse * lubrication,
                (false, true) => contact + impulse * lubrication,
            };
            f[i] += fq;
            f[j] -= fq;
        }
        assert!(
            lubricated_pairs > 100,
            "too few lubricated-only pairs: {lubricated_pairs}"
        );
        // This step's forces again at the same state and histories, without advancing
        // them (dt 0), as the pair-by-pair parts were taken (before: the kernel stores the
        // histories it projects, and projecting twice changes their last bits).
        sim.compute_forces(0.0);
        let worst = f
            .iter()
            .zip(&sim.particles.force)
            .map(|(a, b)| (a - b).norm() / a.norm().max(1e-30))
            .fold(0.0, f64::max);
        let differing = f
            .iter()
            .zip(&sim.particles.force)
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            bits(&f) == bits(&sim.particles.force),
            "step {} (impulse {impulse}): forces differ from the pair-by-pair parts \
             ({differing} spheres, worst relative {worst:.3e})",
            sim.step
        );
        if impulse == 0.0 {
            off += 1;
        } else {
            on += 1;
        }
    }
    assert_eq!((on, off), (2, 4));
}
