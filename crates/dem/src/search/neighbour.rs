//! Neighbour search: a multi-level cell grid (one grid per size class, after MercuryDPM's
//! hierarchical grid) feeding a Verlet half list stored as CSR, with the tangential history
//! of each pair stored in list order.
//!
//! - A pair (i, j) is listed when |x_i - x_j| < r_i + r_j + extra + skin, where `extra` is
//!   an interaction range beyond contact (0 for dry scenes; the lubrication range later).
//! - Size classes: level k holds radii in [r_min 2^k, r_min 2^{k+1}). Each level has its own
//!   grid with cells of 2 r_max(level) + extra + skin. A particle searches its own level
//!   (27 cells, keeps j > i) and every finer level over the box its reach covers; it never
//!   searches coarser levels (the coarse particle finds it). So a size ratio of 6 costs a
//!   few levels, not cells sized by the largest sphere for every small one.
//! - The list is rebuilt only when some particle has moved more than half the skin since
//!   the last build (then no unlisted pair can have come into range).
//! - At each rebuild particles are re-sorted along a Morton curve for cache locality.
use crate::geometry::domain::Domain;
use crate::geometry::particles::{Particles, FREE};
use crate::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Rows are built in chunks of this many particles; fixed so results never depend on threads.
pub const CHUNK: usize = 1024;

/// Verlet half list in CSR form. Row i lists the partners that particle i found.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct PairList {
    pub row_start: Vec<u32>,
    pub partner: Vec<u32>,
    /// Index into [`Domain::shift_table`]: the image of the partner.
    pub shift: Vec<u8>,
    /// Tangential history xi of the pair, first particle relative to the partner.
    pub hist: Vec<Vec3>,
    /// Per-pair k_n and sqrt(m* k_n), filled by the owner after each rebuild.
    pub kn: Vec<f64>,
    pub sqrt_mk: Vec<f64>,
}

