//! The wall force pass: every sphere near a wall, chunk by chunk, through the sphere-wall
//! law of `physics::wall_contact`; each wall's reaction summed in a fixed order (chunk
//! partial sums combined in chunk order), so the bits do not depend on the thread count.
use crate::engine::simulation::Simulation;
use crate::geometry::particles::FREE;
use crate::geometry::walls::Placed;
use crate::physics::hertz_mindlin::clear;
use crate::physics::wall_contact::{sphere_wall_force, WallTouch};
use crate::search::neighbour::CHUNK;
use crate::Vec3;
use rayon::prelude::*;

impl Simulation {
    #[inline(never)]
    pub(crate) fn wall_forces(&mut self, dt: f64) {
        let nw = self.walls.len();
        if nw == 0 {
            return;
        }
        let t = self.time;
        let placed: Vec<Placed> = self.walls.iter().map(|w| w.placed(t)).collect();
        let motion: Vec<_> = self.walls.iter().map(|w| w.body.motion_at(t)).collect();
        let nm = self.materials.len();
        let table = &self.pair_table;
        let walls = &self.walls;
        let lub = self.lubrication;
        let reach = lub.map(|l| l.wall_h_max_m).unwrap_or(0.0);
        let p = &mut self.particles;
        let (pos, vel, omega, radius, mass, material, group) = (
            &p.pos,
            &p.vel,
            &p.omega,
            &p.radius,
            &p.mass,
            &p.material,
            &p.group,
        );
        let partials: Vec<Vec<Vec3>> = p
            .force
            .par_chunks_mut(CHUNK)
            .zip(p.torque.par_chunks_mut(CHUNK))
            .zip(self.wall_hist.par_chunks_mut(CHUNK * nw))
            .enumerate()
            // The near-sphere list is reused from chunk to chunk of one rayon job.
            .map_init(Vec::new, |near, (c, ((fc, tc), hc))| {
                let mut sum = vec![Vec3::zeros(); nw];
                let span = c * CHUNK..c * CHUNK + fc.len();
                // Wall by wall: a sphere's force still receives the walls in order, and each
                // wall's sum the spheres in order, so the bits are those of sphere by sphere.
                for (w, pl) in placed.iter().enumerate() {
                    let rad = &radius[span.clone()];
                    pl.collect_near(&pos[span.clone()], rad, reach, near);
                    // Spheres away from the wall: their histories are zero from now on.
                    let clear_between = |hc: &mut [Vec3], from: usize, to: usize| {
                        if from < to {
                            let stride = hc[from * nw + w..].iter_mut().step_by(nw);
                            stride.take(to - from).for_each(clear);
                        }
                    };
                    let mut done = 0;
                    for &(k, tch) in near.iter() {
                        let k = k as usize;
                        clear_between(hc, done, k);
                        done = k + 1;
                        let i = span.start + k;
                        let xi = &mut hc[k * nw + w];
                        // Members of rigid groups meet walls through their body only.
                        if group[i] != FREE {
                            clear(xi);
                            continue;
                        }
                        let r = rad[k];
                        let v_wall = motion[w].point_velocity(&tch.point);
                        let v_rel = vel[i] + (r * omega[i]).cross(&tch.n) - v_wall;
                        let pc = &table[material[i] as usize * nm + walls[w].material as usize];
                        let touch = WallTouch {
                            n: tch.n,
                            overlap: tch.overlap,
                            v_rel,
                        };
                        let (f, ft) =
                            sphere_wall_force(pc, lub.as_ref(), &touch, r, mass[i], xi, dt);
                        fc[k] += f;
                        tc[k] += r * tch.n.cross(&ft);
                        sum[w] -= f;
                    }
                    clear_between(hc, done, fc.len());
                }
                sum
            })
            .collect();
        for (w, wall) in self.walls.iter_mut().enumerate() {
            let mut f = Vec3::zeros();
            for part in &partials {
                f += part[w];
            }
            wall.body.force = f;
        }
    }
}
