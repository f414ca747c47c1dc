//! `Scene::build`: a parsed scene checked field by field and assembled into an initialized
//! simulation, one method per part of the file.
use super::{default_impact_speed, BuiltInfo, Scene, WallType};
use crate::engine::simulation::Simulation;
use crate::engine::timestep::{
    limits, lubrication_step, shear_rate_ceiling_for_step, TimeStepLimits,
};
use crate::error::{DemError, Result};
use crate::geometry::bodies::{Body, RigidGroup};
use crate::geometry::domain::Domain;
use crate::geometry::particles::{Particles, Sphere, FREE};
use crate::geometry::walls::{Shape, Wall};
use crate::physics::lubrication::ShearRateCeiling;
use crate::setup::packing::random_packing_in;
use crate::Vec3;

impl Scene {
    /// Validate everything and assemble an initialized simulation, in the order a reader
    /// checks a file: the settings, the spheres and groups, the coating, the walls, and
    /// last the time step (which needs all of them).
    pub fn build(&self) -> Result<(Simulation, BuiltInfo)> {
        let domain = self.checked_settings()?;
        let (p, groups) = self.spheres(&domain)?;
        let c = &self.contact;
        if p.is_empty() {
            return Err(DemError::invalid(
                "particle",
                "the scene has no particles ([[particle]] or [[packing]])",
            ));
        }
        if p.len() > (1usize << 31) {
            return Err(DemError::invalid("particle", "at most 2^31 particles"));
        }
        let lubrication = self.lubrication(p.mean_diameter())?;
        let reach = 2.0 * p.max_radius()
            + c.skin_m
            + lubrication.as_ref().map(|l| l.0.h_max_m).unwrap_or(0.0);
        for a in 0..3 {
            if domain.periodic[a] && domain.hi[a] - domain.lo[a] <= 2.0 * reach {
                return Err(DemError::invalid(
                    "domain.hi_m",
                    format!(
                        "periodic axis {a} is {:.4e} m long; it must exceed 2 (2 r_max + skin + h_max) = {:.4e} m",
                        domain.hi[a] - domain.lo[a],
                        2.0 * reach
                    ),
                ));
            }
        }

        let walls = self.walls()?;
        let gravity = Vec3::from(self.domain.gravity_m_s2);
        let mut sim = Simulation::new(
            p,
            domain,
            self.material.clone(),
            c.damping,
            walls,
            groups,
            gravity,
            1.0,
            c.skin_m,
            c.max_speed_m_s,
        );
        sim.max_overlap_fraction = c.max_overlap_fraction;
        let inputs_sha256 = match lubrication {
            Some((law, inputs)) => {
                sim.set_lubrication(law);
                sim.set_lubrication_every_steps(self.lubrication_every_steps()?);
                inputs
            }
            None => Vec::new(),
        };
        let (dt, lim) = self.set_time_step(&mut sim)?;
        let steps = (self.time.duration_s / dt).round().max(1.0) as u64;
        Ok((
            sim,
            BuiltInfo {
                limits: lim,
                dt_s: dt,
                steps,
                inputs_sha256,
            },
        ))
    }

