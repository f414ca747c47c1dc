//! The pair-force kernel: every listed pair, in list order, evaluated in blocks of
//! [`LANES`] pairs held as struct-of-arrays, so the laws' arithmetic runs as vector loops.
//!
//! Per block: (1) a scalar pass walks the list in one flat loop over pairs, computes each
//! pair's separation and writes the contact candidates (centre distance below r_i + r_j)
//! into the contact lanes (dry: branch-free, every pair is written and counted only if it
//! is a candidate) and, with lubrication, every pair within h_max into the lubrication
//! lanes; (2) the kept lanes gather what the laws read (radii, velocities, k_n, the law);
//! (3) branch-free loops over the lanes evaluate Hertz-Mindlin ([`hertz_mindlin`]) with
//! the torques, and the lubrication law (split around the logarithm, which stays a scalar
//! libm call so results match the scalar formula); (4) a scalar pass hands each pair's
//! force and torques, in list order, to the caller (a scatter; on several threads one per
//! block of particles, see `block_assembly`).
//!
//! The laws are the same functions the walls and the diagnostics call, with the same
//! arithmetic per pair, so results are bit-identical to evaluating pair by pair (the
//! engine's checksum tests and `dem bench`'s `state_checksum` hold this). Why blocks and not
//! a scalar loop: the scalar loop was bound by ~150 dependent floating-point operations
//! per contact (perf: 84 % of the dry step); lanes let the compiler use the vector units.
//! Why branch-free and flat: the in-contact test is a coin flip on a packed bed, and a
//! loop per row mispredicts its exit; as branches they cost ~2.8 mispredictions per
//! particle-step (callgrind) and 12-17 % of the dry step.
use crate::physics::hertz_mindlin::{clear, hertz_mindlin, ContactLaw, ContactState};
use crate::physics::lubrication::{
    force_from, normal_and_tangential, LubricationLaw, Viscosity, ViscositySource,
};
use crate::physics::material::PairConstants;
use crate::search::neighbour::PairList;
use crate::Vec3;

/// Pairs per block: large enough to amortise the loop set-up, small enough that a block's
/// lanes (~30 KiB) stay in L1.
pub const LANES: usize = 64;
const NO_CONTACT: u8 = u8::MAX;
/// With lubrication the list is ~5x longer than the contacts and its histories (10 MB at
/// 20,000 spheres) leave the cache: the sparse reads of the candidates' histories stalled
/// (perf: 38 % of the pair walk). Prefetching 16 pairs ahead: +15-19 % on the lubricated
/// bench (interleaved runs); the dry list's histories stay cached, prefetching them gained
/// nothing measurable, nor did prefetching k_n (the partners' data: below).
const PREFETCH_AHEAD: usize = 16;
/// How far ahead in the list the partners' particle data is prefetched (see
/// [`PartnerPrefetch`]).
const PARTNER_AHEAD: usize = 16;
/// Dry scenes from this many spheres on prefetch their partners' data (lubricated ones
/// always do). The pair walk reaches a partner j > i some rows after its last use, and once
/// the spheres' arrays outgrow L2 each partner costs a miss in the walk (its position), in
/// the gather (velocities) and in the scatter (force, torque): at 320,000 spheres the scatter
/// took 2.5x and the walk 1.7x their time per pair at 20,000 (perf, 1 thread). Measured
/// on the AMD EPYC host (1 MiB L2; interleaved runs of `dem bench`, 4 rounds): +20 % at
/// 80,000, +23 % at 320,000, -4.5 % at 20,000 (whose arrays are mostly cached, so the
/// prefetches are only instructions), +3 % lubricated at 20,000.
pub(crate) const PARTNER_PREFETCH_MIN_PARTICLES: usize = 40_000;

/// One value per lane. A newtype only so the lane structs can derive `Default` (arrays
/// longer than 32 do not); it reads and slices as the array.
#[derive(Clone, Copy)]
struct Lanes<T>([T; LANES]);
type Lane = Lanes<f64>;
type Lane3 = [Lane; 3];

impl<T: Copy + Default> Default for Lanes<T> {
    fn default() -> Self {
        Lanes([T::default(); LANES])
    }
}
impl<T> std::ops::Deref for Lanes<T> {
    type Target = [T; LANES];
    fn deref(&self) -> &[T; LANES] {
        &self.0
    }
}
impl<T> std::ops::DerefMut for Lanes<T> {
    fn deref_mut(&mut self) -> &mut [T; LANES] {
        &mut self.0
    }
}

