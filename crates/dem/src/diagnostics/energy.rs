//! The energy balance of a run: kinetic, rotational, elastic (pairs and walls), gravity,
//! the loads' potential, external work, and the dissipation that closes the balance.
use crate::engine::simulation::{fixed_sum, Simulation};
use crate::geometry::particles::FREE;
use crate::geometry::walls::Placed;
use crate::physics::hertz_mindlin::elastic_energy;
use serde::{Deserialize, Serialize};

/// Energies in J. `dissipated_j` closes the balance: external work minus the change of
/// mechanical energy (so it also holds any integration error).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct EnergyReport {
    pub kinetic_j: f64,
    pub rotational_j: f64,
    pub elastic_j: f64,
    pub gravity_j: f64,
    pub load_j: f64,
    pub external_work_j: f64,
    pub dissipated_j: f64,
}

impl EnergyReport {
    pub fn mechanical_j(&self) -> f64 {
        self.kinetic_j + self.rotational_j + self.elastic_j + self.gravity_j + self.load_j
    }
}

impl Simulation {
    /// Energies now (a few passes over particles and pairs; call at output steps only).
    pub fn energy(&self) -> EnergyReport {
        let p = &self.particles;
        let free = |i: usize| p.group[i] == FREE;
        let kinetic_j = fixed_sum(p.len(), |i| {
            if free(i) {
                0.5 * p.mass[i] * p.vel[i].norm_squared()
            } else {
                0.0
            }
        });
        let rotational_j = fixed_sum(p.len(), |i| {
            if free(i) {
                0.5 * p.inertia[i] * p.omega[i].norm_squared()
            } else {
                0.0
            }
        });
        let gravity_j = fixed_sum(p.len(), |i| {
            if free(i) {
                -p.mass[i] * self.gravity.dot(&p.pos[i])
            } else {
                0.0
            }
        });
        let shifts = self.domain.shift_table();
        let nm = self.materials.len();
        let pl = &self.pairs;
        let pair_elastic = fixed_sum(p.len(), |i| {
            let mut e = 0.0;
            for q in pl.row(i) {
                let j = pl.partner[q] as usize;
                let d = (p.pos[j] + shifts[pl.shift[q] as usize] - p.pos[i]).norm();
                let rs = p.radius[i] + p.radius[j];
                if d < rs {
                    let pc = &self.pair_table[p.material[i] as usize * nm + p.material[j] as usize];
                    e += elastic_energy(pc, p.radius[i] * p.radius[j] / rs, rs - d, &pl.hist[q]);
                }
            }
            e
        });
        let nw = self.walls.len();
        let placed: Vec<Placed> = self.walls.iter().map(|w| w.placed(self.time)).collect();
        let wall_elastic = fixed_sum(p.len(), |i| {
            let mut e = 0.0;
            if free(i) {
                for (w, pl) in placed.iter().enumerate() {
                    if let Some(t) = pl.touch(&p.pos[i], p.radius[i]) {
                        let pc = &self.pair_table
                            [p.material[i] as usize * nm + self.walls[w].material as usize];
                        e +=
                            elastic_energy(pc, p.radius[i], t.overlap, &self.wall_hist[i * nw + w]);
                    }
                }
            }
            e
        });
        let load_j: f64 = self.bodies().map(|b| b.load_energy()).sum();
        let external_work_j: f64 = self.bodies().map(|b| b.work_j).sum();
        let mut r = EnergyReport {
            kinetic_j,
            rotational_j,
            elastic_j: pair_elastic + wall_elastic,
            gravity_j,
            load_j,
            external_work_j,
            dissipated_j: 0.0,
        };
        r.dissipated_j = external_work_j - (r.mechanical_j() - self.initial_energy_j);
        r
    }
}
