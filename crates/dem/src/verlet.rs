//! The velocity-Verlet passes over the free spheres, cut into pieces that threads run.
//!
//! On several threads the pieces are the force assembly's particle blocks, each pinned to
//! its own thread (`pinned`), so a block's spheres stay in one core's cache from the first
//! half kick through the forces to the second. Otherwise they are fixed chunks of
//! [`CHUNK`] spheres shared out by work stealing. Every sphere's update depends on that
//! sphere alone, and the reductions (any sphere too far, the lowest bad index) do not
//! depend on the order, so the bits are the same for any cut.
use crate::neighbour::CHUNK;
use crate::particles::{Particles, FREE};
use crate::pinned::on_pinned_threads;
use crate::simulation::split_at_bounds;
use crate::Vec3;
use rayon::prelude::*;

/// How a step's per-sphere passes are cut, and whether the pieces are pinned to threads.
#[derive(Debug, Clone)]
pub(crate) struct PassPlan {
    /// Piece b holds spheres `bounds[b]..bounds[b + 1]`.
    pub bounds: Vec<usize>,
    pub pinned: bool,
}

impl PassPlan {
    /// Fixed chunks of [`CHUNK`] spheres, shared out by work stealing.
    pub fn chunks(n: usize) -> Self {
        let mut bounds: Vec<usize> = (0..n).step_by(CHUNK).collect();
        bounds.push(n);
        PassPlan {
            bounds,
            pinned: false,
        }
    }

    /// `op(b, piece b)` for every piece; results in piece order.
    pub fn run<T, R, F>(&self, pieces: Vec<T>, op: F) -> Vec<R>
    where
        T: Send,
        R: Send,
        F: Fn(usize, T) -> R + Sync,
    {
        if self.pinned {
            on_pinned_threads(pieces, op)
        } else {
            pieces
                .into_par_iter()
                .enumerate()
                .map(|(b, piece)| op(b, piece))
                .collect()
        }
    }
}

/// Read-only pieces of `v` at `bounds`.
fn cut<'a, T>(v: &'a [T], bounds: &[usize]) -> Vec<&'a [T]> {
    bounds.windows(2).map(|w| &v[w[0]..w[1]]).collect()
}

/// First half kick and drift of the free spheres, and every sphere's force and torque reset
/// by `reset` for this step's accumulation. True if a free sphere moved further than
/// `sqrt(lim2)` from `ref_pos` (the Verlet-skin check rides along: one pass over `pos`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn kick_drift_reset<Z>(
    p: &mut Particles,
    ref_pos: &[Vec3],
    plan: &PassPlan,
    h: f64,
    dt: f64,
    lim2: f64,
    reset: Z,
) -> bool
where
    Z: Fn(u32, f64) -> (Vec3, Vec3) + Sync,
{
    let b = &plan.bounds;
    let pieces: Vec<_> = split_at_bounds(&mut p.vel, b)
        .into_iter()
        .zip(split_at_bounds(&mut p.omega, b))
        .zip(split_at_bounds(&mut p.pos, b))
        .zip(split_at_bounds(&mut p.force, b))
        .zip(split_at_bounds(&mut p.torque, b))
        .zip(cut(&p.inv_mass, b))
        .zip(cut(&p.inv_inertia, b))
        .zip(cut(&p.mass, b))
        .zip(cut(&p.group, b))
        .zip(cut(ref_pos, b))
        .collect();
    plan.run(
        pieces,
        |_, (((((((((v, w), x), f), t), im), ii), m), grp), x0)| {
            // Every slice cut to one length: one bounds check covers them all.
            let len = v.len();
            let (w, x, f, t) = (&mut w[..len], &mut x[..len], &mut f[..len], &mut t[..len]);
            let (im, ii, m, grp, x0) = (&im[..len], &ii[..len], &m[..len], &grp[..len], &x0[..len]);
            let mut far = false;
            for k in 0..len {
                if grp[k] == FREE {
                    v[k] += (h * im[k]) * f[k];
                    w[k] += (h * ii[k]) * t[k];
                    x[k] += dt * v[k];
                    far |= (x[k] - x0[k]).norm_squared() > lim2;
                }
                (f[k], t[k]) = reset(grp[k], m[k]);
            }
            far
        },
    )
    .into_iter()
    .any(|far| far)
}

/// Second half kick of the free spheres; the lowest index of a free sphere whose speed
/// exceeds `sqrt(bound2)` or whose spin is not finite, if any.
pub(crate) fn kick_check(p: &mut Particles, plan: &PassPlan, h: f64, bound2: f64) -> Option<usize> {
    let b = &plan.bounds;
    let pieces: Vec<_> = split_at_bounds(&mut p.vel, b)
        .into_iter()
        .zip(split_at_bounds(&mut p.omega, b))
        .zip(cut(&p.force, b))
        .zip(cut(&p.torque, b))
        .zip(cut(&p.inv_mass, b))
        .zip(cut(&p.inv_inertia, b))
        .zip(cut(&p.group, b))
        .collect();
    plan.run(pieces, |piece, ((((((v, w), f), t), im), ii), g)| {
        let len = v.len();
        let (w, f, t) = (&mut w[..len], &f[..len], &t[..len]);
        let (im, ii, g) = (&im[..len], &ii[..len], &g[..len]);
        let mut first_bad = None;
        for k in 0..len {
            if g[k] == FREE {
                v[k] += (h * im[k]) * f[k];
                w[k] += (h * ii[k]) * t[k];
                let s2 = v[k].norm_squared();
                if first_bad.is_none() && !(s2 <= bound2 && w[k].norm_squared().is_finite()) {
                    first_bad = Some(b[piece] + k);
                }
            }
        }
        first_bad
    })
    .into_iter()
    .flatten()
    .min()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunk_plan_covers_every_sphere_once() {
        for n in [0, 1, CHUNK - 1, CHUNK, CHUNK + 1, 5 * CHUNK + 7] {
            let plan = PassPlan::chunks(n);
            assert_eq!(plan.bounds.first(), Some(&0));
            assert_eq!(plan.bounds.last(), Some(&n));
            assert!(plan
                .bounds
                .windows(2)
                .all(|w| w[0] <= w[1] && w[1] - w[0] <= CHUNK));
        }
    }
}