/// The lane loops, run by [`with_widest_vectors`].
trait LaneLoops {
    type Args: Copy;
    fn run(&mut self, args: Self::Args);
}

/// Run `lanes`' loops compiled for AVX2 when the CPU has it, else as built (SSE2 on
/// x86-64): the same IEEE operations either way (Rust never fuses a multiply and an add on
/// its own), so the same bits; only the width of the vector loops changes. Runtime
/// detection keeps one binary portable. (`run` is `#[inline(always)]`, which is what makes
/// it compile inside the AVX2 function; a closure here was not inlined and got no vectors.)
fn with_widest_vectors<T: LaneLoops>(lanes: &mut T, args: T::Args) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2<T: LaneLoops>(lanes: &mut T, args: T::Args) {
            lanes.run(args)
        }
        // SAFETY: the CPU supports AVX2 (checked just above).
        unsafe { avx2(lanes, args) };
        return;
    }
    lanes.run(args)
}

#[inline(always)]
fn get3(a: &Lane3, k: usize) -> Vec3 {
    Vec3::new(a[0][k], a[1][k], a[2][k])
}
#[inline(always)]
fn set3(a: &mut Lane3, k: usize, v: Vec3) {
    a[0][k] = v.x;
    a[1][k] = v.y;
    a[2][k] = v.z;
}

/// Read-only view of what the pair kernel needs.
#[derive(Clone, Copy)]
pub(crate) struct PairCtx<'a> {
    pub pos: &'a [Vec3],
    pub vel: &'a [Vec3],
    pub omega: &'a [Vec3],
    pub radius: &'a [f64],
    pub material: &'a [u16],
    pub kn: &'a [f64],
    pub sqrt_mk: &'a [f64],
    pub table: &'a [PairConstants],
    pub nm: usize,
    pub shifts: [Vec3; 27],
    pub dt: f64,
    pub lubrication: Option<LubricationLaw>,
    /// The factor on this step's lubrication forces between spheres: 1 when they act every
    /// step; k on the steps where a coating applied every k steps acts (an impulse of k
    /// steps' worth, r-RESPA), 0 on the steps between, where only the contacts act
    /// ([`crate::engine::simulation::Simulation::lubrication_every_steps`]).
    pub lubrication_impulse: f64,
    /// Per listed pair, 1 if it can touch before the next rebuild (its gap at the rebuild
    /// below the skin), 0 if not; empty when not made. On the steps where a coating applied
    /// every k steps does not act, the walk skips the pairs marked 0: nothing acts on them
    /// and their history is already zero ([`crate::engine::simulation::Simulation`]'s
    /// `near_contact_flags`).
    pub near_contact: &'a [u8],
    /// The contact law when every pair has the same one (a single material): lanes then
    /// skip the per-pair constants.
    pub uniform_law: Option<ContactLaw>,
    /// Prefetch each partner's data ahead of the walk (None: do not).
    pub partner_prefetch: Option<PartnerPrefetch>,
}

/// Where the pair forces are summed, as addresses to prefetch (never read or written
/// through): the force and torque arrays, indexed like the particles. Held as integers so
/// that the context stays shareable between threads while those arrays are borrowed
/// mutably by the scatter; a prefetch of any address cannot fault.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PartnerPrefetch {
    pub force: usize,
    pub torque: usize,
}

impl PartnerPrefetch {
    pub fn of(force: &[Vec3], torque: &[Vec3]) -> Self {
        PartnerPrefetch {
            force: force.as_ptr() as usize,
            torque: torque.as_ptr() as usize,
        }
    }

    /// Ask the cache for everything the kernel will touch of particle j: what the walk
    /// reads (position, radius), the gather (velocity, spin) and the scatter (force, torque).
    #[inline(always)]
    fn fetch(&self, ctx: &PairCtx, j: usize) {
        if j < ctx.pos.len() {
            prefetch(&ctx.pos[j]);
            prefetch(&ctx.radius[j]);
            prefetch(&ctx.vel[j]);
            prefetch(&ctx.omega[j]);
            let offset = j * std::mem::size_of::<Vec3>();
            prefetch_address(self.force.wrapping_add(offset));
            prefetch_address(self.torque.wrapping_add(offset));
        }
    }
}