impl PairList {
    pub fn len(&self) -> usize {
        self.partner.len()
    }
    pub fn is_empty(&self) -> bool {
        self.partner.is_empty()
    }
    pub fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.row_start[i] as usize..self.row_start[i + 1] as usize
    }
    fn find(&self, i: usize, j: u32) -> Option<usize> {
        self.row(i).find(|&p| self.partner[p] == j)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct NeighbourSearch {
    pub skin: f64,
    /// Extra interaction range beyond contact.
    pub extra: f64,
    /// Positions at the last build.
    pub ref_pos: Vec<Vec3>,
    pub rebuilds: u64,
}

struct Grid {
    lo: Vec3,
    cell: Vec3,
    n: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    fn coord(&self, x: &Vec3, a: usize) -> i64 {
        ((x[a] - self.lo[a]) / self.cell[a]).floor() as i64
    }
    fn cell_index(&self, c: [usize; 3]) -> usize {
        c[0] + self.n[0] * (c[1] + self.n[1] * c[2])
    }
}

/// Size class of a radius.
fn level_of(r: f64, r_min: f64, nlevels: usize) -> usize {
    ((r / r_min).log2().floor().max(0.0) as usize).min(nlevels - 1)
}

impl NeighbourSearch {
    pub fn new(skin: f64, extra: f64) -> Self {
        NeighbourSearch {
            skin,
            extra,
            ref_pos: Vec::new(),
            rebuilds: 0,
        }
    }

    /// Wrap, re-sort, and rebuild the list, carrying over the history of surviving pairs.
    /// Returns the permutation applied (new index k holds old index perm[k]) so the caller
    /// can reorder any other per-particle state.
    pub fn rebuild(
        &mut self,
        p: &mut Particles,
        domain: &Domain,
        pairs: &mut PairList,
    ) -> Vec<u32> {
        let n = p.len();
        for x in p.pos.iter_mut() {
            domain.wrap(x);
        }
        let (r_min, r_max) = (p.min_radius(), p.max_radius());
        let nlevels = if n == 0 {
            1
        } else {
            ((r_max / r_min).log2().floor() as usize + 1).max(1)
        };
        let (lo, hi) = bounds(p, domain);

        // Morton order on a grid of the finest cell size.
        let c0 = (2.0 * r_min + self.extra + self.skin).max(1e-12);
        let mut keys: Vec<(u64, u32)> = (0..n)
            .map(|i| {
                let c =
                    |a: usize| (((p.pos[i][a] - lo[a]) / c0).max(0.0) as u64).min((1 << 21) - 1);
                (morton(c(0), c(1), c(2)), i as u32)
            })
            .collect();
        keys.sort_unstable();
        let perm: Vec<u32> = keys.iter().map(|k| k.1).collect();
        p.permute(&perm);

        let level: Vec<u8> = p
            .radius
            .iter()
            .map(|&r| level_of(r, r_min, nlevels) as u8)
            .collect();
        let grids: Vec<Grid> = (0..nlevels)
            .map(|l| {
                let rmax_l = (0..n)
                    .filter(|&i| level[i] as usize == l)
                    .map(|i| p.radius[i])
                    .fold(0.0, f64::max);
                build_grid(
                    p,
                    &level,
                    l,
                    2.0 * rmax_l + self.extra + self.skin,
                    lo,
                    hi,
                    domain,
                )
            })
            .collect();
        let rmax_level: Vec<f64> = (0..nlevels)
            .map(|l| {
                (0..n)
                    .filter(|&i| level[i] as usize == l)
                    .map(|i| p.radius[i])
                    .fold(0.0, f64::max)
            })
            .collect();

        let reach = self.extra + self.skin;
        let old = std::mem::take(pairs);
        let ctx = SearchCtx {
            p,
            domain,
            grids: &grids,
            level: &level,
            rmax_level: &rmax_level,
            reach,
        };
        // Rows in fixed chunks, in parallel; concatenated in order.
        let chunks: Vec<(Vec<u32>, Vec<u32>, Vec<u8>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut lens = Vec::with_capacity(CHUNK);
                let mut partners = Vec::new();
                let mut shifts = Vec::new();
                let mut row: Vec<(u32, u8)> = Vec::new();
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    row.clear();
                    ctx.search(i, &mut row);
                    row.sort_unstable();
                    lens.push(row.len() as u32);
                    for &(j, s) in &row {
                        partners.push(j);
                        shifts.push(s);
                    }
                }
                (lens, partners, shifts)
            })
            .collect();
        let mut new = PairList::default();
        new.row_start.reserve(n + 1);
        new.row_start.push(0);
        for (lens, partners, shifts) in chunks {
            for l in lens {
                let last = *new.row_start.last().unwrap();
                new.row_start.push(last + l);
            }
            new.partner.extend(partners);
            new.shift.extend(shifts);
        }

        // Carry over history: old index of new k is perm[k].
        if old.is_empty() {
            new.hist = vec![Vec3::zeros(); new.len()];
        } else {
            let hist: Vec<Vec<Vec3>> = (0..n.div_ceil(CHUNK))
                .into_par_iter()
                .map(|c| {
                    let mut out = Vec::new();
                    for a in c * CHUNK..((c + 1) * CHUNK).min(n) {
                        let oa = perm[a] as usize;
                        for q in new.row(a) {
                            let ob = perm[new.partner[q] as usize];
                            let h = if let Some(k) = old.find(oa, ob) {
                                old.hist[k]
                            } else if let Some(k) = old.find(ob as usize, oa as u32) {
                                -old.hist[k]
                            } else {
                                Vec3::zeros()
                            };
                            out.push(h);
                        }
                    }
                    out
                })
                .collect();
            new.hist = hist.into_iter().flatten().collect();
        }
        *pairs = new;
        self.ref_pos.clone_from(&p.pos);
        self.rebuilds += 1;
        perm
    }
}

struct SearchCtx<'a> {
    p: &'a Particles,
    domain: &'a Domain,
    grids: &'a [Grid],
    level: &'a [u8],
    rmax_level: &'a [f64],
    reach: f64,
}

