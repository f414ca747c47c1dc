//! The engine's state and its velocity-Verlet step with deterministic force assembly.
//!
//! Determinism: every sum over particles or pairs happens in an order fixed by the data,
//! never by the thread count. Pair forces are added to each particle in increasing pair
//! index. On one thread that is a plain scatter loop; on more threads each block of
//! particles adds its pairs in that same order (`block_assembly`), so the floating-point
//! sums are identical bit for bit. Reductions (wall forces, energies) use
//! partial sums over fixed chunks of [`CHUNK`] particles combined in chunk order.
use crate::engine::pair_kernel::{
    evaluate_rows, KernelLanes, PairCtx, PartnerPrefetch, PARTNER_PREFETCH_MIN_PARTICLES,
};
use crate::error::{DemError, Result};
use crate::geometry::bodies::RigidGroup;
use crate::geometry::domain::Domain;
use crate::geometry::particles::{Particles, FREE};
use crate::geometry::walls::Wall;
use crate::physics::hertz_mindlin::ContactLaw;
use crate::physics::lubrication::LubricationLaw;
use crate::physics::material::{DampingModel, Material, PairConstants};
use crate::search::block_assembly::Blocks;
use crate::search::neighbour::{NeighbourSearch, PairList, CHUNK};
use crate::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The largest multiple-time-stepping period of the coating accepted
/// ([`Simulation::set_lubrication_every_steps`]): a Hertz contact lasts some tens of steps
/// at the engine's safety factor, and an impulse spanning several contacts would no longer
/// be a slowly varying force.
pub const MAX_LUBRICATION_EVERY_STEPS: u32 = 100;

/// `k` if it is a multiple-time-stepping period the engine accepts, else what is wrong with
/// it (for the caller to prefix with the field that gave it).
pub fn check_lubrication_every_steps(k: u32) -> std::result::Result<u32, String> {
    if (1..=MAX_LUBRICATION_EVERY_STEPS).contains(&k) {
        Ok(k)
    } else {
        Err(format!(
            "must be an integer in 1..={MAX_LUBRICATION_EVERY_STEPS}, got {k}"
        ))
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Simulation {
    pub particles: Particles,
    pub domain: Domain,
    pub materials: Vec<Material>,
    pub damping: DampingModel,
    /// Pair constants, row-major over material ids.
    pub pair_table: Vec<PairConstants>,
    pub walls: Vec<Wall>,
    /// Rigid group g (g >= 1 in `Particles::group`) is `groups[g - 1]`.
    pub groups: Vec<RigidGroup>,
    pub gravity: Vec3,
    /// The time step; change it with [`Simulation::set_dt`], which keeps the clock going.
    pub dt: f64,
    pub step: u64,
    pub time: f64,
    /// (step, time) at the last change of dt: time = origin time + (step - origin step) dt,
    /// so a constant dt gives step x dt exactly (no summed rounding) and a change of dt
    /// mid-run does not send the clock (and the walls' prescribed motions) back.
    clock_origin: (u64, f64),
    pub neighbours: NeighbourSearch,
    /// The neighbour list and each pair's tangential history. Code that writes
    /// `pairs.hist` directly must call [`Simulation::histories_edited`] afterwards.
    pub pairs: PairList,
    /// Tangential history of particle-wall contacts, index i * n_walls + w.
    pub wall_hist: Vec<Vec3>,
    /// A free particle faster than this stops the run.
    pub max_speed_m_s: f64,
    /// An overlap deeper than this fraction of the smaller diameter stops the run
    /// (`overlap_guard.rs`).
    pub max_overlap_fraction: f64,
    /// Lubrication by an interstitial fluid or coating; None for a dry scene.
    pub lubrication: Option<LubricationLaw>,
    /// Multiple time stepping of the coating (r-RESPA's impulse form): the lubrication
    /// forces between spheres act on the steps that are multiples of k, as k steps' worth
    /// of impulse, and not on the others; the contacts (and the walls' coating) act every
    /// step. 1 (the default) is the plain explicit step. The coating's forces are 1e-4 to
    /// 4e-4 of the contact forces in the compactor and change slowly against them, which
    /// is what makes this a candidate lever (docs/performance.md); the explicit lubrication limit
    /// then holds for k dt ([`crate::engine::timestep::lubrication_step`]).
    lubrication_every_steps: u32,
    /// Mechanical energy at t = 0 (for the dissipation balance).
    pub initial_energy_j: f64,
    #[serde(skip)]
    scratch: Scratch,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    /// The particle blocks of the parallel force assembly, for the current list.
    blocks: Option<Blocks>,
    /// The contact law of every particle pair when the particles share one material (set
    /// at rebuilds; lets the pair kernel skip per-pair constants).
    uniform_law: Option<ContactLaw>,
    /// Per listed pair, 0 where its history is known to be zero (see
    /// `pair_kernel::evaluate_rows`); all 1 after a rebuild or a restart.
    maybe_hist: Vec<u8>,
    /// Per listed pair, the particle whose row holds it (lets the kernel walk the pairs in
    /// one flat loop); made when the list is new to it.
    owner: Vec<u32>,
    /// The pair kernel's lanes, one per block.
    lanes: Vec<KernelLanes>,
    /// Per listed pair, whether it can touch before the next rebuild (made when the coating
    /// acts every k > 1 steps and the list is new to it; `near_contact_flags`).
    near_contact: Vec<u8>,
}

/// A particle's force and torque before any interaction: its weight if free, zero if it
/// belongs to a rigid body (whose weight the body's own law carries).
#[inline(always)]
fn reset_force(group: u32, mass: f64, gravity: Vec3) -> (Vec3, Vec3) {
    let f = if group == FREE {
        mass * gravity
    } else {
        Vec3::zeros()
    };
    (f, Vec3::zeros())
}

/// Split `v` into consecutive mutable pieces at `bounds` (bounds[0] = 0, last = len).
pub(crate) fn split_at_bounds<'a, T>(mut v: &'a mut [T], bounds: &[usize]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(bounds.len());
    for w in bounds.windows(2) {
        let (a, b) = v.split_at_mut(w[1] - w[0]);
        out.push(a);
        v = b;
    }
    out
}

/// Sum f(i) over 0..n in fixed chunks combined in order (thread-count independent).
pub fn fixed_sum<F: Fn(usize) -> f64 + Sync>(n: usize, f: F) -> f64 {
    let parts: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>())
        .collect();
    parts.iter().sum()
}

