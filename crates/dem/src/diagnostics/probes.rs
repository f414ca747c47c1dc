//! Per-pair probes of the current state that change nothing: force splits (contact against
//! lubrication), the coating's shear rates, overlaps, contact counts and the state checksum
//! the determinism tests compare.
use crate::engine::pair_kernel::{PairCtx, PairParts};
use crate::engine::simulation::Simulation;
use crate::geometry::particles::FREE;
use crate::geometry::walls::Placed;
use crate::physics::lubrication::LubricationLaw;
use crate::Vec3;
use rayon::prelude::*;

impl Simulation {
    /// Every listed pair on which something acts, in list order, at the current state and
    /// without advancing the history: (i, j, contact force on i, lubrication force on i).
    /// Lets a run report how much of the load the fluid carries (issue 6).
    pub fn pair_force_split(&self) -> Vec<(usize, usize, Vec3, Vec3)> {
        self.pair_force_split_under(self.lubrication)
    }

    /// [`Self::pair_force_split`] with `lubrication` in place of the scene's law (the same
    /// pairs: the list covers the scene's h_max), e.g. the law without its shear-rate
    /// ceiling, to measure what the ceiling changes.
    pub fn pair_force_split_under(
        &self,
        lubrication: Option<LubricationLaw>,
    ) -> Vec<(usize, usize, Vec3, Vec3)> {
        let ctx = PairCtx {
            lubrication,
            ..self.pair_ctx(0.0)
        };
        let zero = Vec3::zeros();
        let mut out = Vec::new();
        for i in 0..self.particles.len() {
            for q in self.pairs.row(i) {
                if let Some(p) = self.parts_now(&ctx, i, q) {
                    let c = p.contact.map_or(zero, |c| c.0);
                    let l = p.lubrication.map_or(zero, |l| l.0);
                    out.push((i, self.pairs.partner[q] as usize, c, l));
                }
            }
        }
        out
    }

    /// (i, j, |v_t| / h) with h clamped at h_min, of every listed pair within h_max, in
    /// list order, before any ceiling (empty when dry): the shear rate the coating's
    /// viscosity is evaluated at, so a run can report how many pairs a shear-rate ceiling
    /// touches and what the coating's regime is pair by pair.
    pub fn lubrication_shear_rates(&self) -> Vec<(usize, usize, f64)> {
        let ctx = self.pair_ctx(0.0);
        let pl = &self.pairs;
        (0..self.particles.len())
            .flat_map(|i| {
                pl.row(i).filter_map(move |q| {
                    let j = pl.partner[q] as usize;
                    ctx.lubrication_shear_rate(i, j, pl.shift[q])
                        .map(|rate| (i, j, rate))
                })
            })
            .collect()
    }

    /// Force on i of listed pair q at the current state, without advancing the history
    /// (for stress measurements; contact + lubrication).
    pub fn pair_force_now(&self, i: usize, q: usize) -> Option<Vec3> {
        let ctx = self.pair_ctx(0.0);
        self.parts_now(&ctx, i, q)?.total().map(|(f, _)| f)
    }

    /// The parts of listed pair q on i from a copy of its history (the state is untouched).
    fn parts_now(&self, ctx: &PairCtx, i: usize, q: usize) -> Option<PairParts> {
        let pl = &self.pairs;
        let (j, shift, mut xi) = (pl.partner[q] as usize, pl.shift[q], pl.hist[q]);
        if ctx.lubrication.is_some() {
            ctx.parts::<true>(i, j, q, shift, &mut xi)
        } else {
            ctx.parts::<false>(i, j, q, shift, &mut xi)
        }
    }

    /// Number of touching particle pairs and particle-wall contacts.
    pub fn contact_counts(&self) -> (usize, usize) {
        let p = &self.particles;
        let shifts = self.domain.shift_table();
        let pl = &self.pairs;
        let pairs = (0..p.len())
            .into_par_iter()
            .map(|i| {
                pl.row(i)
                    .filter(|&q| {
                        let j = pl.partner[q] as usize;
                        let d = p.pos[j] + shifts[pl.shift[q] as usize] - p.pos[i];
                        d.norm_squared() < (p.radius[i] + p.radius[j]).powi(2)
                    })
                    .count()
            })
            .sum();
        let placed: Vec<Placed> = self.walls.iter().map(|w| w.placed(self.time)).collect();
        let walls = (0..p.len())
            .filter(|&i| p.group[i] == FREE)
            .map(|i| {
                placed
                    .iter()
                    .filter(|pl| pl.touch(&p.pos[i], p.radius[i]).is_some())
                    .count()
            })
            .sum();
        (pairs, walls)
    }

    /// Largest overlap of any touching pair as a fraction of the smaller diameter, with ids.
    pub fn max_pair_overlap(&self) -> Option<(u32, u32, f64)> {
        let p = &self.particles;
        let mut best: Option<(u32, u32, f64)> = None;
        for (i, j, overlap) in self.pair_overlaps() {
            let ov = self.overlap_fraction(i, j, overlap);
            if best.is_none_or(|b| ov > b.2) {
                best = Some((p.id[i].min(p.id[j]), p.id[i].max(p.id[j]), ov));
            }
        }
        best
    }

    /// An overlap of particles i and j as a fraction of the smaller diameter.
    pub fn overlap_fraction(&self, i: usize, j: usize, overlap_m: f64) -> f64 {
        let r = &self.particles.radius;
        overlap_m / (2.0 * r[i].min(r[j]))
    }

    /// Every listed pair in contact, in list order: (i, j, overlap in m).
    pub fn pair_overlaps(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.particles.len()).flat_map(move |i| self.row_overlaps(i))
    }

    /// The pairs of particle i's list row in contact, in list order: (i, j, overlap in m).
    pub(crate) fn row_overlaps(&self, i: usize) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        let p = &self.particles;
        let shifts = self.domain.shift_table();
        let pl = &self.pairs;
        pl.row(i).filter_map(move |q| {
            let j = pl.partner[q] as usize;
            let d = (p.pos[j] + shifts[pl.shift[q] as usize] - p.pos[i]).norm();
            let ov = p.radius[i] + p.radius[j] - d;
            (ov > 0.0).then_some((i, j, ov))
        })
    }

    /// SHA-256 over the bits of every particle's state in id order, and the bodies' state.
    pub fn state_checksum(&self) -> String {
        use sha2::{Digest, Sha256};
        let p = &self.particles;
        let inv = p.index_of_id();
        let mut h = Sha256::new();
        for &k in &inv {
            let k = k as usize;
            for v in [&p.pos[k], &p.vel[k], &p.omega[k]] {
                for c in v.iter() {
                    h.update(c.to_bits().to_le_bytes());
                }
            }
        }
        for b in self.bodies() {
            for c in b.displacement.iter().chain(b.force.iter()) {
                h.update(c.to_bits().to_le_bytes());
            }
        }
        stage::files::hex(&h.finalize())
    }
}