    /// The settings every scene has (materials, time, output, domain, contact), checked;
    /// the domain they define.
    fn checked_settings(&self) -> Result<Domain> {
        if self.material.is_empty() {
            return Err(DemError::invalid(
                "material",
                "at least one [[material]] is needed",
            ));
        }
        for (k, m) in self.material.iter().enumerate() {
            m.validate(&format!("material[{k}]"))?;
        }
        let t = &self.time;
        if !(t.duration_s.is_finite() && t.duration_s > 0.0) {
            return Err(DemError::invalid(
                "time.duration_s",
                format!("must be > 0, got {}", t.duration_s),
            ));
        }
        if !(t.dt_safety > 0.0 && t.dt_safety <= 1.0) {
            return Err(DemError::invalid(
                "time.dt_safety",
                format!("must be in (0, 1], got {}", t.dt_safety),
            ));
        }
        if self.output.interval_steps == 0 {
            return Err(DemError::invalid("output.interval_steps", "must be >= 1"));
        }
        if self.output.checkpoint_interval_steps == 0 {
            return Err(DemError::invalid(
                "output.checkpoint_interval_steps",
                "must be >= 1",
            ));
        }
        let d = &self.domain;
        finite3(&d.lo_m, "domain.lo_m")?;
        finite3(&d.hi_m, "domain.hi_m")?;
        finite3(&d.gravity_m_s2, "domain.gravity_m_s2")?;
        for a in 0..3 {
            if d.hi_m[a] <= d.lo_m[a] {
                return Err(DemError::invalid(
                    "domain.hi_m",
                    format!("must exceed domain.lo_m on axis {a}"),
                ));
            }
        }
        let domain = Domain {
            lo: Vec3::from(d.lo_m),
            hi: Vec3::from(d.hi_m),
            periodic: d.periodic,
        };
        let c = &self.contact;
        if !(c.skin_m.is_finite() && c.skin_m > 0.0) {
            return Err(DemError::invalid(
                "contact.skin_m",
                format!("must be > 0, got {}", c.skin_m),
            ));
        }
        if !(c.max_initial_overlap_fraction >= 0.0 && c.max_initial_overlap_fraction < 0.5) {
            return Err(DemError::invalid(
                "contact.max_initial_overlap_fraction",
                "must be in [0, 0.5)",
            ));
        }
        if c.max_speed_m_s.is_nan() || c.max_speed_m_s <= 0.0 {
            return Err(DemError::invalid("contact.max_speed_m_s", "must be > 0"));
        }
        let (lo, hi) = (c.max_initial_overlap_fraction, c.max_overlap_fraction);
        if !(hi > 0.0 && hi <= 1.0 && hi >= lo) {
            return Err(DemError::invalid(
                "contact.max_overlap_fraction",
                format!("must be in [contact.max_initial_overlap_fraction = {lo}, 1], got {hi}"),
            ));
        }
        Ok(domain)
    }

    /// The rigid groups, then the spheres: the listed `[[particle]]`s and the `[[packing]]`s
    /// (random, reproducible from the scene's seed and the packing's index).
    fn spheres(&self, domain: &Domain) -> Result<(Particles, Vec<RigidGroup>)> {
        let c = &self.contact;
        let mut groups = Vec::new();
        for (k, g) in self.group.iter().enumerate() {
            finite3(&g.velocity_m_s, &format!("group[{k}].velocity_m_s"))?;
            let body = Body::new(g.name.clone(), Vec3::from(g.velocity_m_s), g.load, None);
            body.validate(&format!("group[{k}]"))?;
            groups.push(RigidGroup {
                body,
                members: Vec::new(),
            });
        }
        let mut p = Particles::default();
        for (k, ps) in self.particle.iter().enumerate() {
            let field = format!("particle[{k}]");
            finite3(&ps.pos_m, &format!("{field}.pos_m"))?;
            finite3(&ps.vel_m_s, &format!("{field}.vel_m_s"))?;
            below_speed_guard(&ps.vel_m_s, c.max_speed_m_s, &format!("{field}.vel_m_s"))?;
            finite3(&ps.omega_rad_s, &format!("{field}.omega_rad_s"))?;
            let material = self.material_index(&ps.material, &format!("{field}.material"))?;
            let mut group = self.group_index(&ps.group, &format!("{field}.group"))?;
            if ps.fixed {
                if group != FREE {
                    return Err(DemError::invalid(
                        format!("{field}.fixed"),
                        "a fixed particle cannot also be in a group",
                    ));
                }
                groups.push(RigidGroup {
                    body: Body::new(
                        format!("fixed particle {}", p.len()),
                        Vec3::from(ps.vel_m_s),
                        None,
                        None,
                    ),
                    members: Vec::new(),
                });
                group = groups.len() as u32;
            }
            let s = Sphere {
                pos: Vec3::from(ps.pos_m),
                vel: Vec3::from(ps.vel_m_s),
                omega: if ps.fixed {
                    Vec3::zeros()
                } else {
                    Vec3::from(ps.omega_rad_s)
                },
                radius: ps.radius_m,
                material,
                group,
            };
            self.add_sphere(&mut p, s, &field)?;
        }
        for (k, pk) in self.packing.iter().enumerate() {
            let field = format!("packing[{k}]");
            finite3(&pk.box_lo_m, &format!("{field}.box_lo_m"))?;
            finite3(&pk.box_hi_m, &format!("{field}.box_hi_m"))?;
            finite3(&pk.velocity_m_s, &format!("{field}.velocity_m_s"))?;
            below_speed_guard(
                &pk.velocity_m_s,
                c.max_speed_m_s,
                &format!("{field}.velocity_m_s"),
            )?;
            pk.diameter.validate(&format!("{field}.diameter"))?;
            let material = self.material_index(&pk.material, &format!("{field}.material"))?;
            let group = self.group_index(&pk.group, &format!("{field}.group"))?;
            let (mut lo, mut hi) = (Vec3::from(pk.box_lo_m), Vec3::from(pk.box_hi_m));
            for a in 0..3 {
                if domain.periodic[a] {
                    lo[a] = domain.lo[a];
                    hi[a] = domain.hi[a];
                } else if hi[a] <= lo[a] {
                    return Err(DemError::invalid(
                        format!("{field}.box_hi_m"),
                        format!("must exceed box_lo_m on axis {a}"),
                    ));
                }
            }
            let seed = self
                .seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(k as u64);
            if let Some(c) = &pk.within_cylinder {
                let a = Vec3::from(c.axis);
                if !(c.radius_m > 0.0 && c.radius_m.is_finite() && a.norm() > 0.0) {
                    return Err(DemError::invalid(
                        format!("{field}.within_cylinder"),
                        "needs radius_m > 0 and a non-zero axis".to_string(),
                    ));
                }
            }
            let spheres = random_packing_in(
                pk.count,
                &pk.diameter,
                (lo, hi),
                pk.within_cylinder.as_ref(),
                domain,
                seed,
                pk.max_attempts,
                &field,
            )?;
            for (x, r) in spheres {
                let s = Sphere {
                    pos: x,
                    vel: Vec3::from(pk.velocity_m_s),
                    omega: Vec3::zeros(),
                    radius: r,
                    material,
                    group,
                };
                self.add_sphere(&mut p, s, &field)?;
            }
        }
        Ok((p, groups))
    }