impl Simulation {
    /// Assemble a simulation; call [`Simulation::initialize`] before stepping.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        particles: Particles,
        domain: Domain,
        materials: Vec<Material>,
        damping: DampingModel,
        walls: Vec<Wall>,
        groups: Vec<RigidGroup>,
        gravity: Vec3,
        dt: f64,
        skin: f64,
        max_speed_m_s: f64,
    ) -> Self {
        let nm = materials.len();
        let mut pair_table = Vec::with_capacity(nm * nm);
        for a in &materials {
            for b in &materials {
                pair_table.push(PairConstants::new(a, b, damping));
            }
        }
        Simulation {
            particles,
            domain,
            materials,
            damping,
            pair_table,
            walls,
            groups,
            gravity,
            dt,
            step: 0,
            time: 0.0,
            clock_origin: (0, 0.0),
            neighbours: NeighbourSearch::new(skin, 0.0),
            pairs: PairList::default(),
            wall_hist: Vec::new(),
            max_speed_m_s,
            max_overlap_fraction: crate::engine::overlap_guard::DEFAULT_MAX_OVERLAP_FRACTION,
            lubrication: None,
            lubrication_every_steps: 1,
            initial_energy_j: 0.0,
            scratch: Scratch::default(),
        }
    }

    /// Change the time step from the current step on; the clock continues from now. (In engine
    /// versions before the clock fix the time was step x dt, so lowering dt mid-run sent it back: the compactor's
    /// model-4 curves of runs whose dt was lowered after the filling have time_s short by
    /// the filling's steps x the dt difference.)
    pub fn set_dt(&mut self, dt: f64) {
        self.clock_origin = (self.step, self.time);
        self.dt = dt;
    }

    /// Add lubrication (call before [`Simulation::initialize`]): the neighbour list then
    /// covers contact + h_max.
    pub fn set_lubrication(&mut self, law: LubricationLaw) {
        self.neighbours.extra = law.h_max_m;
        self.lubrication = Some(law);
    }

    /// Apply the coating's forces between spheres every `k` steps (k >= 1; see the field).
    pub fn set_lubrication_every_steps(&mut self, k: u32) {
        if let Err(e) = check_lubrication_every_steps(k) {
            panic!("lubrication_every_steps {e}");
        }
        self.lubrication_every_steps = k;
    }

    /// The multiple-time-stepping period of the coating (1: every step).
    pub fn lubrication_every_steps(&self) -> u32 {
        self.lubrication_every_steps
    }

    /// The factor on the lubrication forces between spheres at the current step: 1 every
    /// step when k = 1; with k > 1, k on the steps that are multiples of k and 0 between.
    fn lubrication_impulse(&self) -> f64 {
        let k = self.lubrication_every_steps.max(1);
        if k == 1 {
            1.0
        } else if self.step % k as u64 == 0 {
            k as f64
        } else {
            0.0
        }
    }

    /// Build the neighbour list and the forces at t = 0 (history not advanced).
    pub fn initialize(&mut self) {
        self.wall_hist = vec![Vec3::zeros(); self.particles.len() * self.walls.len()];
        self.rebuild_neighbours();
        self.compute_forces(0.0);
        self.initial_energy_j = 0.0;
        self.initial_energy_j = self.energy().mechanical_j();
    }

    /// Rebuild the neighbour list now, skin or not (the bench times the search with it;
    /// the particles are re-sorted, so call [`Simulation::compute_forces`] before stepping
    /// on from a state that matters).
    pub fn rebuild_now(&mut self) {
        self.rebuild_neighbours();
    }

    fn rebuild_neighbours(&mut self) {
        let perm = self
            .neighbours
            .rebuild(&mut self.particles, &self.domain, &mut self.pairs);
        let nw = self.walls.len();
        if nw > 0 {
            let old = std::mem::take(&mut self.wall_hist);
            self.wall_hist = perm
                .iter()
                .flat_map(|&o| old[o as usize * nw..(o as usize + 1) * nw].iter().copied())
                .collect();
        }
        for (g, grp) in self.groups.iter_mut().enumerate() {
            let gid = g as u32 + 1;
            grp.members = (0..self.particles.len() as u32)
                .filter(|&i| self.particles.group[i as usize] == gid)
                .collect();
        }
        self.scratch.blocks = None;
        self.scratch.maybe_hist.clear();
        self.scratch.owner.clear();
        self.scratch.near_contact.clear();
        let m = &self.particles.material;
        let nm = self.materials.len();
        self.scratch.uniform_law = m
            .first()
            .filter(|&&a| m.iter().all(|&b| b == a))
            .map(|&a| self.pair_table[a as usize * (nm + 1)].law());
        self.fill_pair_stiffness();
    }

    /// Per-pair k_n and sqrt(m* k_n) for the current list.
    fn fill_pair_stiffness(&mut self) {
        let p = &self.particles;
        let pl = &self.pairs;
        let nm = self.materials.len();
        let table = &self.pair_table;
        let n = p.len();
        let parts: Vec<(Vec<f64>, Vec<f64>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (mut a, mut b) = (Vec::new(), Vec::new());
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    for q in pl.row(i) {
                        let j = pl.partner[q] as usize;
                        let (ri, rj, mi, mj) = (p.radius[i], p.radius[j], p.mass[i], p.mass[j]);
                        // A member of a driven body moves as if infinitely heavy: the
                        // effective mass is the free partner's (as LAMMPS does for frozen atoms).
                        let m_eff = match (p.group[i] == FREE, p.group[j] == FREE) {
                            (true, false) => mi,
                            (false, true) => mj,
                            _ => mi * mj / (mi + mj),
                        };
                        let pc = &table[p.material[i] as usize * nm + p.material[j] as usize];
                        let (kn, smk) = pc.stiffness(ri * rj / (ri + rj), m_eff);
                        a.push(kn);
                        b.push(smk);
                    }
                }
                (a, b)
            })
            .collect();
        let (mut kn, mut smk) = (Vec::with_capacity(pl.len()), Vec::with_capacity(pl.len()));
        for (a, b) in parts {
            kn.extend(a);
            smk.extend(b);
        }
        self.pairs.kn = kn;
        self.pairs.sqrt_mk = smk;
    }

    /// One velocity-Verlet step of length dt.
    pub fn step(&mut self) -> Result<()> {
        let dt = self.dt;
        let h = 0.5 * dt;
        // First half kick and drift; the Verlet-skin check rides along (one pass over pos),
        // and so does the reset of the forces to gravity for this step's accumulation.
        let lim2 = 0.25 * self.neighbours.skin * self.neighbours.skin;
        let stale = self.neighbours.ref_pos.len() != self.particles.len();
        if stale {
            self.neighbours.ref_pos.clone_from(&self.particles.pos);
        }
        let g = self.gravity;
        let mut moved_too_far = {
            let p = &mut self.particles;
            p.vel
                .par_chunks_mut(CHUNK)
                .zip(p.omega.par_chunks_mut(CHUNK))
                .zip(p.pos.par_chunks_mut(CHUNK))
                .zip(p.force.par_chunks_mut(CHUNK))
                .zip(p.torque.par_chunks_mut(CHUNK))
                .zip(p.inv_mass.par_chunks(CHUNK))
                .zip(p.inv_inertia.par_chunks(CHUNK))
                .zip(p.mass.par_chunks(CHUNK))
                .zip(p.group.par_chunks(CHUNK))
                .zip(self.neighbours.ref_pos.par_chunks(CHUNK))
                .map(|(((((((((v, w), x), f), t), im), ii), m), grp), x0)| {
                    // Every slice cut to one length: one bounds check covers them all.
                    let len = v.len();
                    let (w, x, f, t) = (&mut w[..len], &mut x[..len], &mut f[..len], &mut t[..len]);
                    let (im, ii, m, grp, x0) =
                        (&im[..len], &ii[..len], &m[..len], &grp[..len], &x0[..len]);
                    let mut far = false;
                    for k in 0..len {
                        if grp[k] == FREE {
                            v[k] += (h * im[k]) * f[k];
                            w[k] += (h * ii[k]) * t[k];
                            x[k] += dt * v[k];
                            far |= (x[k] - x0[k]).norm_squared() > lim2;
                        }
                        (f[k], t[k]) = reset_force(grp[k], m[k], g);
                    }
                    far
                })
                .reduce(|| false, |a, b| a || b)
        } || stale;
        for grp in &mut self.groups {
            grp.body.half_kick(dt);
            let d = grp.body.drift(dt);
            let v = grp.body.current_velocity();
            for &m in &grp.members {
                let m = m as usize;
                self.particles.pos[m] += d;
                self.particles.vel[m] = v;
                self.particles.omega[m] = Vec3::zeros();
                moved_too_far |= self
                    .neighbours
                    .ref_pos
                    .get(m)
                    .is_none_or(|x0| (self.particles.pos[m] - x0).norm_squared() > lim2);
            }
        }
        for w in &mut self.walls {
            w.body.half_kick(dt);
            w.body.drift(dt);
        }
        self.step += 1;
        self.time = self.clock_origin.1 + (self.step - self.clock_origin.0) as f64 * dt;
        if moved_too_far {
            self.rebuild_neighbours();
        }
        self.accumulate_forces(dt);
        let bound2 = self.max_speed_m_s * self.max_speed_m_s;
        let bad = {
            let p = &mut self.particles;
            p.vel
                .par_chunks_mut(CHUNK)
                .zip(p.omega.par_chunks_mut(CHUNK))
                .zip(p.force.par_chunks(CHUNK))
                .zip(p.torque.par_chunks(CHUNK))
                .zip(p.inv_mass.par_chunks(CHUNK))
                .zip(p.inv_inertia.par_chunks(CHUNK))
                .zip(p.group.par_chunks(CHUNK))
                .enumerate()
                .filter_map(|(c, ((((((v, w), f), t), im), ii), g))| {
                    let len = v.len();
                    let (w, f, t) = (&mut w[..len], &f[..len], &t[..len]);
                    let (im, ii, g) = (&im[..len], &ii[..len], &g[..len]);
                    let mut first_bad = None;
                    for k in 0..len {
                        if g[k] == FREE {
                            v[k] += (h * im[k]) * f[k];
                            w[k] += (h * ii[k]) * t[k];
                            let s2 = v[k].norm_squared();
                            if first_bad.is_none()
                                && !(s2 <= bound2 && w[k].norm_squared().is_finite())
                            {
                                first_bad = Some(c * CHUNK + k);
                            }
                        }
                    }
                    first_bad
                })
                .min()
        };
        for grp in &mut self.groups {
            grp.body.half_kick(dt);
            grp.body.account_work(dt);
        }
        for w in &mut self.walls {
            w.body.half_kick(dt);
            w.body.account_work(dt);
        }
        if let Some(i) = bad {
            let p = &self.particles;
            return Err(DemError::Unstable {
                step: self.step,
                message: format!(
                    "particle id {} has speed {:.4e} m/s (bound max_speed_m_s = {:.4e}), \
                     position {:?} m, force {:?} N, omega {:?} rad/s",
                    p.id[i],
                    p.vel[i].norm(),
                    self.max_speed_m_s,
                    p.pos[i].as_slice(),
                    p.force[i].as_slice(),
                    p.omega[i].as_slice()
                ),
            });
        }
        for b in self.bodies() {
            if !b.force.iter().all(|v| v.is_finite())
                || !b.current_velocity().iter().all(|v| v.is_finite())
            {
                return Err(DemError::Unstable {
                    step: self.step,
                    message: format!("body `{}` has a non-finite force or velocity", b.name),
                });
            }
        }
        if self.step % crate::engine::overlap_guard::GUARD_EVERY_STEPS == 0 {
            self.check_overlaps()?;
        }
        Ok(())
    }

    /// All driven bodies: walls first, then rigid groups.
    pub fn bodies(&self) -> impl Iterator<Item = &crate::geometry::bodies::Body> {
        self.walls
            .iter()
            .map(|w| &w.body)
            .chain(self.groups.iter().map(|g| &g.body))
    }

    /// Forces and torques at the current state; `dt_hist` advances the tangential history
    /// (0 at set-up, as LIGGGHTS/LAMMPS do).
    pub fn compute_forces(&mut self, dt_hist: f64) {
        let g = self.gravity;
        {
            let p = &mut self.particles;
            p.force
                .par_chunks_mut(CHUNK)
                .zip(p.torque.par_chunks_mut(CHUNK))
                .zip(p.mass.par_chunks(CHUNK))
                .zip(p.group.par_chunks(CHUNK))
                .for_each(|(((f, t), m), grp)| {
                    for k in 0..f.len() {
                        (f[k], t[k]) = reset_force(grp[k], m[k], g);
                    }
                });
        }
        self.accumulate_forces(dt_hist);
    }

    /// Add pair, wall and body forces to forces already reset to gravity.
    fn accumulate_forces(&mut self, dt_hist: f64) {
        // Three walks compiled apart, so that each is the loop it needs: dry, lubricated
        // with the coating acting, and lubricated on a contacts-only step (multiple time
        // stepping: the coating's branch tested in the loop cost a few % at k = 1).
        match (
            self.lubrication.is_some(),
            self.lubrication_impulse() != 0.0,
        ) {
            (true, true) => self.pair_forces::<true, true>(dt_hist),
            (true, false) => self.pair_forces::<true, false>(dt_hist),
            (false, _) => self.pair_forces::<false, false>(dt_hist),
        }
        self.wall_forces(dt_hist);
        for grp in &mut self.groups {
            let mut f = Vec3::zeros();
            for &m in &grp.members {
                f += self.particles.force[m as usize];
            }
            grp.body.force = f;
        }
    }

    pub(crate) fn pair_ctx(&self, dt: f64) -> PairCtx<'_> {
        let p = &self.particles;
        PairCtx {
            pos: &p.pos,
            vel: &p.vel,
            omega: &p.omega,
            radius: &p.radius,
            material: &p.material,
            kn: &self.pairs.kn,
            sqrt_mk: &self.pairs.sqrt_mk,
            table: &self.pair_table,
            nm: self.materials.len(),
            shifts: self.domain.shift_table(),
            dt,
            lubrication: self.lubrication,
            lubrication_impulse: self.lubrication_impulse(),
            near_contact: &self.scratch.near_contact,
            uniform_law: self.scratch.uniform_law,
            partner_prefetch: None,
        }
    }

    /// Pair forces and torques, and the histories advanced: a scatter in list order on one
    /// thread, particle blocks on several (`block_assembly`: bit-identical to one thread).
    #[inline(never)]
    fn pair_forces<const LUB: bool, const COAT: bool>(&mut self, dt: f64) {
        let n = self.particles.len();
        // Blocks of fewer particles would be mostly cross pairs (each evaluated twice).
        let nblocks = rayon::current_num_threads().min(n / 128).max(1);
        let mut force = std::mem::take(&mut self.particles.force);
        let mut torque = std::mem::take(&mut self.particles.torque);
        let mut hist = std::mem::take(&mut self.pairs.hist);
        let mut maybe_hist = self.take_maybe_hist();
        let owner = self.take_owner();
        let mut lanes = std::mem::take(&mut self.scratch.lanes);
        lanes.resize_with(nblocks, KernelLanes::default);
        if LUB
            && self.lubrication_every_steps > 1
            && self.scratch.near_contact.len() != self.pairs.len()
        {
            self.scratch.near_contact = self.near_contact_flags();
        }
        let mut blocks = match self.scratch.blocks.take() {
            Some(b) if b.count() == nblocks => Some(b),
            _ if nblocks > 1 => Some(Blocks::new(&self.pairs, n, nblocks)),
            _ => None,
        };
        let ctx = PairCtx {
            partner_prefetch: (LUB || n >= PARTNER_PREFETCH_MIN_PARTICLES)
                .then(|| PartnerPrefetch::of(&force, &torque)),
            ..self.pair_ctx(dt)
        };
        if let Some(blocks) = &mut blocks {
            blocks.assemble::<LUB, COAT>(
                &ctx,
                &self.pairs,
                &owner,
                &mut lanes,
                &mut hist,
                &mut maybe_hist,
                &mut force,
                &mut torque,
            );
        } else {
            // Cut to one length: one bounds check per sphere covers its force and torque.
            let (force, torque) = (&mut force[..n], &mut torque[..n]);
            evaluate_rows::<LUB, COAT, _>(
                &ctx,
                &self.pairs,
                &owner,
                &mut lanes[0],
                0..n,
                &mut hist,
                &mut maybe_hist,
                0,
                |_, i, j, load| {
                    force[i] += load.force;
                    force[j] -= load.force;
                    torque[i] += load.torque_i;
                    torque[j] += load.torque_j;
                },
            );
        }
        self.scratch.blocks = blocks;
        self.particles.force = force;
        self.particles.torque = torque;
        self.pairs.hist = hist;
        self.scratch.maybe_hist = maybe_hist;
        self.scratch.owner = owner;
        self.scratch.lanes = lanes;
    }

    /// Per listed pair, 1 if its gap at the last rebuild (positions `ref_pos`) is below the
    /// skin (with 1e-6 of margin for rounding), else 0. Every particle has moved less than
    /// half a skin since that rebuild (or the list would have been rebuilt), so a pair
    /// marked 0 cannot touch before the next one; and its tangential history is zero (a
    /// pair that touched in an earlier list was near in that list and was visited when it
    /// separated). Made from `ref_pos`, not the current positions, so that a run resumed
    /// from a checkpoint makes the same flags as the uninterrupted run.
    fn near_contact_flags(&self) -> Vec<u8> {
        let p = &self.particles;
        let pl = &self.pairs;
        let x0 = &self.neighbours.ref_pos;
        let shifts = self.domain.shift_table();
        let reach = self.neighbours.skin * (1.0 + 1e-6);
        let n = p.len();
        let parts: Vec<Vec<u8>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut flags = Vec::new();
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    for q in pl.row(i) {
                        let j = pl.partner[q] as usize;
                        let d = (x0[j] + shifts[pl.shift[q] as usize] - x0[i]).norm();
                        flags.push((d - p.radius[i] - p.radius[j] < reach) as u8);
                    }
                }
                flags
            })
            .collect();
        parts.concat()
    }

    /// Each listed pair's row (made when the list is new to it).
    fn take_owner(&mut self) -> Vec<u32> {
        let mut owner = std::mem::take(&mut self.scratch.owner);
        if owner.len() != self.pairs.len() {
            owner.clear();
            for i in 0..self.particles.len() {
                owner.extend(self.pairs.row(i).map(|_| i as u32));
            }
        }
        owner
    }

    /// Tell the engine that `pairs.hist` was written from outside: its record of which
    /// histories are zero (which lets out-of-contact pairs skip theirs) starts again.
    pub fn histories_edited(&mut self) {
        self.scratch.maybe_hist.clear();
    }

    /// The history flags for this step (all 1 when the list is new to them).
    fn take_maybe_hist(&mut self) -> Vec<u8> {
        let mut flags = std::mem::take(&mut self.scratch.maybe_hist);
        if flags.len() != self.pairs.len() {
            flags = vec![1; self.pairs.len()];
        }
        flags
    }
}