/// What a pair adds to its two spheres: `force` on i (and minus it on j) and the torques
/// r_i n x F_t on i and r_j n x F_t on j.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PairLoad {
    pub force: Vec3,
    pub torque_i: Vec3,
    pub torque_j: Vec3,
}

/// The two parts of a pair's force on i (contact: Hertz-Mindlin, lubrication: Eqs. 3-5),
/// each as (force, tangential part).
pub(crate) struct PairParts {
    pub contact: Option<(Vec3, Vec3)>,
    pub lubrication: Option<(Vec3, Vec3)>,
}

impl PairParts {
    /// Contact + lubrication (force, tangential part); None when neither acts.
    pub fn total(&self) -> Option<(Vec3, Vec3)> {
        match (self.contact, self.lubrication) {
            (Some(c), Some(l)) => Some((c.0 + l.0, c.1 + l.1)),
            (Some(c), None) => Some(c),
            (None, Some(l)) => Some(l),
            (None, None) => None,
        }
    }
}

/// What both laws read of a pair: separation, radii, relative velocity parts.
#[derive(Default)]
struct PairLanes {
    len: usize,
    q: Lanes<u32>,
    i: Lanes<u32>,
    j: Lanes<u32>,
    dx: Lane3,
    d2: Lane,
    ri: Lane,
    rj: Lane,
    /// v_i - v_j and r_i w_i + r_j w_j: v_rel = vd + ws x n.
    vd: Lane3,
    ws: Lane3,
}

impl PairLanes {
    /// Fill lane k with pair q's indices and separation (it is kept only if the caller
    /// then counts it: `len`). The rest is gathered for the kept lanes only: see `gather`.
    #[inline(always)]
    fn write(&mut self, k: usize, q: usize, i: usize, j: usize, dx: Vec3, d2: f64) {
        self.q[k] = q as u32;
        self.i[k] = i as u32;
        self.j[k] = j as u32;
        set3(&mut self.dx, k, dx);
        self.d2[k] = d2;
    }

    /// The radii and velocities of the kept lanes' spheres. (Gathered here rather than
    /// while walking: a third of the walked pairs are not kept.)
    #[inline(always)]
    fn gather(&mut self, ctx: &PairCtx) {
        for k in 0..self.len.min(LANES) {
            let (i, j) = (self.i[k] as usize, self.j[k] as usize);
            let (ri, rj) = (ctx.radius[i], ctx.radius[j]);
            self.ri[k] = ri;
            self.rj[k] = rj;
            set3(&mut self.vd, k, ctx.vel[i] - ctx.vel[j]);
            set3(&mut self.ws, k, ri * ctx.omega[i] + rj * ctx.omega[j]);
        }
    }

    /// Distance, unit normal i -> j and contact-point relative velocity of lane k.
    #[inline(always)]
    fn geometry(&self, k: usize) -> (f64, Vec3, Vec3) {
        let d = self.d2[k].sqrt();
        let n = get3(&self.dx, k) * (1.0 / d);
        let v_rel = get3(&self.vd, k) + get3(&self.ws, k).cross(&n);
        (d, n, v_rel)
    }
}

/// Contact candidates (centre distance below r_i + r_j) and the Hertz-Mindlin results.
#[derive(Default)]
struct ContactLanes {
    pairs: PairLanes,
    kn: Lane,
    sqrt_mk: Lane,
    alpha_n: Lane,
    kt_over_kn: Lane,
    alpha_t_sqrt_ratio: Lane,
    friction: Lane,
    /// 1 where the normal force is clamped at zero (f64, not bool: byte lanes keep the
    /// loop from vectorising).
    clamp: Lane,
    hist: Lane3,
    // Results.
    n: Lane3,
    force: Lane3,
    tangential: Lane3,
    /// r_i n x F_t and r_j n x F_t (computed here, where they vectorise).
    torque_i: Lane3,
    torque_j: Lane3,
    /// r_i + r_j - d: the spheres touch where it is > 0 (exactly when d < r_i + r_j).
    overlap: Lane,
}

impl ContactLanes {
    #[inline(always)]
    fn write(&mut self, k: usize, q: usize, (i, j): (usize, usize), dx: Vec3, d2: f64, xi: Vec3) {
        self.pairs.write(k, q, i, j, dx, d2);
        set3(&mut self.hist, k, xi);
    }

