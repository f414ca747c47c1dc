//! Driven bodies: the motion shared by walls and rigid groups of glued spheres.
//!
//! A body translates with a prescribed velocity, or, when it carries a [`Load`], moves
//! freely along the load's direction under the load plus the contact force it receives
//! (a servo/loaded wall: the shear cell's top wall at constant sigma, the compactor's
//! pressure plate), keeping the prescribed velocity across that direction. Its
//! orientation may precess about the vertical ([`Precession`], the gyratory mould).
//! Gravity does not act on driven bodies: the load is the whole external force.
use crate::Vec3;
use nalgebra::Rotation3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// Constant applied force; its direction is the body's free axis.
    pub force_n: [f64; 3],
    /// Inertia of the body along the free axis.
    pub mass_kg: f64,
}

/// Gyration without spin: orientation R(t) = Rz(phi) Ry(tilt) Rz(-phi), phi = phase + rate t,
/// so the body's axis traces a cone about the vertical while the body does not turn about
/// its own axis. Angular velocity Omega = rate (e_z - R e_z).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Precession {
    pub tilt_rad: f64,
    pub rate_rad_s: f64,
    #[serde(default)]
    pub phase_rad: f64,
    /// Fixed point of the rotation (moves with the body's translation).
    pub pivot_m: [f64; 3],
}

impl Precession {
    pub fn rotation(&self, t: f64) -> Rotation3<f64> {
        let phi = self.phase_rad + self.rate_rad_s * t;
        let z = Vec3::z_axis();
        let y = Vec3::y_axis();
        Rotation3::from_axis_angle(&z, phi)
            * Rotation3::from_axis_angle(&y, self.tilt_rad)
            * Rotation3::from_axis_angle(&z, -phi)
    }
    pub fn angular_velocity(&self, t: f64) -> Vec3 {
        let ez = Vec3::z();
        self.rate_rad_s * (ez - self.rotation(t) * ez)
    }
}

/// Horizontal circular motion that keeps a body (an end plate of a gyratory mould)
/// centred on the axis of a [`Precession`] with the same parameters, at the body's current
/// height, without turning it: the plate stays horizontal while its centre follows the
/// tilted axis, offset (z - z_pivot) tan(tilt) (cos phi, sin phi, 0), phi = phase + rate t.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    pub tilt_rad: f64,
    pub rate_rad_s: f64,
    #[serde(default)]
    pub phase_rad: f64,
    /// The precession's fixed point.
    pub pivot_m: [f64; 3],
}

impl Orbit {
    /// Horizontal offset of a point at height z at time t, and its rate of change for a
    /// point rising at vz.
    pub fn offset_and_rate(&self, z: f64, vz: f64, t: f64) -> (Vec3, Vec3) {
        self.at(t).offset_and_rate(z, vz)
    }

    /// The orbit's phase at time t, for any number of points.
    pub fn at(&self, t: f64) -> OrbitAt {
        let phi = self.phase_rad + self.rate_rad_s * t;
        let (s, c) = phi.sin_cos();
        OrbitAt {
            s,
            c,
            tan: self.tilt_rad.tan(),
            rate_rad_s: self.rate_rad_s,
            pivot_z: self.pivot_m[2],
        }
    }
}

/// An [`Orbit`] at one time: its sine, cosine and tangent taken once.
#[derive(Debug, Clone, Copy)]
pub struct OrbitAt {
    s: f64,
    c: f64,
    tan: f64,
    rate_rad_s: f64,
    pivot_z: f64,
}

impl OrbitAt {
    /// See [`Orbit::offset_and_rate`].
    pub fn offset_and_rate(&self, z: f64, vz: f64) -> (Vec3, Vec3) {
        let (s, c, tan) = (self.s, self.c, self.tan);
        let r = (z - self.pivot_z) * tan;
        let offset = Vec3::new(r * c, r * s, 0.0);
        let rate = Vec3::new(
            -r * self.rate_rad_s * s + vz * tan * c,
            r * self.rate_rad_s * c + vz * tan * s,
            0.0,
        );
        (offset, rate)
    }
}

/// A body's motion at one time: what [`Body::point_velocity`] needs, computed once. A wall
/// meets thousands of spheres per step (the 150 mm mould: its cylinder and plates), and
/// per sphere the call redid the precession's three rotations or the orbit's sine, cosine
/// and tangent (perf: 2 % of a compactor step in `sincos` alone). The same operations in
/// the same order, so the same bits.
#[derive(Debug, Clone, Copy)]
pub struct MotionAt {
    velocity: Vec3,
    turn: Turn,
}

#[derive(Debug, Clone, Copy)]
enum Turn {
    None,
    Orbit(OrbitAt),
    /// Angular velocity and the pivot's place.
    Precession(Vec3, Vec3),
}

