//! Walls: infinite planes, finite discs (end plates) and cylinders (inside surface), each
//! attached to a driven [`Body`]. Particle-wall contacts use the Hertz-Mindlin law with
//! R* = R, m* = m, and the wall's local surface velocity (translation + Omega x r), so
//! friction (and later lubrication) sees a moving or gyrating wall correctly.
use crate::geometry::bodies::Body;
use crate::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// Particles live on the side `normal` points to.
    Plane { point: Vec3, normal: Vec3 },
    /// A plane restricted to |x - center| <= radius in the plane; one-sided like a plane.
    /// Its rim is not a contact surface (plates sit inside a mould).
    Disc {
        center: Vec3,
        normal: Vec3,
        radius: f64,
    },
    /// Inside surface of a cylinder; `length` (centred on `center`) bounds it, None = infinite.
    Cylinder {
        center: Vec3,
        axis: Vec3,
        radius: f64,
        length: Option<f64>,
    },
}

/// A contact found by [`Wall::touch`].
#[derive(Debug, Clone, Copy)]
pub struct WallTouch {
    /// Unit normal from the particle's centre towards the wall.
    pub n: Vec3,
    pub overlap: f64,
    pub point: Vec3,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub shape: Shape,
    pub material: u16,
    pub body: Body,
    /// Tangential history per particle (current index order).
    pub hist: Vec<Vec3>,
}

/// Geometry of a wall at one instant, in world coordinates.
#[derive(Debug, Clone, Copy)]
pub struct Placed {
    kind: u8,
    point: Vec3,
    dir: Vec3,
    radius: f64,
    half_length: f64,
}

impl Wall {
    pub fn new(shape: Shape, material: u16, body: Body) -> Self {
        Wall {
            shape,
            material,
            body,
            hist: Vec::new(),
        }
    }

    /// Place the wall at time t (translation and precession of its body).
    pub fn placed(&self, t: f64) -> Placed {
        let rot = self.body.rotation(t);
        match &self.shape {
            Shape::Plane { point, normal } => Placed {
                kind: 0,
                point: self.body.place(point, t),
                dir: rot * normal.normalize(),
                radius: f64::INFINITY,
                half_length: 0.0,
            },
            Shape::Disc {
                center,
                normal,
                radius,
            } => Placed {
                kind: 1,
                point: self.body.place(center, t),
                dir: rot * normal.normalize(),
                radius: *radius,
                half_length: 0.0,
            },
            Shape::Cylinder {
                center,
                axis,
                radius,
                length,
            } => Placed {
                kind: 2,
                point: self.body.place(center, t),
                dir: rot * axis.normalize(),
                radius: *radius,
                half_length: length.map(|l| 0.5 * l).unwrap_or(f64::INFINITY),
            },
        }
    }

    pub fn validate(&self, field: &str) -> crate::error::Result<()> {
        use crate::error::DemError;
        let unit = |v: &Vec3, f: &str| {
            if v.norm() > 0.0 && v.iter().all(|c| c.is_finite()) {
                Ok(())
            } else {
                Err(DemError::invalid(
                    format!("{field}.{f}"),
                    "must be a finite, non-zero vector",
                ))
            }
        };
        let pos = |v: f64, f: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DemError::invalid(
                    format!("{field}.{f}"),
                    format!("must be > 0, got {v}"),
                ))
            }
        };
        match &self.shape {
            Shape::Plane { normal, .. } => unit(normal, "normal")?,
            Shape::Disc { normal, radius, .. } => {
                unit(normal, "normal")?;
                pos(*radius, "radius_m")?;
            }
            Shape::Cylinder {
                axis,
                radius,
                length,
                ..
            } => {
                unit(axis, "axis")?;
                pos(*radius, "radius_m")?;
                if let Some(l) = length {
                    pos(*l, "length_m")?;
                }
            }
        }
        self.body.validate(field)
    }
}