    /// Everything else the law reads, for the kept lanes.
    #[inline(always)]
    fn gather(&mut self, ctx: &PairCtx) {
        self.pairs.gather(ctx);
        for k in 0..self.pairs.len.min(LANES) {
            let q = self.pairs.q[k] as usize;
            self.kn[k] = ctx.kn[q];
            self.sqrt_mk[k] = ctx.sqrt_mk[q];
        }
        if ctx.uniform_law.is_none() {
            for k in 0..self.pairs.len.min(LANES) {
                let (i, j) = (self.pairs.i[k] as usize, self.pairs.j[k] as usize);
                let law =
                    ctx.table[ctx.material[i] as usize * ctx.nm + ctx.material[j] as usize].law();
                self.alpha_n[k] = law.alpha_n;
                self.kt_over_kn[k] = law.kt_over_kn;
                self.alpha_t_sqrt_ratio[k] = law.alpha_t_sqrt_ratio;
                self.friction[k] = law.friction;
                self.clamp[k] = if law.clamp_normal { 1.0 } else { 0.0 };
            }
        }
    }
}

impl LaneLoops for ContactLanes {
    type Args = (f64, Option<ContactLaw>);

    /// Hertz-Mindlin on every lane with the scene's law (uniform or per lane).
    #[inline(always)]
    fn run(&mut self, (dt, uniform): Self::Args) {
        match uniform {
            // A literal zero friction lets the compiler drop the tangential work (a
            // frictionless scene pays nothing for history).
            Some(law) if law.friction == 0.0 => self.evaluate_with(dt, |_, _| ContactLaw {
                friction: 0.0,
                ..law
            }),
            Some(law) => self.evaluate_with(dt, |_, _| law),
            None => self.evaluate_with(dt, |c, k| ContactLaw {
                alpha_n: c.alpha_n[k],
                kt_over_kn: c.kt_over_kn[k],
                alpha_t_sqrt_ratio: c.alpha_t_sqrt_ratio[k],
                friction: c.friction[k],
                clamp_normal: c.clamp[k] != 0.0,
            }),
        }
    }
}

impl ContactLanes {
    /// `hist` becomes the advanced history (zero where the spheres only just fail to
    /// touch, d = r_i + r_j).
    #[inline(always)]
    fn evaluate_with<L: Fn(&Self, usize) -> ContactLaw>(&mut self, dt: f64, law_of: L) {
        let len = self.pairs.len.min(LANES);
        for k in 0..len {
            let (d, n, v_rel) = self.pairs.geometry(k);
            let rs = self.pairs.ri[k] + self.pairs.rj[k];
            let c = ContactState {
                n,
                overlap: rs - d,
                v_rel,
                kn: self.kn[k],
                sqrt_mk: self.sqrt_mk[k],
            };
            let f = hertz_mindlin(&law_of(self, k), &c, get3(&self.hist, k), dt);
            let touch = d < rs;
            self.overlap[k] = rs - d;
            set3(&mut self.n, k, n);
            set3(&mut self.force, k, f.force);
            set3(&mut self.tangential, k, f.tangential);
            let nxft = n.cross(&f.tangential);
            set3(&mut self.torque_i, k, self.pairs.ri[k] * nxft);
            set3(&mut self.torque_j, k, self.pairs.rj[k] * nxft);
            set3(
                &mut self.hist,
                k,
                if touch { f.history } else { Vec3::zeros() },
            );
        }
    }
}

/// Every pair within h_max (lubrication) and, per lane, its contact lane if any.
#[derive(Default)]
struct LubricationLanes {
    pairs: PairLanes,
    contact: Lanes<u8>,
    // Stages.
    n: Lane3,
    vn: Lane,
    vt: Lane3,
    h: Lane,
    r_eff: Lane,
    log_c: Lane,
    /// R*/h, then ln(R*/h).
    ratio: Lane,
    shear_rate: Lane,
    // Results.
    force: Lane3,
    tangential: Lane3,
}

impl LaneLoops for LubricationLanes {
    type Args = LubricationLaw;

    /// Eqs. 3-5 on every lane, as [`LubricationLaw::force`] computes them.
    #[inline(always)]
    fn run(&mut self, law: LubricationLaw) {
        self.evaluate(&law);
    }
}