impl MotionAt {
    /// Velocity of the material point of the body currently at `x`.
    pub fn point_velocity(&self, x: &Vec3) -> Vec3 {
        let v = self.velocity;
        match &self.turn {
            Turn::None => v,
            Turn::Orbit(o) => v + o.offset_and_rate(x.z, v.z).1,
            Turn::Precession(omega, pivot) => v + omega.cross(&(x - pivot)),
        }
    }
}

/// Runtime state of a driven body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    pub name: String,
    /// Prescribed velocity (its component along a load's axis is ignored).
    pub velocity: Vec3,
    pub load: Option<Load>,
    pub precession: Option<Precession>,
    /// Horizontal orbit following a precessing axis (end plates); translation only.
    #[serde(default)]
    pub orbit: Option<Orbit>,
    /// Velocity along the load axis (dynamic).
    pub axial_velocity: f64,
    /// Translation since t = 0.
    pub displacement: Vec3,
    /// Contact force received at the last force evaluation.
    pub force: Vec3,
    /// Work done on the particles by the prescribed part of the motion, J.
    pub work_j: f64,
}

impl Body {
    pub fn new(
        name: impl Into<String>,
        velocity: Vec3,
        load: Option<Load>,
        precession: Option<Precession>,
    ) -> Self {
        Body {
            name: name.into(),
            velocity,
            load,
            precession,
            orbit: None,
            axial_velocity: 0.0,
            displacement: Vec3::zeros(),
            force: Vec3::zeros(),
            work_j: 0.0,
        }
    }

    pub fn axis(&self) -> Option<Vec3> {
        self.load.map(|l| Vec3::from(l.force_n).normalize())
    }

    fn prescribed_velocity(&self) -> Vec3 {
        match self.axis() {
            Some(a) => self.velocity - self.velocity.dot(&a) * a,
            None => self.velocity,
        }
    }

    /// Current translational velocity.
    pub fn current_velocity(&self) -> Vec3 {
        match self.axis() {
            Some(a) => self.prescribed_velocity() + self.axial_velocity * a,
            None => self.velocity,
        }
    }

    /// Half a velocity-Verlet kick along the load axis.
    pub fn half_kick(&mut self, dt: f64) {
        if let (Some(l), Some(a)) = (self.load, self.axis()) {
            let f = (Vec3::from(l.force_n) + self.force).dot(&a);
            self.axial_velocity += 0.5 * dt * f / l.mass_kg;
        }
    }

    /// Translate by one step; returns the translation applied.
    pub fn drift(&mut self, dt: f64) -> Vec3 {
        let d = dt * self.current_velocity();
        self.displacement += d;
        d
    }

    /// Account the work done on the particles by the prescribed part of the motion.
    pub fn account_work(&mut self, dt: f64) {
        self.work_j -= self.force.dot(&self.prescribed_velocity()) * dt;
    }

    /// Mechanical energy held by the loaded degree of freedom: kinetic + load potential.
    pub fn load_energy(&self) -> f64 {
        match self.load {
            Some(l) => {
                0.5 * l.mass_kg * self.axial_velocity.powi(2)
                    - Vec3::from(l.force_n).dot(&self.displacement)
            }
            None => 0.0,
        }
    }

    /// Rotation of the body at time t (identity without precession).
    pub fn rotation(&self, t: f64) -> Rotation3<f64> {
        self.precession
            .map(|p| p.rotation(t))
            .unwrap_or_else(Rotation3::identity)
    }

    /// The same body, orbiting (see [`Orbit`]).
    pub fn with_orbit(mut self, orbit: Option<Orbit>) -> Self {
        self.orbit = orbit;
        self
    }

    /// Map a reference point of the body to its place at time t.
    pub fn place(&self, x0: &Vec3, t: f64) -> Vec3 {
        if let Some(o) = self.orbit {
            let x = x0 + self.displacement;
            return x + o.offset_and_rate(x.z, 0.0, t).0;
        }
        match self.precession {
            Some(p) => {
                let pivot = Vec3::from(p.pivot_m);
                pivot + self.displacement + p.rotation(t) * (x0 - pivot)
            }
            None => x0 + self.displacement,
        }
    }

    /// Velocity of the material point of the body currently at `x`.
    pub fn point_velocity(&self, x: &Vec3, t: f64) -> Vec3 {
        self.motion_at(t).point_velocity(x)
    }

    /// The motion at time t, for the velocities of many points.
    pub fn motion_at(&self, t: f64) -> MotionAt {
        let velocity = self.current_velocity();
        let turn = match (self.orbit, self.precession) {
            (Some(o), _) => Turn::Orbit(o.at(t)),
            (None, Some(p)) => Turn::Precession(
                p.angular_velocity(t),
                Vec3::from(p.pivot_m) + self.displacement,
            ),
            (None, None) => Turn::None,
        };
        MotionAt { velocity, turn }
    }

