//! The simulation box: periodic axes and their image shifts.
use crate::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    pub lo: Vec3,
    pub hi: Vec3,
    pub periodic: [bool; 3],
}

impl Domain {
    pub fn length(&self) -> Vec3 {
        self.hi - self.lo
    }

    /// The 27 image shifts; pair lists store an index into this table (1 byte per pair)
    /// so the step loop adds a vector instead of rounding for the minimum image.
    pub fn shift_table(&self) -> [Vec3; 27] {
        let l = self.length();
        let mut t = [Vec3::zeros(); 27];
        for (k, s) in t.iter_mut().enumerate() {
            let sx = (k % 3) as f64 - 1.0;
            let sy = ((k / 3) % 3) as f64 - 1.0;
            let sz = (k / 9) as f64 - 1.0;
            *s = Vec3::new(sx * l.x, sy * l.y, sz * l.z);
        }
        t
    }

    /// Index of the image shift that brings `xj` nearest to `xi` (minimum image).
    pub fn min_image_shift(&self, xi: &Vec3, xj: &Vec3) -> u8 {
        let l = self.length();
        let mut k = 0usize;
        let mut stride = 1usize;
        for a in 0..3 {
            let mut s = 1usize; // no shift
            if self.periodic[a] {
                let d = xj[a] - xi[a];
                if d > 0.5 * l[a] {
                    s = 0;
                } else if d < -0.5 * l[a] {
                    s = 2;
                }
            }
            k += s * stride;
            stride *= 3;
        }
        k as u8
    }

    /// Wrap a position into [lo, hi) along the periodic axes.
    pub fn wrap(&self, x: &mut Vec3) {
        for a in 0..3 {
            if self.periodic[a] {
                let l = self.hi[a] - self.lo[a];
                let mut v = x[a];
                if v < self.lo[a] || v >= self.hi[a] {
                    v = self.lo[a] + (v - self.lo[a]).rem_euclid(l);
                    if v >= self.hi[a] {
                        v = self.lo[a];
                    }
                }
                x[a] = v;
            }
        }
    }
}

/// The no-shift entry of [`Domain::shift_table`].
pub const NO_SHIFT: u8 = 13;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shift_brings_image_nearest() {
        let d = Domain {
            lo: Vec3::zeros(),
            hi: Vec3::new(1.0, 2.0, 3.0),
            periodic: [true, true, false],
        };
        let t = d.shift_table();
        let xi = Vec3::new(0.05, 1.95, 0.5);
        let xj = Vec3::new(0.95, 0.05, 0.6);
        let s = d.min_image_shift(&xi, &xj);
        let dx = xj + t[s as usize] - xi;
        assert!((dx - Vec3::new(-0.1, 0.1, 0.1)).norm() < 1e-12);
        assert_eq!(d.min_image_shift(&xi, &xi), NO_SHIFT);
    }

    #[test]
    fn wrap_is_idempotent() {
        let d = Domain {
            lo: Vec3::zeros(),
            hi: Vec3::new(1.0, 1.0, 1.0),
            periodic: [true, false, true],
        };
        let mut x = Vec3::new(-0.25, 5.0, 2.5);
        d.wrap(&mut x);
        assert!((x - Vec3::new(0.75, 5.0, 0.5)).norm() < 1e-12);
    }
}