impl LubricationLanes {
    #[inline(always)]
    fn evaluate(&mut self, law: &LubricationLaw) {
        let len = self.pairs.len.min(LANES);
        for k in 0..len {
            let (d, n, v_rel) = self.pairs.geometry(k);
            let (ri, rj) = (self.pairs.ri[k], self.pairs.rj[k]);
            let rs = ri + rj;
            let r_eff = ri * rj / rs;
            let (vn, vt) = normal_and_tangential(&n, &v_rel);
            let h = law.clamped_gap(d - rs);
            set3(&mut self.n, k, n);
            self.vn[k] = vn;
            set3(&mut self.vt, k, vt);
            self.h[k] = h;
            self.r_eff[k] = r_eff;
            self.log_c[k] = law.log_coefficient(ri, rj);
            self.ratio[k] = r_eff / h;
            self.shear_rate[k] = law.ceiled_shear_rate(vt.norm() / h);
        }
        for r in &mut self.ratio[..len] {
            *r = r.ln();
        }
        match law.viscosity {
            Viscosity::Constant(v) => self.finish(law, &v, len),
            Viscosity::Closure(v) => self.finish(law, &v, len),
        }
    }

    #[inline(always)]
    fn finish<V: ViscositySource>(&mut self, law: &LubricationLaw, visc: &V, len: usize) {
        for k in 0..len {
            let eta = visc.viscosities(self.shear_rate[k]);
            let h = self.h[k];
            let (cn, ct) = law.coefficients_at(h, self.r_eff[k], self.log_c[k], self.ratio[k], eta);
            let f = force_from(&get3(&self.n, k), self.vn[k], get3(&self.vt, k), cn, ct);
            set3(&mut self.force, k, f.force);
            set3(&mut self.tangential, k, f.tangential);
        }
    }
}

/// Where the kernel reads and writes the tangential histories of the pairs it walks.
pub(crate) trait Histories {
    /// Pair q is a contact candidate: its history (which may now become non-zero).
    fn candidate(&mut self, q: usize) -> Vec3;
    /// Pair q is out of contact: its history is zero from now on.
    fn out_of_contact(&mut self, q: usize);
    /// Either of the two, without a branch on `candidate`: pair q's history as it stands
    /// (used only if q is a candidate), zero from now on unless [`Histories::store`]d.
    fn visit(&mut self, q: usize, candidate: bool) -> Vec3;
    /// Pair q's advanced history.
    fn store(&mut self, q: usize, xi: Vec3);
    /// Hint that pair q's history will be read soon.
    #[inline(always)]
    fn prefetch(&self, _q: usize) {}
}

/// The histories of a run of consecutive pairs, written as they advance: `hist[q - base]`
/// is pair q's. `maybe_hist[q - base]` is 0 only where pair q's history is known to be zero
/// (1 after a rebuild): with lubrication, where most listed pairs never touch, a pair out
/// of contact then costs a byte read instead of its 24-byte history.
pub(crate) struct OwnHistories<'a> {
    pub hist: &'a mut [Vec3],
    pub maybe_hist: &'a mut [u8],
    pub base: usize,
}

impl Histories for OwnHistories<'_> {
    #[inline(always)]
    fn candidate(&mut self, q: usize) -> Vec3 {
        self.maybe_hist[q - self.base] = 1;
        self.hist[q - self.base]
    }
    #[inline(always)]
    fn out_of_contact(&mut self, q: usize) {
        let flag = &mut self.maybe_hist[q - self.base];
        if *flag != 0 {
            clear(&mut self.hist[q - self.base]);
            *flag = 0;
        }
    }
    #[inline(always)]
    fn visit(&mut self, q: usize, candidate: bool) -> Vec3 {
        // Zeroed whether or not q is a candidate: a candidate's advanced history is stored
        // over it when its block of lanes is evaluated. (Selecting zero or the old value
        // compiled to a branch on `candidate`, with `if`, a bit mask and even
        // `select_unpredictable`.)
        let v = std::mem::take(&mut self.hist[q - self.base]);
        self.maybe_hist[q - self.base] = candidate as u8;
        v
    }
    #[inline(always)]
    fn store(&mut self, q: usize, xi: Vec3) {
        self.hist[q - self.base] = xi;
    }
    #[inline(always)]
    fn prefetch(&self, q: usize) {
        if let Some(x) = self.hist.get(q.wrapping_sub(self.base)) {
            prefetch(x);
        }
    }
}

/// The whole list's histories, read and never written: a pair evaluated a second time, on
/// behalf of a partner another thread owns, before the owner advances it.
pub(crate) struct ReadHistories<'a>(pub &'a [Vec3]);

