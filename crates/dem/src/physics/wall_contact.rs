//! A sphere against a wall: the Hertz-Mindlin contact of the pair (sphere material, wall
//! material) where they overlap, plus the coating's lubrication in the sphere-plane limit
//! (R* = R, Eq. 5 with the other radius infinite) within the wall's reach. A wall is
//! locally a plane at its touch point (`geometry::walls::Placed::touch`), so one law serves
//! every wall shape.
use crate::physics::hertz_mindlin::{clear, hertz_mindlin, ContactState};
use crate::physics::lubrication::LubricationLaw;
use crate::physics::material::PairConstants;
use crate::Vec3;

/// Where a sphere meets a wall, seen from the sphere.
#[derive(Debug, Clone, Copy)]
pub struct WallTouch {
    /// Unit normal from the sphere's centre towards the wall.
    pub n: Vec3,
    /// Overlap (> 0 in contact; minus the gap when apart).
    pub overlap: f64,
    /// Velocity of the sphere's surface point minus the wall's there.
    pub v_rel: Vec3,
}

/// Force on the sphere and its tangential part (the torque's lever is r n), from the pair's
/// constants `pc`, the sphere's radius and mass, the contact's tangential `history`
/// (advanced in place, zeroed when apart) and the coating's law if any.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn sphere_wall_force(
    pc: &PairConstants,
    lubrication: Option<&LubricationLaw>,
    touch: &WallTouch,
    radius: f64,
    mass: f64,
    history: &mut Vec3,
    dt: f64,
) -> (Vec3, Vec3) {
    let (mut f, mut ft) = (Vec3::zeros(), Vec3::zeros());
    if touch.overlap > 0.0 {
        let (kn, sqrt_mk) = pc.stiffness(radius, mass);
        let cs = ContactState {
            n: touch.n,
            overlap: touch.overlap,
            v_rel: touch.v_rel,
            kn,
            sqrt_mk,
        };
        let c = hertz_mindlin(&pc.law(), &cs, *history, dt);
        *history = c.history;
        f = c.force;
        ft = c.tangential;
    } else {
        clear(history);
    }
    if let Some(law) = lubrication {
        // Sphere-plane limit: R* = R.
        let lc = law.log_coefficient(radius, f64::INFINITY);
        let lf = law.force(&touch.n, -touch.overlap, &touch.v_rel, radius, lc);
        f += lf.force;
        ft += lf.tangential;
    }
    (f, ft)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::material::{DampingModel, Material};

    fn granite_pair() -> PairConstants {
        let m = Material::granite();
        PairConstants::new(&m, &m, DampingModel::default())
    }

    /// Hertz: a sphere on a rigid-plane of the same material pressed by delta feels
    /// F = (4/3) E* sqrt(R) delta^1.5 along the normal, with 1/E* = 2 (1 - nu^2) / E for two
    /// bodies of one material (the plane's radius infinite): the analytic static force.
    #[test]
    fn static_overlap_gives_the_hertz_force_of_sphere_on_plane() {
        let m = Material::granite();
        let pc = granite_pair();
        let (r, delta): (f64, f64) = (1e-3, 1e-6);
        let touch = WallTouch {
            n: Vec3::new(0.0, 0.0, -1.0),
            overlap: delta,
            v_rel: Vec3::zeros(),
        };
        let mut h = Vec3::zeros();
        let mass = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * m.density_kg_m3;
        let (f, ft) = sphere_wall_force(&pc, None, &touch, r, mass, &mut h, 1e-8);
        let e_star = m.youngs_modulus_pa / (2.0 * (1.0 - m.poisson_ratio.powi(2)));
        let expected = 4.0 / 3.0 * e_star * r.sqrt() * delta.powf(1.5);
        // Pushed away from the wall (+z), to rounding.
        assert!(
            (f.z - expected).abs() < 1e-9 * expected,
            "{} vs {expected}",
            f.z
        );
        assert!(f.x == 0.0 && f.y == 0.0 && ft.norm() == 0.0);
    }

    #[test]
    fn apart_and_dry_there_is_no_force_and_the_history_is_cleared() {
        let pc = granite_pair();
        let touch = WallTouch {
            n: Vec3::new(0.0, 0.0, -1.0),
            overlap: -1e-5,
            v_rel: Vec3::new(0.1, 0.0, 0.0),
        };
        let mut h = Vec3::new(1e-7, 0.0, 0.0);
        let (f, ft) = sphere_wall_force(&pc, None, &touch, 1e-3, 1e-5, &mut h, 1e-8);
        assert_eq!((f, ft, h), (Vec3::zeros(), Vec3::zeros(), Vec3::zeros()));
    }
}
