//! Pair forces on several threads, bit-identical to one thread.
//!
//! The particles (in Morton order after each rebuild, so a block is a compact region) are
//! cut into contiguous blocks, one per thread. Block b owns its particles' forces and
//! torques and the list rows of its particles, hence those pairs' histories. A pair whose
//! partner lies in another block is a *cross* pair: the owner of its row evaluates it
//! (advancing the history) and adds the force to its own particle only. It is evaluated a
//! second time, read-only, from the history as it stood at the start of the step (the first
//! phase, before any block advances a history), and the partner's block adds that reaction
//! to the partner in the second phase. The evaluation is deterministic, so both see the same
//! numbers.
//!
//! The first phase is shared out evenly over the threads, not by block: the half list keeps
//! j > i, so nearly every cross pair's partner lies in a later block, and phase 1 by block
//! fell on the last thread while the others waited. Measured, old binary against new side
//! by side: README, Performance (`results/bench/host-2026-12-18/threads_ab`). Pinning each
//! block and its spheres' integration passes to one pool thread (rayon's `broadcast`, so a
//! block's data would stay in one core's cache) was tried as well and measured no better:
//! pinned against not, 1.48x against 1.71x at 20,000 spheres and 1.75x against 1.72x at
//! 180,000 (`results/bench/host-2026-12-18/pinning_ab`); a pinned piece cannot be stolen when
//! the VM takes a core away, which its low rounds suggest.
//!
//! Bit-identity: on one thread each particle's force sums its pairs in increasing list
//! index q. A particle of block b receives, in that order, the cross pairs from earlier
//! blocks (q below b's rows), the pairs of b's rows, then the cross pairs from later blocks;
//! block b adds them in exactly that order, so every sum is the same for any block count.
//!
//! Why not per-pair force slots gathered per particle (the previous scheme): writing 49
//! bytes per pair and reading them back through an incidence list cost about as much as
//! evaluating the pairs (measured 1.08x on two threads at 20,000 spheres); here the extra
//! work is the cross pairs, a few percent of the list.
use crate::engine::pair_kernel::{
    evaluate_rows, evaluate_walk, KernelLanes, PairCtx, ReadHistories, WalkPair,
};
use crate::engine::simulation::split_at_bounds;
use crate::search::neighbour::PairList;
use crate::Vec3;
use rayon::prelude::*;

/// A partition of the particles into blocks and the cross pairs each block re-evaluates.
#[derive(Debug, Clone, Default)]
pub(crate) struct Blocks {
    /// Block b holds particles `bounds[b]..bounds[b + 1]`...
    bounds: Vec<usize>,
    /// ... and their rows, list pairs `pair_bounds[b]..pair_bounds[b + 1]`.
    pair_bounds: Vec<usize>,
    /// Per block, the cross pairs (i, q) whose partner lies in the block, increasing q.
    cross: Vec<Vec<(u32, u32)>>,
    /// Thread t's share of block b's cross-pair reactions this step, at t * blocks + b
    /// (reused between steps).
    stash: Vec<Vec<Reaction>>,
}

/// What a cross pair adds to the partner j: minus `force`, and `torque_j`.
#[derive(Debug, Clone, Copy)]
struct Reaction {
    q: u32,
    j: u32,
    force: Vec3,
    torque_j: Vec3,
}

impl Blocks {
    /// `nblocks` blocks of about equal pair counts (the evaluation's cost).
    pub fn new(pl: &PairList, n: usize, nblocks: usize) -> Self {
        let np = pl.len();
        let mut bounds: Vec<usize> = (0..=nblocks)
            .map(|b| {
                let target = (np * b / nblocks) as u32;
                pl.row_start[..n].partition_point(|&s| s < target)
            })
            .collect();
        bounds[0] = 0;
        bounds[nblocks] = n;
        let mut cross = vec![Vec::new(); nblocks];
        for b in 0..nblocks {
            for i in bounds[b]..bounds[b + 1] {
                for q in pl.row(i) {
                    let j = pl.partner[q] as usize;
                    if !(bounds[b]..bounds[b + 1]).contains(&j) {
                        let bj = bounds.partition_point(|&s| s <= j) - 1;
                        cross[bj].push((i as u32, q as u32));
                    }
                }
            }
        }
        let pair_bounds = bounds.iter().map(|&i| pl.row_start[i] as usize).collect();
        Blocks {
            bounds,
            pair_bounds,
            cross,
            stash: vec![Vec::new(); nblocks * nblocks],
        }
    }