    pub fn validate(&self, field: &str) -> crate::error::Result<()> {
        use crate::error::DemError;
        if let Some(l) = self.load {
            let f = Vec3::from(l.force_n);
            if !(f.norm() > 0.0 && f.iter().all(|v| v.is_finite())) {
                return Err(DemError::invalid(
                    format!("{field}.load.force_n"),
                    "must be a finite, non-zero vector",
                ));
            }
            if !(l.mass_kg.is_finite() && l.mass_kg > 0.0) {
                return Err(DemError::invalid(
                    format!("{field}.load.mass_kg"),
                    format!("must be > 0, got {}", l.mass_kg),
                ));
            }
        }
        if self.orbit.is_some() && self.precession.is_some() {
            return Err(DemError::invalid(
                format!("{field}.orbit"),
                "a body either precesses or orbits, not both",
            ));
        }
        if let Some(p) = self.orbit {
            if !(p.tilt_rad.abs() < std::f64::consts::FRAC_PI_2 && p.rate_rad_s.is_finite()) {
                return Err(DemError::invalid(
                    format!("{field}.orbit.tilt_rad"),
                    "must be in (-pi/2, pi/2)",
                ));
            }
        }
        if let Some(p) = self.precession {
            if !(p.tilt_rad.abs() < std::f64::consts::FRAC_PI_2 && p.rate_rad_s.is_finite()) {
                return Err(DemError::invalid(
                    format!("{field}.precession.tilt_rad"),
                    "must be in (-pi/2, pi/2)",
                ));
            }
        }
        Ok(())
    }
}

/// A rigid group of glued spheres moving as one body (rough walls).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigidGroup {
    pub body: Body,
    /// Current indices of the members (recomputed after every re-sort).
    pub members: Vec<u32>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precession_axis_traces_cone_and_velocity_is_derivative() {
        let p = Precession {
            tilt_rad: 0.02,
            rate_rad_s: std::f64::consts::PI,
            phase_rad: 0.3,
            pivot_m: [0.0, 0.0, 0.0],
        };
        let b = Body::new("mould", Vec3::zeros(), None, Some(p));
        let x0 = Vec3::new(0.07, 0.01, 0.05);
        let t = 0.37;
        let a = b.rotation(t) * Vec3::z();
        assert!((a.z - 0.02f64.cos()).abs() < 1e-14);
        // Numerical derivative of the point's place against the analytic point velocity.
        let h = 1e-6;
        let num = (b.place(&x0, t + h) - b.place(&x0, t - h)) / (2.0 * h);
        let ana = b.point_velocity(&b.place(&x0, t), t);
        assert!(
            (num - ana).norm() < 1e-9 * (1.0 + ana.norm()),
            "{num} vs {ana}"
        );
    }

    /// An orbiting plate stays on the precessing mould's axis at its height, and its point
    /// velocity is the derivative of its place.
    #[test]
    fn orbit_follows_the_precessing_axis() {
        let p = Precession {
            tilt_rad: 0.0218,
            rate_rad_s: std::f64::consts::PI,
            phase_rad: 0.4,
            pivot_m: [0.0, 0.0, 0.01],
        };
        let o = Orbit {
            tilt_rad: p.tilt_rad,
            rate_rad_s: p.rate_rad_s,
            phase_rad: p.phase_rad,
            pivot_m: p.pivot_m,
        };
        let mould = Body::new("mould", Vec3::zeros(), None, Some(p));
        let plate = Body::new("plate", Vec3::zeros(), None, None).with_orbit(Some(o));
        let c0 = Vec3::new(0.0, 0.0, 0.12);
        for t in [0.0, 0.3, 1.7] {
            let c = plate.place(&c0, t);
            assert!((c.z - c0.z).abs() < 1e-15, "stays at its height");
            // The mould's axis through the pivot, at the plate's height.
            let axis = mould.rotation(t) * Vec3::z();
            let on_axis = Vec3::from(p.pivot_m) + axis * ((c.z - p.pivot_m[2]) / axis.z);
            assert!((c - on_axis).norm() < 1e-14, "{c} vs {on_axis}");
            let h = 1e-6;
            let num = (plate.place(&c0, t + h) - plate.place(&c0, t - h)) / (2.0 * h);
            let ana = plate.point_velocity(&c, t);
            assert!((num - ana).norm() < 1e-9, "{num} vs {ana}");
        }
    }

    #[test]
    fn loaded_body_accelerates_along_its_axis_only() {
        let load = Load {
            force_n: [0.0, 0.0, -2.0],
            mass_kg: 1.0,
        };
        let mut b = Body::new("top", Vec3::new(0.5, 0.0, 9.0), Some(load), None);
        b.half_kick(1.0);
        b.half_kick(1.0);
        assert!((b.current_velocity() - Vec3::new(0.5, 0.0, -2.0)).norm() < 1e-15);
    }
}