impl Placed {
    /// Contact of a sphere (centre x, radius r) with this wall, if any.
    #[inline(always)]
    pub fn touch(&self, x: &Vec3, r: f64) -> Option<WallTouch> {
        self.near(x, r, 0.0)
    }

    /// The sphere's nearest point on this wall if its surface gap is below `reach`
    /// (`overlap` = -gap, negative when apart).
    #[inline(always)]
    pub fn near(&self, x: &Vec3, r: f64, reach: f64) -> Option<WallTouch> {
        match self.kind {
            0 => self.near_kind::<0>(x, r, reach),
            1 => self.near_kind::<1>(x, r, reach),
            _ => self.near_kind::<2>(x, r, reach),
        }
    }

    /// Every sphere k near the wall, as (k, `near(x[k], r[k], reach)`), in order, into `out`
    /// (cleared first). The test is compiled once per shape: most spheres are far from any
    /// wall, and matching the shape and handling each sphere in one loop over spheres and
    /// walls cost ~8 % of the reference bed's step.
    pub fn collect_near(&self, x: &[Vec3], r: &[f64], reach: f64, out: &mut Vec<(u32, WallTouch)>) {
        out.clear();
        match self.kind {
            0 => self.collect_near_kind::<0>(x, r, reach, out),
            1 => self.collect_near_kind::<1>(x, r, reach, out),
            _ => self.collect_near_kind::<2>(x, r, reach, out),
        }
    }

    fn collect_near_kind<const KIND: u8>(
        &self,
        x: &[Vec3],
        r: &[f64],
        reach: f64,
        out: &mut Vec<(u32, WallTouch)>,
    ) {
        for (k, (x, &r)) in x.iter().zip(r).enumerate() {
            if let Some(t) = self.near_kind::<KIND>(x, r, reach) {
                out.push((k as u32, t));
            }
        }
    }

    #[inline(always)]
    fn near_kind<const KIND: u8>(&self, x: &Vec3, r: f64, reach: f64) -> Option<WallTouch> {
        match KIND {
            0 | 1 => {
                let rel = x - self.point;
                let dist = rel.dot(&self.dir);
                if dist >= r + reach || dist <= -r {
                    return None;
                }
                if KIND == 1 {
                    let radial = rel - dist * self.dir;
                    if radial.norm_squared() > self.radius * self.radius {
                        return None;
                    }
                }
                Some(WallTouch {
                    n: -self.dir,
                    overlap: r - dist,
                    point: x - dist * self.dir,
                })
            }
            _ => {
                let rel = x - self.point;
                let ax = rel.dot(&self.dir);
                if ax.abs() > self.half_length {
                    return None;
                }
                let radial = rel - ax * self.dir;
                let s = radial.norm();
                let gap = self.radius - s;
                if gap >= r + reach || s == 0.0 {
                    return None;
                }
                let n = radial / s;
                Some(WallTouch {
                    n,
                    overlap: r - gap,
                    point: self.point + ax * self.dir + self.radius * n,
                })
            }
        }
    }
}

/// A wall's surface at one instant as polygons, for drawing (VTK snapshots).
#[derive(Debug, Clone, Default)]
pub struct SurfaceMesh {
    pub points: Vec<Vec3>,
    /// Each polygon as indices into `points`.
    pub polygons: Vec<Vec<usize>>,
}

