//! Struct-of-arrays sphere storage. Index order is the engine's working order (it is
//! re-sorted along a space-filling curve at neighbour rebuilds); `id` is the stable name.
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Group 0 means "free": integrated individually. Any other group is a rigid body
/// (see [`crate::geometry::bodies`]).
pub const FREE: u32 = 0;

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Particles {
    pub id: Vec<u32>,
    pub pos: Vec<Vec3>,
    pub vel: Vec<Vec3>,
    pub omega: Vec<Vec3>,
    pub force: Vec<Vec3>,
    pub torque: Vec<Vec3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    /// Moment of inertia of a solid sphere, (2/5) m r^2.
    pub inertia: Vec<f64>,
    /// 1/m and 1/I, so the kicks multiply instead of divide.
    pub inv_mass: Vec<f64>,
    pub inv_inertia: Vec<f64>,
    pub material: Vec<u16>,
    pub group: Vec<u32>,
}

/// One sphere as given by a scene or generator, before it joins the arrays.
#[derive(Debug, Clone, Copy)]
pub struct Sphere {
    pub pos: Vec3,
    pub vel: Vec3,
    pub omega: Vec3,
    pub radius: f64,
    pub material: u16,
    pub group: u32,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Append a sphere of the given density; returns its index.
    pub fn push(&mut self, s: Sphere, density: f64) -> usize {
        let id = self.len() as u32;
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * s.radius.powi(3);
        self.id.push(id);
        self.pos.push(s.pos);
        self.vel.push(s.vel);
        self.omega.push(s.omega);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.radius.push(s.radius);
        self.mass.push(mass);
        let inertia = 0.4 * mass * s.radius * s.radius;
        self.inertia.push(inertia);
        self.inv_mass.push(1.0 / mass);
        self.inv_inertia.push(1.0 / inertia);
        self.material.push(s.material);
        self.group.push(s.group);
        id as usize
    }

    /// Reorder every array so that new index k holds old index `perm[k]`.
    pub fn permute(&mut self, perm: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
            let new: Vec<T> = perm.iter().map(|&o| v[o as usize]).collect();
            *v = new;
        }
        apply(&mut self.id, perm);
        apply(&mut self.pos, perm);
        apply(&mut self.vel, perm);
        apply(&mut self.omega, perm);
        apply(&mut self.force, perm);
        apply(&mut self.torque, perm);
        apply(&mut self.radius, perm);
        apply(&mut self.mass, perm);
        apply(&mut self.inertia, perm);
        apply(&mut self.inv_mass, perm);
        apply(&mut self.inv_inertia, perm);
        apply(&mut self.material, perm);
        apply(&mut self.group, perm);
    }

    /// Index of each id: `index_of_id()[id] = index`.
    pub fn index_of_id(&self) -> Vec<u32> {
        let mut inv = vec![0u32; self.len()];
        for (k, &id) in self.id.iter().enumerate() {
            inv[id as usize] = k as u32;
        }
        inv
    }

    pub fn max_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(0.0, f64::max)
    }
    pub fn min_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(f64::INFINITY, f64::min)
    }
    pub fn mean_diameter(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        2.0 * self.radius.iter().sum::<f64>() / self.len() as f64
    }
}