impl SearchCtx<'_> {
    fn search(&self, i: usize, row: &mut Vec<(u32, u8)>) {
        let p = self.p;
        let xi = p.pos[i];
        let li = self.level[i] as usize;
        let shifts = self.domain.shift_table();
        for (m, g) in self.grids.iter().enumerate().take(li + 1) {
            let w = p.radius[i] + self.rmax_level[m] + self.reach;
            let mut ranges: [(i64, i64, bool); 3] = [(0, 0, false); 3];
            for (a, r) in ranges.iter_mut().enumerate() {
                let lo_c = g.coord(&(xi - Vec3::repeat(w)), a);
                let hi_c = g.coord(&(xi + Vec3::repeat(w)), a);
                let n = g.n[a] as i64;
                *r = if self.domain.periodic[a] {
                    if hi_c - lo_c + 1 >= n {
                        (0, n - 1, false)
                    } else {
                        (lo_c, hi_c, true)
                    }
                } else {
                    (lo_c.max(0), hi_c.min(n - 1), false)
                };
            }
            for cz in ranges[2].0..=ranges[2].1 {
                for cy in ranges[1].0..=ranges[1].1 {
                    for cx in ranges[0].0..=ranges[0].1 {
                        let wrapc = |c: i64, a: usize| c.rem_euclid(g.n[a] as i64) as usize;
                        let cell = g.cell_index([wrapc(cx, 0), wrapc(cy, 1), wrapc(cz, 2)]);
                        for &j in &g.items[g.start[cell] as usize..g.start[cell + 1] as usize] {
                            let j = j as usize;
                            if j == i || (m == li && j < i) {
                                continue;
                            }
                            if p.group[i] != FREE && p.group[i] == p.group[j] {
                                continue; // members of one rigid body never interact
                            }
                            let s = self.domain.min_image_shift(&xi, &p.pos[j]);
                            let d = p.pos[j] + shifts[s as usize] - xi;
                            let cut = p.radius[i] + p.radius[j] + self.reach;
                            if d.norm_squared() < cut * cut {
                                row.push((j as u32, s));
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Bounds of the grids: the box on periodic axes, the particles' extent on the others.
fn bounds(p: &Particles, domain: &Domain) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for x in &p.pos {
        lo = lo.inf(x);
        hi = hi.sup(x);
    }
    for a in 0..3 {
        if domain.periodic[a] {
            lo[a] = domain.lo[a];
            hi[a] = domain.hi[a];
        }
        if !(lo[a].is_finite() && hi[a].is_finite()) {
            lo[a] = 0.0;
            hi[a] = 0.0;
        }
    }
    (lo, hi)
}

fn build_grid(
    p: &Particles,
    level: &[u8],
    l: usize,
    min_cell: f64,
    lo: Vec3,
    hi: Vec3,
    domain: &Domain,
) -> Grid {
    let members: Vec<u32> = (0..p.len() as u32)
        .filter(|&i| level[i as usize] as usize == l)
        .collect();
    let mut cell_size = min_cell.max(1e-12);
    // Never more cells than ~8 per member (a stray particle must not blow up the grid).
    let cap = (8 * members.len()).max(64) as f64;
    let (mut n, mut cell);
    loop {
        n = [1usize; 3];
        cell = Vec3::zeros();
        for a in 0..3 {
            let ext = (hi[a] - lo[a]).max(0.0);
            if domain.periodic[a] {
                n[a] = ((ext / cell_size).floor() as usize).max(1);
                cell[a] = ext / n[a] as f64;
            } else {
                n[a] = ((ext / cell_size).floor() as usize + 1).max(1);
                cell[a] = cell_size;
            }
        }
        if (n[0] * n[1] * n[2]) as f64 <= cap {
            break;
        }
        cell_size *= 1.5;
    }
    let mut g = Grid {
        lo,
        cell,
        n,
        start: vec![0; n[0] * n[1] * n[2] + 1],
        items: vec![0; members.len()],
    };
    let cell_of: Vec<usize> = members
        .iter()
        .map(|&i| {
            let x = p.pos[i as usize];
            let c = |a: usize| g.coord(&x, a).clamp(0, g.n[a] as i64 - 1) as usize;
            g.cell_index([c(0), c(1), c(2)])
        })
        .collect();
    for &c in &cell_of {
        g.start[c + 1] += 1;
    }
    for k in 0..g.start.len() - 1 {
        g.start[k + 1] += g.start[k];
    }
    let mut fill = g.start.clone();
    for (k, &c) in cell_of.iter().enumerate() {
        g.items[fill[c] as usize] = members[k];
        fill[c] += 1;
    }
    g
}

fn morton(x: u64, y: u64, z: u64) -> u64 {
    fn spread(mut v: u64) -> u64 {
        v &= 0x1f_ffff;
        v = (v | (v << 32)) & 0x1f00000000ffff;
        v = (v | (v << 16)) & 0x1f0000ff0000ff;
        v = (v | (v << 8)) & 0x100f00f00f00f00f;
        v = (v | (v << 4)) & 0x10c30c30c30c30c3;
        v = (v | (v << 2)) & 0x1249249249249249;
        v
    }
    spread(x) | (spread(y) << 1) | (spread(z) << 2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::particles::Sphere;
    use rand::{Rng, SeedableRng};

    fn random_particles(n: usize, rmin: f64, rmax: f64, l: f64) -> Particles {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut p = Particles::default();
        for _ in 0..n {
            let s = Sphere {
                pos: Vec3::new(
                    rng.random::<f64>() * l,
                    rng.random::<f64>() * l,
                    rng.random::<f64>() * l,
                ),
                vel: Vec3::zeros(),
                omega: Vec3::zeros(),
                radius: rmin + (rmax - rmin) * rng.random::<f64>(),
                material: 0,
                group: FREE,
            };
            p.push(s, 1.0);
        }
        p
    }

    /// The list must hold exactly the brute-force pairs, once each, for a size ratio of 6
    /// with periodic and open axes.
    #[test]
    fn list_equals_brute_force_polydisperse_periodic() {
        let l = 0.1;
        let mut p = random_particles(1500, 1.0e-3, 6.0e-3, l);
        let domain = Domain {
            lo: Vec3::zeros(),
            hi: Vec3::repeat(l),
            periodic: [true, false, true],
        };
        let mut ns = NeighbourSearch::new(0.5e-3, 0.0);
        let mut pairs = PairList::default();
        ns.rebuild(&mut p, &domain, &mut pairs);
        let shifts = domain.shift_table();
        let mut found = std::collections::BTreeSet::new();
        for i in 0..p.len() {
            for q in pairs.row(i) {
                let j = pairs.partner[q] as usize;
                let key = (i.min(j), i.max(j));
                assert!(found.insert(key), "pair {key:?} listed twice");
                let d = (p.pos[j] + shifts[pairs.shift[q] as usize] - p.pos[i]).norm();
                assert!(d < p.radius[i] + p.radius[j] + 0.5e-3 + 1e-15);
            }
        }
        let mut brute = std::collections::BTreeSet::new();
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let s = domain.min_image_shift(&p.pos[i], &p.pos[j]);
                let d = (p.pos[j] + shifts[s as usize] - p.pos[i]).norm();
                if d < p.radius[i] + p.radius[j] + 0.5e-3 {
                    brute.insert((i, j));
                }
            }
        }
        assert_eq!(found, brute);
    }

    #[test]
    fn history_follows_pairs_through_resort() {
        let l = 0.05;
        let mut p = random_particles(800, 1.0e-3, 2.0e-3, l);
        let domain = Domain {
            lo: Vec3::zeros(),
            hi: Vec3::repeat(l),
            periodic: [true, true, true],
        };
        let mut ns = NeighbourSearch::new(0.5e-3, 0.0);
        let mut pairs = PairList::default();
        ns.rebuild(&mut p, &domain, &mut pairs);
        // Tag each pair's history with its ids (oriented first -> partner).
        let tag = |a: u32, b: u32| Vec3::new(a as f64, b as f64, 1.0);
        let mut expect = std::collections::HashMap::new();
        for i in 0..p.len() {
            for q in pairs.row(i) {
                let (a, b) = (p.id[i], p.id[pairs.partner[q] as usize]);
                pairs.hist[q] = tag(a, b);
                expect.insert((a, b), tag(a, b));
            }
        }
        // Move everything by a tiny amount and force a rebuild with a reversed order.
        p.pos.reverse();
        p.id.reverse();
        p.radius.reverse();
        // The old list's indices refer to the old order: emulate by rebuilding via permute.
        let n = p.len() as u32;
        let rev: Vec<u32> = (0..n).rev().collect();
        p.permute(&rev); // back to the original order, consistent with `pairs`
        ns.rebuild(&mut p, &domain, &mut pairs);
        for i in 0..p.len() {
            for q in pairs.row(i) {
                let (a, b) = (p.id[i], p.id[pairs.partner[q] as usize]);
                let h = pairs.hist[q];
                if let Some(e) = expect.get(&(a, b)) {
                    assert_eq!(h, *e);
                } else {
                    assert_eq!(h, -expect[&(b, a)]);
                }
            }
        }
    }
}