    pub fn count(&self) -> usize {
        self.cross.len()
    }

    /// Add every listed pair's force and torque (`force`, `torque` hold the rest already)
    /// and advance the histories, as [`evaluate_rows`] over all rows on one thread would.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble<const LUB: bool, const COAT: bool>(
        &mut self,
        ctx: &PairCtx,
        pl: &PairList,
        owner: &[u32],
        lanes: &mut [KernelLanes],
        hist: &mut [Vec3],
        maybe_hist: &mut [u8],
        force: &mut [Vec3],
        torque: &mut [Vec3],
    ) {
        // Phase 1: the cross pairs, read-only, from the histories at the start of the step.
        // The half list keeps j > i, so nearly every cross pair has its partner in a later
        // block: shared out by block, this phase would all fall on the last threads. Thread
        // t takes the t-th share of every block's cross pairs instead.
        let nb = self.cross.len();
        {
            let read = &*hist;
            let cross = &self.cross;
            self.stash
                .par_chunks_mut(nb)
                .zip(&mut *lanes)
                .enumerate()
                .for_each(|(t, (stash, lanes))| {
                    for (b, stash) in stash.iter_mut().enumerate() {
                        stash.clear();
                        let list = &cross[b];
                        let share = &list[list.len() * t / nb..list.len() * (t + 1) / nb];
                        let walk = share.iter().map(|&(i, q)| WalkPair {
                            i: i as usize,
                            q: q as usize,
                            j: pl.partner[q as usize] as usize,
                            shift: pl.shift[q as usize],
                        });
                        let mut h = ReadHistories(read);
                        evaluate_walk::<LUB, COAT, _, _>(
                            ctx,
                            pl,
                            walk,
                            &mut h,
                            lanes,
                            |q, _, j, load| {
                                stash.push(Reaction {
                                    q: q as u32,
                                    j: j as u32,
                                    force: load.force,
                                    torque_j: load.torque_j,
                                })
                            },
                        );
                    }
                });
        }
        // Phase 2: each block's rows, writing their histories, then the reactions in order.
        let (bounds, pair_bounds, stash) = (&self.bounds, &self.pair_bounds, &self.stash);
        split_at_bounds(force, bounds)
            .into_par_iter()
            .zip(split_at_bounds(torque, bounds))
            .zip(split_at_bounds(hist, pair_bounds))
            .zip(split_at_bounds(maybe_hist, pair_bounds))
            .zip(lanes)
            .enumerate()
            .for_each(|(b, ((((fb, tb), hb), mb), lanes))| {
                let (lo, hi) = (bounds[b], bounds[b + 1]);
                // What a pair adds to its partner j, a particle of this block.
                let react = |fb: &mut [Vec3], tb: &mut [Vec3], j: usize, f: Vec3, tj: Vec3| {
                    fb[j - lo] -= f;
                    tb[j - lo] += tj;
                };
                let first_own = pair_bounds[b] as u32;
                // Block b's reactions in increasing q: thread 0's share, thread 1's, ...
                let shares = || (0..nb).map(|t| &stash[t * nb + b]);
                for r in shares().flat_map(|s| &s[..s.partition_point(|r| r.q < first_own)]) {
                    react(fb, tb, r.j as usize, r.force, r.torque_j);
                }
                evaluate_rows::<LUB, COAT, _>(
                    ctx,
                    pl,
                    owner,
                    lanes,
                    lo..hi,
                    hb,
                    mb,
                    pair_bounds[b],
                    |_, i, j, load| {
                        fb[i - lo] += load.force;
                        tb[i - lo] += load.torque_i;
                        if (lo..hi).contains(&j) {
                            react(fb, tb, j, load.force, load.torque_j);
                        }
                    },
                );
                for r in shares().flat_map(|s| &s[s.partition_point(|r| r.q < first_own)..]) {
                    react(fb, tb, r.j as usize, r.force, r.torque_j);
                }
            });
    }
}