impl Histories for ReadHistories<'_> {
    #[inline(always)]
    fn candidate(&mut self, q: usize) -> Vec3 {
        self.0[q]
    }
    #[inline(always)]
    fn out_of_contact(&mut self, _: usize) {}
    #[inline(always)]
    fn visit(&mut self, q: usize, _: bool) -> Vec3 {
        self.0[q]
    }
    #[inline(always)]
    fn store(&mut self, _: usize, _: Vec3) {}
}

/// Ask the cache for `x` ahead of its use (no effect on results; a no-op off x86-64).
#[inline(always)]
fn prefetch<T>(x: &T) {
    prefetch_address(x as *const T as usize)
}

/// Ask the cache for the line at `address`, which need not be valid.
#[inline(always)]
fn prefetch_address(address: usize) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing into the program and cannot fault, whatever the
    // address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(address as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = address;
}

/// Evaluate the rows `rows` in list order and advance their histories. `owner[q]` is the
/// particle whose row holds pair q.
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate_rows<
    const LUB: bool,
    const COAT: bool,
    E: FnMut(usize, usize, usize, PairLoad),
>(
    ctx: &PairCtx,
    pl: &PairList,
    owner: &[u32],
    lanes: &mut KernelLanes,
    rows: std::ops::Range<usize>,
    hist: &mut [Vec3],
    maybe_hist: &mut [u8],
    base: usize,
    emit: E,
) {
    let pairs = pl.row_start[rows.start] as usize..pl.row_start[rows.end] as usize;
    let (i, j, s) = (
        &owner[pairs.clone()],
        &pl.partner[pairs.clone()],
        &pl.shift[pairs.clone()],
    );
    let walk = pairs
        .zip(i.iter().zip(j).zip(s))
        .map(|(q, ((&i, &j), &s))| WalkPair {
            i: i as usize,
            q,
            j: j as usize,
            shift: s,
        });
    // One length for both, so one bounds check covers a pair's history and flag.
    let len = hist.len();
    let mut own = OwnHistories {
        hist,
        maybe_hist: &mut maybe_hist[..len],
        base,
    };
    evaluate_walk::<LUB, COAT, _, _>(ctx, pl, walk, &mut own, lanes, emit);
}

/// One pair as the walk meets it: list index q, its row's particle i, partner j and the
/// partner's image (index into the shift table).
#[derive(Clone, Copy)]
pub(crate) struct WalkPair {
    pub i: usize,
    pub q: usize,
    pub j: usize,
    pub shift: u8,
}

/// Evaluate the pairs `walk` yields, in order.
/// `emit(q, i, j, load)` is called, in walk order, for every pair on which something acts.
#[inline(never)]
pub(crate) fn evaluate_walk<
    const LUB: bool,
    const COAT: bool,
    H: Histories,
    E: FnMut(usize, usize, usize, PairLoad),
