//! Bulk stress of a slab of the packing (compression positive):
//!   sigma = (1/V) [ sum_pairs F_ij (x) l_ij + sum_i m_i v'_i (x) v'_i ]
//! with F_ij the force (contact + lubrication) that sphere i exerts on j, l_ij = x_j - x_i,
//! over the pairs whose midpoint lies in the slab, and v' the velocity relative to the mean
//! flow `mean_velocity(z)` for the spheres whose centre lies in it (free spheres only).
use crate::engine::simulation::Simulation;
use crate::geometry::particles::FREE;
use crate::Vec3;
use nalgebra::Matrix3;

pub fn slab_stress(
    sim: &Simulation,
    z0: f64,
    z1: f64,
    area: f64,
    mean_velocity: &dyn Fn(f64) -> Vec3,
) -> Matrix3<f64> {
    let p = &sim.particles;
    let shifts = sim.domain.shift_table();
    let pl = &sim.pairs;
    let mut s = Matrix3::zeros();
    for i in 0..p.len() {
        for q in pl.row(i) {
            let j = pl.partner[q] as usize;
            let l = p.pos[j] + shifts[pl.shift[q] as usize] - p.pos[i];
            let mid = p.pos[i].z + 0.5 * l.z;
            if mid < z0 || mid >= z1 {
                continue;
            }
            if let Some(f_on_i) = sim.pair_force_now(i, q) {
                s += (-f_on_i) * l.transpose();
            }
        }
    }
    for i in 0..p.len() {
        let z = p.pos[i].z;
        if p.group[i] == FREE && z >= z0 && z < z1 {
            let v = p.vel[i] - mean_velocity(z);
            s += p.mass[i] * v * v.transpose();
        }
    }
    s / (area * (z1 - z0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::domain::Domain;
    use crate::geometry::particles::{Particles, Sphere};
    use crate::physics::material::{DampingModel, Material};

    /// Two spheres pressed together along z at rest: sigma_zz = F l / V, nothing else.
    #[test]
    fn pressed_pair_gives_its_contact_stress() {
        let mut p = Particles::default();
        let r = 1e-3;
        for z in [0.0, 2.0 * r - 1e-6] {
            p.push(
                Sphere {
                    pos: Vec3::new(0.0, 0.0, z),
                    vel: Vec3::zeros(),
                    omega: Vec3::zeros(),
                    radius: r,
                    material: 0,
                    group: FREE,
                },
                2650.0,
            );
        }
        let dom = Domain {
            lo: Vec3::repeat(-0.01),
            hi: Vec3::repeat(0.01),
            periodic: [false; 3],
        };
        let mut sim = Simulation::new(
            p,
            dom,
            vec![Material::granite()],
            DampingModel::TsujiClamped,
            vec![],
            vec![],
            Vec3::zeros(),
            1e-8,
            1e-4,
            10.0,
        );
        sim.initialize();
        let s = slab_stress(&sim, -0.005, 0.005, 1e-4, &|_| Vec3::zeros());
        let a = sim.particles.id.iter().position(|&k| k == 0).unwrap();
        let f = sim.particles.force[a].z.abs();
        let expect = f * (2.0 * r - 1e-6) / (1e-4 * 0.01);
        assert!(
            (s[(2, 2)] / expect - 1.0).abs() < 1e-12,
            "{} vs {expect}",
            s[(2, 2)]
        );
        assert!(s[(0, 0)].abs() < 1e-12 * expect && s[(0, 2)].abs() < 1e-12 * expect);
    }
}
