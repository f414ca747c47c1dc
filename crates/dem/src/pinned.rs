//! Work pinned to pool threads: piece b of a step's passes always runs on pool thread
//! b mod (thread count), pass after pass.
//!
//! Why: the pair forces on several threads are assembled per particle block
//! (`block_assembly`), and rayon's work stealing hands each pass's pieces to whichever
//! thread is free. A sphere's force written on one core was then kicked on the other, and
//! its cache lines crossed cores at every pass. Pinning block b to thread b keeps a
//! block's particles in one core's cache for the whole step. The bits cannot depend on it:
//! which thread runs a piece never changes what the piece computes.
use std::sync::Mutex;

/// `op(b, pieces[b])` for every piece, piece b on pool thread b mod the pool's size;
/// results in piece order. Called from outside a pool it uses the global one (rayon's
/// `broadcast`).
pub(crate) fn on_pinned_threads<T, R, F>(pieces: Vec<T>, op: F) -> Vec<R>
where
    T: Send,
    R: Send,
    F: Fn(usize, T) -> R + Sync,
{
    let n = pieces.len();
    // Each slot is taken exactly once, by its own thread: the locks are never contended.
    let slots: Vec<Mutex<Option<T>>> = pieces.into_iter().map(|p| Mutex::new(Some(p))).collect();
    let per_thread: Vec<Vec<(usize, R)>> = rayon::broadcast(|ctx| {
        (ctx.index()..n)
            .step_by(ctx.num_threads())
            .map(|b| {
                let piece = slots[b]
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .take()
                    .expect("each piece runs once");
                (b, op(b, piece))
            })
            .collect()
    });
    let mut out: Vec<Option<R>> = (0..n).map(|_| None).collect();
    for (b, r) in per_thread.into_iter().flatten() {
        out[b] = Some(r);
    }
    out.into_iter()
        .map(|r| r.expect("every piece ran"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_piece_runs_once_on_its_thread_in_order() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let out = pool.install(|| {
            on_pinned_threads((0..7).collect(), |b, x: usize| {
                (b, x * 10, rayon::current_thread_index().unwrap())
            })
        });
        for (b, &(ib, x, thread)) in out.iter().enumerate() {
            assert_eq!((ib, x, thread), (b, b * 10, b % 3));
        }
    }

    /// Simulations stepped inside a parallel loop (the stress matrix runs its cells so)
    /// broadcast from inside pool jobs: every thread must still serve the others' pieces.
    #[test]
    fn nested_in_a_parallel_loop_every_call_completes() {
        use rayon::prelude::*;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let sums: Vec<usize> = pool.install(|| {
            (0..6)
                .into_par_iter()
                .map(|cell| {
                    (0..200)
                        .map(|step| {
                            on_pinned_threads(vec![cell, step], |b, x| b + x)
                                .iter()
                                .sum::<usize>()
                        })
                        .sum()
                })
                .collect()
        });
        for (cell, s) in sums.iter().enumerate() {
            assert_eq!(*s, (0..200).map(|step| cell + step + 1).sum::<usize>());
        }
    }
}