    /// Append a sphere after checking its radius and that its state is finite.
    fn add_sphere(&self, p: &mut Particles, s: Sphere, field: &str) -> Result<()> {
        if !(s.radius.is_finite() && s.radius > 0.0) {
            return Err(DemError::invalid(
                format!("{field}.radius_m"),
                format!("must be > 0, got {}", s.radius),
            ));
        }
        if !s
            .pos
            .iter()
            .chain(s.vel.iter())
            .chain(s.omega.iter())
            .all(|v| v.is_finite())
        {
            return Err(DemError::invalid(
                field.to_string(),
                "position, velocity and omega must be finite",
            ));
        }
        p.push(s, self.material[s.material as usize].density_kg_m3);
        Ok(())
    }

    /// The `[[wall]]`s, each with exactly the keys its shape uses.
    fn walls(&self) -> Result<Vec<Wall>> {
        let mut walls = Vec::new();
        for (k, w) in self.wall.iter().enumerate() {
            let field = format!("wall[{k}]");
            let need3 = |v: Option<[f64; 3]>, f: &str| {
                v.map(Vec3::from).ok_or_else(|| {
                    DemError::invalid(
                        format!("{field}.{f}"),
                        format!("required for a {:?} wall", w.kind),
                    )
                })
            };
            let need = |v: Option<f64>, f: &str| {
                v.ok_or_else(|| {
                    DemError::invalid(
                        format!("{field}.{f}"),
                        format!("required for a {:?} wall", w.kind),
                    )
                })
            };
            let refuse = |present: bool, f: &str| {
                if present {
                    Err(DemError::invalid(
                        format!("{field}.{f}"),
                        format!("not used by a {:?} wall", w.kind),
                    ))
                } else {
                    Ok(())
                }
            };
            let shape = match w.kind {
                WallType::Plane => {
                    refuse(w.center_m.is_some(), "center_m")?;
                    refuse(w.axis.is_some(), "axis")?;
                    refuse(w.radius_m.is_some(), "radius_m")?;
                    refuse(w.length_m.is_some(), "length_m")?;
                    Shape::Plane {
                        point: need3(w.point_m, "point_m")?,
                        normal: need3(w.normal, "normal")?,
                    }
                }
                WallType::Disc => {
                    refuse(w.point_m.is_some(), "point_m")?;
                    refuse(w.axis.is_some(), "axis")?;
                    refuse(w.length_m.is_some(), "length_m")?;
                    Shape::Disc {
                        center: need3(w.center_m, "center_m")?,
                        normal: need3(w.normal, "normal")?,
                        radius: need(w.radius_m, "radius_m")?,
                    }
                }
                WallType::Cylinder => {
                    refuse(w.point_m.is_some(), "point_m")?;
                    refuse(w.normal.is_some(), "normal")?;
                    Shape::Cylinder {
                        center: need3(w.center_m, "center_m")?,
                        axis: need3(w.axis, "axis")?,
                        radius: need(w.radius_m, "radius_m")?,
                        length: w.length_m,
                    }
                }
            };
            finite3(&w.velocity_m_s, &format!("{field}.velocity_m_s"))?;
            let material = self.material_index(&w.material, &format!("{field}.material"))?;
            let name = w.name.clone().unwrap_or_else(|| format!("wall{k}"));
            let wall = Wall::new(
                shape,
                material,
                Body::new(name, Vec3::from(w.velocity_m_s), w.load, w.precession)
                    .with_orbit(w.orbit),
            );
            wall.validate(&field)?;
            walls.push(wall);
        }
        Ok(walls)
    }