>(
    ctx: &PairCtx,
    pl: &PairList,
    walk: impl Iterator<Item = WalkPair>,
    hist: &mut H,
    lanes: &mut KernelLanes,
    mut emit: E,
) {
    // The per-particle and per-pair slices cut to one length each, so that one bounds
    // check covers all of a particle's (or pair's) reads.
    let (n, np) = (ctx.pos.len(), pl.partner.len());
    let ctx = &PairCtx {
        pos: &ctx.pos[..n],
        vel: &ctx.vel[..n],
        omega: &ctx.omega[..n],
        radius: &ctx.radius[..n],
        material: &ctx.material[..n],
        kn: &ctx.kn[..np],
        sqrt_mk: &ctx.sqrt_mk[..np],
        near_contact: if ctx.near_contact.is_empty() {
            &[]
        } else {
            &ctx.near_contact[..np]
        },
        ..*ctx
    };
    let (contact, lub) = &mut *lanes.0;
    let h_max = ctx.lubrication.map_or(0.0, |l| l.h_max_m);
    // One flat loop over pairs (a loop per row mispredicted its exit, ~1.1 per
    // particle-step, callgrind). Dry, every pair is written into the next contact lane
    // and kept (the lane count moves on) if it is a candidate: ~65 % are, and as a
    // branch that test mispredicted ~1.7 times per particle-step; branch-free, the dry
    // step runs 12-17 % faster. With lubrication only ~12 % of the listed pairs are
    // candidates: there the branch predicts well and skips most of the copying and
    // the history reads.
    // The lane counts live in locals: in the lanes they were reloaded after every
    // history write (which the compiler cannot tell apart from them).
    let (mut nc, mut nl) = (0usize, 0usize);
    // COAT: the coating acts on this step (`lubrication_impulse` not 0). A lubricated list on
    // a step where it does not (multiple time stepping): the walk stays the lubricated one
    // (branch on contact), the lubrication lanes stay empty.
    debug_assert!(!LUB || COAT == (ctx.lubrication_impulse != 0.0));
    // Contacts only: the pairs that cannot touch before the next rebuild are skipped.
    let skip_far = LUB && !COAT && !ctx.near_contact.is_empty();
    for WalkPair { i, q, j, shift } in walk {
        if skip_far && ctx.near_contact[q] == 0 {
            continue;
        }
        if LUB {
            hist.prefetch(q + PREFETCH_AHEAD);
        }
        if let (Some(pf), Some(&jn)) = (ctx.partner_prefetch, pl.partner.get(q + PARTNER_AHEAD)) {
            pf.fetch(ctx, jn as usize);
        }
        let (pi, ri) = (ctx.pos[i], ctx.radius[i]);
        let dx = ctx.pos[j] + ctx.shifts[shift as usize] - pi;
        let d2 = dx.norm_squared();
        let rs = ri + ctx.radius[j];
        // A NaN separation is kept in range with lubrication (its forces turn NaN and
        // the speed guard stops the run) and out of contact (as d < r_i + r_j is).
        let candidate = d2 < rs * rs;
        if !LUB {
            let xi = hist.visit(q, candidate);
            contact.write(nc, q, (i, j), dx, d2, xi);
            nc += candidate as usize;
        } else if candidate {
            contact.write(nc, q, (i, j), dx, d2, hist.candidate(q));
            nc += 1;
        } else {
            hist.out_of_contact(q);
        }
        // A candidate is always within h_max too, so the contact lanes never fill
        // before the lubrication lanes.
        let full = if LUB && COAT {
            lub.contact[nl] = if candidate {
                (nc - 1) as u8
            } else {
                NO_CONTACT
            };
            lub.pairs.write(nl, q, i, j, dx, d2);
            let beyond = d2 >= (rs + h_max) * (rs + h_max);
            nl += (!beyond) as usize;
            nl == LANES
        } else {
            nc == LANES
        };
        if full {
            (contact.pairs.len, lub.pairs.len) = (nc, nl);
            flush::<LUB, COAT, H, E>(ctx, contact, lub, hist, &mut emit);
            (nc, nl) = (0, 0);
        }
    }
    (contact.pairs.len, lub.pairs.len) = (nc, nl);
    flush::<LUB, COAT, H, E>(ctx, contact, lub, hist, &mut emit);
}

/// A block's lanes (~30 KiB), made once per thread's block and handed to every walk: small
/// scenes step in microseconds, and allocating and zeroing them per call showed in their
/// profile. Passed in, not thread-local: the walk in a thread-local's closure compiled to
/// ~5 % more instructions (its context read through the closure's captures).
#[derive(Default)]
pub(crate) struct KernelLanes(Box<(ContactLanes, LubricationLanes)>);

/// Scratch: a copy starts empty (nothing in the lanes outlives a walk).
impl Clone for KernelLanes {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for KernelLanes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("KernelLanes")
    }
}

fn flush<
    const LUB: bool,
    const COAT: bool,
    H: Histories,
    E: FnMut(usize, usize, usize, PairLoad),