impl Placed {
    /// The surface drawn with `segments` sides around the axis: a plane as a disc of radius
    /// `extent` about its point (planes are unbounded), a disc as itself, a cylinder as a
    /// band of quads over its length (or 2 `extent` if infinite).
    pub fn surface_mesh(&self, extent: f64, segments: usize) -> SurfaceMesh {
        let a = self.dir;
        let helper = if a.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let u = a.cross(&helper).normalize();
        let v = a.cross(&u);
        let ring = |c: Vec3, r: f64| -> Vec<Vec3> {
            (0..segments)
                .map(|k| {
                    let t = 2.0 * std::f64::consts::PI * k as f64 / segments as f64;
                    c + r * (t.cos() * u + t.sin() * v)
                })
                .collect()
        };
        match self.kind {
            0 | 1 => {
                let r = if self.kind == 0 { extent } else { self.radius };
                SurfaceMesh {
                    points: ring(self.point, r),
                    polygons: vec![(0..segments).collect()],
                }
            }
            _ => {
                let h = if self.half_length.is_finite() {
                    self.half_length
                } else {
                    extent
                };
                let mut points = ring(self.point - h * a, self.radius);
                points.extend(ring(self.point + h * a, self.radius));
                let polygons = (0..segments)
                    .map(|k| {
                        let k1 = (k + 1) % segments;
                        vec![k, k1, segments + k1, segments + k]
                    })
                    .collect();
                SurfaceMesh { points, polygons }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_inside_contact_geometry() {
        let w = Wall::new(
            Shape::Cylinder {
                center: Vec3::zeros(),
                axis: Vec3::z(),
                radius: 0.075,
                length: Some(0.2),
            },
            0,
            Body::new("mould", Vec3::zeros(), None, None),
        );
        let pl = w.placed(0.0);
        let t = pl.touch(&Vec3::new(0.073, 0.0, 0.05), 0.003).unwrap();
        assert!((t.overlap - 0.001).abs() < 1e-15);
        assert!((t.n - Vec3::x()).norm() < 1e-15);
        assert!((t.point - Vec3::new(0.075, 0.0, 0.05)).norm() < 1e-15);
        assert!(pl.touch(&Vec3::new(0.0, 0.07, 0.0), 0.003).is_none());
        assert!(pl.touch(&Vec3::new(0.074, 0.0, 0.2), 0.003).is_none());
    }

    #[test]
    fn disc_is_bounded() {
        let w = Wall::new(
            Shape::Disc {
                center: Vec3::zeros(),
                normal: Vec3::z(),
                radius: 0.01,
            },
            0,
            Body::new("plate", Vec3::zeros(), None, None),
        );
        let pl = w.placed(0.0);
        assert!(pl.touch(&Vec3::new(0.005, 0.0, 0.0005), 0.001).is_some());
        assert!(pl.touch(&Vec3::new(0.02, 0.0, 0.0005), 0.001).is_none());
    }

    /// Every drawn point lies on the surface: plane points in the plane within `extent`,
    /// cylinder points at the radius and within the half length.
    #[test]
    fn surface_mesh_lies_on_the_surface() {
        let axis = Vec3::new(0.02, 0.0, 1.0).normalize();
        let cyl = Wall::new(
            Shape::Cylinder {
                center: Vec3::new(0.0, 0.0, 0.1),
                axis,
                radius: 0.075,
                length: Some(0.2),
            },
            0,
            Body::new("mould", Vec3::zeros(), None, None),
        );
        let m = cyl.placed(0.0).surface_mesh(1.0, 24);
        assert_eq!((m.points.len(), m.polygons.len()), (48, 24));
        for x in &m.points {
            let rel = x - Vec3::new(0.0, 0.0, 0.1);
            let ax = rel.dot(&axis);
            assert!(((rel - ax * axis).norm() - 0.075).abs() < 1e-12);
            assert!((ax.abs() - 0.1).abs() < 1e-12);
        }
        let plane = Wall::new(
            Shape::Plane {
                point: Vec3::new(0.0, 0.0, 0.05),
                normal: -Vec3::z(),
            },
            0,
            Body::new("plate", Vec3::zeros(), None, None),
        );
        let m = plane.placed(0.0).surface_mesh(0.075, 16);
        assert_eq!(m.polygons, vec![(0..16).collect::<Vec<_>>()]);
        for x in &m.points {
            assert!((x.z - 0.05).abs() < 1e-15);
            assert!(((x.x * x.x + x.y * x.y).sqrt() - 0.075).abs() < 1e-12);
        }
    }
}