    /// Initialize `sim` and set its time step: the contact limits at the impact speed, the
    /// shear-rate ceiling where the scene asks for the contact step's, the lubrication
    /// limit; refused above the limits or where the collision it is sized for would pass
    /// the overlap guard, and where the start state overlaps too much.
    fn set_time_step(&self, sim: &mut Simulation) -> Result<(f64, TimeStepLimits)> {
        let (t, c) = (&self.time, &self.contact);
        let v_impact = match t.max_impact_speed_m_s {
            Some(v) if v.is_finite() && v > 0.0 => v,
            Some(v) => {
                return Err(DemError::invalid(
                    "time.max_impact_speed_m_s",
                    format!("must be > 0, got {v}"),
                ))
            }
            None => default_impact_speed(sim),
        };
        // The neighbour list (needed by the lubrication limit) exists after initialize;
        // the initial forces do not depend on dt.
        sim.initialize();
        let mut lim = limits(&sim.particles, &sim.materials, &sim.pair_table, v_impact);
        // The safety factor resolves contacts.
        let contact_step = t.dt_safety * lim.rayleigh_s.min(lim.hertz_s);
        if matches!(
            self.fluid.as_ref().and_then(|f| f.max_shear_rate_1_s),
            Some(ShearRateCeiling::Rule(_))
        ) {
            // The ceiling that keeps the lubrication limit at the step the contacts set.
            let target = t.dt_s.unwrap_or(contact_step);
            let ceiling = shear_rate_ceiling_for_step(sim, v_impact, target);
            if let Some(law) = sim.lubrication.as_mut() {
                law.max_shear_rate_1_s = ceiling;
            }
            // The t = 0 forces again, under the ceiled law.
            sim.initialize();
        }
        lim.lubrication_s = lubrication_step(sim, v_impact);
        lim.shear_rate_ceiling_1_s = sim.lubrication.and_then(|l| l.max_shear_rate_1_s);
        let dt = match t.dt_s {
            Some(dt) => {
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(DemError::invalid(
                        "time.dt_s",
                        format!("must be > 0, got {dt}"),
                    ));
                }
                dt
            }
            // The lubrication bound is a hard stability limit and is used as it is.
            None => contact_step.min(lim.lubrication_s),
        };
        // Either way (dt_safety above 0.5 where the Hertz limit binds), not above the limit.
        if dt > lim.limit_s() {
            return Err(DemError::TimeStep {
                dt_s: dt,
                impact_speed_m_s: v_impact,
                limit_s: lim.limit_s(),
                rayleigh_s: lim.rayleigh_s,
                hertz_s: lim.hertz_s,
                lubrication_s: lim.lubrication_s,
            });
        }
        // Refused up front rather than stopped by the overlap guard mid-run: the collision
        // the time step is sized for would already pass the guard's bound.
        if let Some((ov, d)) = lim.collision_overlap {
            if ov > c.max_overlap_fraction {
                return Err(DemError::CollisionOverlap {
                    diameter_m: d,
                    impact_speed_m_s: v_impact,
                    overlap_fraction: ov,
                    allowed: c.max_overlap_fraction,
                });
            }
        }
        sim.set_dt(dt);
        if let Some((a, b, ov)) = sim.max_pair_overlap() {
            if ov > c.max_initial_overlap_fraction {
                return Err(DemError::InitialOverlap {
                    a,
                    b,
                    overlap_fraction: ov,
                    allowed: c.max_initial_overlap_fraction,
                });
            }
        }
        Ok((dt, lim))
    }
}

/// Every component finite, or an error naming `field`.
fn finite3(v: &[f64; 3], field: &str) -> Result<()> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(DemError::invalid(field, "must be finite"))
    }
}

/// A sphere starting faster than the speed guard would stop the run at its first step.
fn below_speed_guard(v: &[f64; 3], max_speed_m_s: f64, field: &str) -> Result<()> {
    let s = Vec3::from(*v).norm();
    if s <= max_speed_m_s {
        Ok(())
    } else {
        Err(DemError::invalid(
            field,
            format!("speed {s:e} m/s is above contact.max_speed_m_s = {max_speed_m_s}"),
        ))
    }
}