>(
    ctx: &PairCtx,
    contact: &mut ContactLanes,
    lub: &mut LubricationLanes,
    hist: &mut H,
    emit: &mut E,
) {
    contact.gather(ctx);
    with_widest_vectors(contact, (ctx.dt, ctx.uniform_law));
    let c = &*contact;
    for k in 0..c.pairs.len {
        hist.store(c.pairs.q[k] as usize, get3(&c.hist, k));
    }
    if LUB && COAT {
        lub.pairs.gather(ctx);
        with_widest_vectors(lub, ctx.lubrication.unwrap());
        let l = &*lub;
        // Exactly 1 unless the coating acts every k steps: the product is then skipped
        // so that k = 1 stays bit-identical to the engine before the lever.
        let impulse = ctx.lubrication_impulse;
        for k in 0..l.pairs.len {
            let (mut f, mut ft) = (get3(&l.force, k), get3(&l.tangential, k));
            if impulse != 1.0 {
                (f, ft) = (impulse * f, impulse * ft);
            }
            let m = l.contact[k] as usize;
            if m != NO_CONTACT as usize && c.overlap[m] > 0.0 {
                f = get3(&c.force, m) + f;
                ft = get3(&c.tangential, m) + ft;
            }
            let p = &l.pairs;
            let nxft = get3(&l.n, k).cross(&ft);
            let load = PairLoad {
                force: f,
                torque_i: p.ri[k] * nxft,
                torque_j: p.rj[k] * nxft,
            };
            emit(p.q[k] as usize, p.i[k] as usize, p.j[k] as usize, load);
        }
        lub.pairs.len = 0;
    } else {
        for k in 0..c.pairs.len {
            if c.overlap[k] > 0.0 {
                let p = &c.pairs;
                let load = PairLoad {
                    force: get3(&c.force, k),
                    torque_i: get3(&c.torque_i, k),
                    torque_j: get3(&c.torque_j, k),
                };
                emit(p.q[k] as usize, p.i[k] as usize, p.j[k] as usize, load);
            }
        }
    }
    contact.pairs.len = 0;
}

impl PairCtx<'_> {
    /// Centre distance, unit normal i -> j and contact-point relative velocity of a pair at
    /// separation `dx` (|dx|^2 = `d2`): the scalar form of the lanes' `geometry`.
    #[inline(always)]
    fn relative_motion(&self, i: usize, j: usize, dx: Vec3, d2: f64) -> (f64, Vec3, Vec3) {
        let (ri, rj) = (self.radius[i], self.radius[j]);
        let d = d2.sqrt();
        let n = dx * (1.0 / d);
        let v_rel = self.vel[i] - self.vel[j] + (ri * self.omega[i] + rj * self.omega[j]).cross(&n);
        (d, n, v_rel)
    }

    /// |v_t| / h of a pair within h_max (h clamped at h_min): the shear rate its viscosity
    /// is evaluated at, before any ceiling. None beyond h_max or without lubrication.
    pub fn lubrication_shear_rate(&self, i: usize, j: usize, shift: u8) -> Option<f64> {
        let law = self.lubrication?;
        let dx = self.pos[j] + self.shifts[shift as usize] - self.pos[i];
        let d2 = dx.norm_squared();
        let cut = self.radius[i] + self.radius[j] + law.h_max_m;
        if d2 >= cut * cut {
            return None;
        }
        let (d, n, v_rel) = self.relative_motion(i, j, dx, d2);
        let (_, vt) = normal_and_tangential(&n, &v_rel);
        Some(vt.norm() / law.clamped_gap(d - self.radius[i] - self.radius[j]))
    }

    /// One pair's parts at the current state from history `xi` (advanced in place), pair by
    /// pair: for diagnostics (stress, force split). The same laws as the block kernel.
    pub fn parts<const LUB: bool>(
        &self,
        i: usize,
        j: usize,
        q: usize,
        shift: u8,
        xi: &mut Vec3,
    ) -> Option<PairParts> {
        let dx = self.pos[j] + self.shifts[shift as usize] - self.pos[i];
        let d2 = dx.norm_squared();
        let (ri, rj) = (self.radius[i], self.radius[j]);
        let rs = ri + rj;
        let cut = if LUB {
            rs + self.lubrication.unwrap().h_max_m
        } else {
            rs
        };
        if d2 >= cut * cut {
            clear(xi);
            return None;
        }
        let (d, n, v_rel) = self.relative_motion(i, j, dx, d2);
        let contact = if d < rs {
            let c = ContactState {
                n,
                overlap: rs - d,
                v_rel,
                kn: self.kn[q],
                sqrt_mk: self.sqrt_mk[q],
            };
            let pc = &self.table[self.material[i] as usize * self.nm + self.material[j] as usize];
            let f = hertz_mindlin(&pc.law(), &c, *xi, self.dt);
            *xi = f.history;
            Some((f.force, f.tangential))
        } else {
            clear(xi);
            None
        };
        let lubrication = if LUB {
            let law = self.lubrication.unwrap();
            let lf = law.force(
                &n,
                d - rs,
                &v_rel,
                ri * rj / rs,
                law.log_coefficient(ri, rj),
            );
            Some((lf.force, lf.tangential))
        } else {
            None
        };
        Some(PairParts {
            contact,
            lubrication,
        })
    }
}
