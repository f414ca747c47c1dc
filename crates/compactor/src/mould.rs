//! The gyratory mould as a `dem` scene (TOML text, written next to each binder's results so
//! the filling can be rerun with `dem run`): a steel cylinder tilted by the gyration angle
//! about a pivot at the bottom plate's centre, a bottom plate (plane, +z) that will carry
//! the pressure, a top plate (plane, -z) placed on the settled mix, both orbiting with the
//! mould's axis once the gyration starts, and the coarse spheres inserted loose above the
//! bottom plate inside the mould. The coating acts through the closure from the start: in
//! physical time during the filling, time-compressed by the gyration speed-up during the
//! gyrations ([`MouldPhase`]; `CoarseConfig::gyration_coating`).
use crate::config::{Binder, CeilingChoice, CeilingLever, CoarseConfig, Regime};
use crate::mix::MixSummary;
use anyhow::Result;
use std::path::Path;

/// Loose insertion fraction of the coarse spheres (random sequential addition).
const PHI_LOOSE: f64 = 0.2;

#[derive(Debug, Clone)]
pub struct MouldGeometry {
    pub radius_m: f64,
    /// Length of the mould cylinder from the bottom plate's centre up, along its axis.
    pub length_m: f64,
    /// How far the cylinder reaches below the bottom plate's centre, along its axis (and
    /// as far above `length_m`): R tan(angle) + the largest sieve. Tilted, the rim of a cylinder starting at the
    /// plate's centre rises R sin(angle) above the plate on the side the axis leans away
    /// from (1.6 mm for the 150 mm mould at 1.25 deg), and the engine's cylinder acts only
    /// on spheres whose centre is within its length: spheres smaller than that gap rolled
    /// out under the wall (model 6 fix; found in the first 150 mm run, where spheres of
    /// 1.2-1.6 mm radius ended the filling outside the mould). The moulds of the tests,
    /// the quick preset and the sensitivity study (R tan(angle) <= 0.55 mm, below their
    /// smallest radius, 1.18 mm) never had a sphere centre there.
    pub below_m: f64,
    /// The loose spheres are inserted inside the tilted mould's cylinder of this radius
    /// (a quarter of the largest sieve short of the wall), up to this height.
    pub insert_radius_m: f64,
    pub insert_height_m: f64,
    pub count: usize,
    pub coarse_mass_kg: f64,
}

/// The loose column fills the tilted cylinder (`[[packing]] within_cylinder`): its height
/// holds the coarse volume at [`PHI_LOOSE`] over the cross-section the sphere centres can
/// reach, plus one largest sieve. (Model 2 inserted into a vertical square box inscribed
/// in the circle, whose top had to clear the tilt: for the 150 mm mould no such box
/// existed; it lost half the cross-section and made the fall twice as high.)
pub fn geometry(cfg: &CoarseConfig, mix: &MixSummary) -> MouldGeometry {
    let rho = cfg.mix.aggregate_density_kg_m3;
    let coarse_mass = cfg.specimen_mass_kg * mix.coarse_mass_fraction;
    let count = mix.counts(coarse_mass, rho).iter().sum::<usize>().max(1);
    let r = 0.5 * cfg.mould_diameter_m;
    let dmax = cfg.mix.sieves_m[0];
    let insert_radius = r - 0.25 * dmax;
    let reach = insert_radius - 0.5 * dmax;
    let area = std::f64::consts::PI * reach * reach;
    let height = coarse_mass / rho / (PHI_LOOSE * area) + dmax;
    MouldGeometry {
        radius_m: r,
        length_m: 1.2 * height + 2.0 * dmax,
        below_m: r * cfg.gyration_angle_rad().tan() + dmax,
        insert_radius_m: insert_radius,
        insert_height_m: height,
        count,
        coarse_mass_kg: coarse_mass,
    }
}

/// Which coating the scene carries: the filling's (gravity, physical time) or the
/// gyrations' (sped up by `levers.gyration_speedup`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MouldPhase {
    Filling,
    Gyration,
}

/// The fastest expected impact: a free fall from the top of the loose column (at least
/// 0.1 m/s); the time-step limits are evaluated at it.
pub fn impact_speed(g: &MouldGeometry) -> f64 {
    (2.0 * 9.81 * g.insert_height_m).sqrt().max(0.1)
}

pub fn scene_text(
    cfg: &CoarseConfig,
    mix: &MixSummary,
    binder: &Binder,
    regime: &Regime,
    closure_path: &Path,
    phase: MouldPhase,
) -> Result<(String, MouldGeometry)> {
    let g = geometry(cfg, mix);
    let tilt = cfg.gyration_angle_rad();
    let dmax = cfg.mix.sieves_m[0];
    let classes = mix
        .classes
        .iter()
        .map(|c| format!("[{:e}, {:e}]", c.d_min_m, c.d_max_m))
        .collect::<Vec<_>>()
        .join(", ");
    let fractions = mix
        .classes
        .iter()
        .map(|c| format!("{:e}", c.number_fraction))
        .collect::<Vec<_>>()
        .join(", ");
    let e_ratio = regime.youngs_modulus_pa / cfg.youngs_modulus_pa;
    let m = g.radius_m + 2.0 * dmax;
    let top = g.length_m;
    let coating = match phase {
        MouldPhase::Filling => cfg.filling_coating(mix, binder.eta_fl_pa_s),
        MouldPhase::Gyration => cfg.gyration_coating(mix, binder.eta_fl_pa_s),
    };
    // The filling's text names nothing the filling does not depend on (the gyration's
    // speed-up, say): its hash keys the filling that runs of other speed-ups share.
    let what = match phase {
        MouldPhase::Filling => "the filling".to_string(),
        MouldPhase::Gyration => format!("the gyrations (x {})", cfg.levers.gyration_speedup),
    };
    let preamble = dem::io::scene::generated_preamble(
        &format!(
            "Gyratory mould for binder `{}` (generated by compactor from pipeline.toml [coarse]), \
             with the coating of {what}: eta_fl {eta_fl:e} Pa s at time compression {s:e}; \
             E / {red}.",
            binder.name,
            red = cfg.levers.stiffness_reduction,
            eta_fl = coating.eta_fl_pa_s,
            s = coating.time_compression,
        ),
        cfg.seed,
        cfg.dt_safety,
        impact_speed(&g),
    );
    let text = format!(
        r#"{preamble}
[domain]
lo_m = [{lo:e}, {lo:e}, {zlo:e}]
hi_m = [{hi:e}, {hi:e}, {zhi:e}]
gravity_m_s2 = [0.0, 0.0, -9.81]

[[material]]
name = "granite"
density_kg_m3 = {rho:e}
youngs_modulus_pa = {e:e}
poisson_ratio = 0.2
restitution = {rest}
friction = {mu}

[[material]]
name = "steel"
density_kg_m3 = 7850.0
youngs_modulus_pa = {es:e}
poisson_ratio = 0.3
restitution = {rest}
friction = {mu}

[fluid]
closure_file = "{closure}"
coating = {{ eta_fl_pa_s = {eta:e}, fine_diameter_m = {dfine:e}, density_kg_m3 = {rho:e}, solid_fraction = {phi:e}, time_compression = {tc:e} }}
eta_mapping = "{mapping}"
h_min_m = {hmin:e}
h_max_m = {hmax:e}
wall_h_max_m = {hwall:e}
{ceiling}

[[wall]]
name = "mould"
type = "cylinder"
center_m = [0.0, 0.0, {zc:e}]
axis = [0.0, 0.0, 1.0]
radius_m = {r:e}
length_m = {len:e}
material = "steel"
precession = {{ tilt_rad = {tilt:e}, rate_rad_s = 0.0, pivot_m = [0.0, 0.0, 0.0] }}

[[wall]]
name = "bottom_plate"
type = "plane"
point_m = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "steel"
orbit = {{ tilt_rad = {tilt:e}, rate_rad_s = 0.0, pivot_m = [0.0, 0.0, 0.0] }}

[[wall]]
name = "top_plate"
type = "plane"
point_m = [0.0, 0.0, {top:e}]
normal = [0.0, 0.0, -1.0]
material = "steel"
orbit = {{ tilt_rad = {tilt:e}, rate_rad_s = 0.0, pivot_m = [0.0, 0.0, 0.0] }}

[[packing]]
count = {count}
box_lo_m = [{bxlo:e}, {blo:e}, {bz0:e}]
box_hi_m = [{bxhi:e}, {bhi:e}, {bz1:e}]
within_cylinder = {{ point_m = [0.0, 0.0, 0.0], axis = [{ax:e}, 0.0, {az:e}], radius_m = {ri:e} }}
diameter = {{ distribution = "classes", diameters_m = [{classes}], number_fraction = [{fractions}] }}
material = "granite"
"#,
        lo = -m,
        hi = m,
        zlo = -2.0 * dmax,
        zhi = top + 2.0 * dmax + g.length_m * tilt.tan(),
        rho = cfg.mix.aggregate_density_kg_m3,
        e = regime.youngs_modulus_pa,
        es = cfg.mould_youngs_modulus_pa * e_ratio,
        rest = cfg.restitution,
        mu = cfg.friction,
        closure = closure_path.display(),
        eta = coating.eta_fl_pa_s,
        dfine = coating.fine_diameter_m,
        phi = coating.solid_fraction,
        tc = coating.time_compression,
        mapping = serde_plain(&cfg.eta_mapping),
        hmin = mix.h_min_m,
        hmax = mix.h_max_m,
        hwall = mix.wall_h_max_m,
        ceiling = match cfg.levers.lubrication_max_shear_rate_1_s {
            CeilingLever::Rule(CeilingChoice::ContactStep) => {
                "max_shear_rate_1_s = \"contact_step\"".to_string()
            }
            CeilingLever::Rule(CeilingChoice::None) => String::new(),
            CeilingLever::Rate(c) => format!("max_shear_rate_1_s = {c:e}"),
        },
        // Extended at both ends about the same centre: a sphere the old cylinder reached
        // sees the same arithmetic, so its numbers keep their bits (the top plate stays
        // far below the upper end).
        zc = 0.5 * g.length_m,
        r = g.radius_m,
        len = g.length_m + 2.0 * g.below_m,
        tilt = tilt,
        top = top,
        count = g.count,
        // The box bounds the tilted cylinder (tilt towards +x at phase 0) up to the height.
        bxlo = -g.insert_radius_m,
        bxhi = g.insert_radius_m + g.insert_height_m * tilt.tan(),
        blo = -g.insert_radius_m,
        bhi = g.insert_radius_m,
        bz0 = 0.0,
        bz1 = g.insert_height_m,
        ax = tilt.sin(),
        az = tilt.cos(),
        ri = g.insert_radius_m,
    );
    Ok((text, g))
}

fn serde_plain(m: &gsr::EtaMapping) -> String {
    match serde_json::to_value(m) {
        Ok(serde_json::Value::String(s)) => s,
        _ => unreachable!("EtaMapping serialises as a string"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CFG_HEAD: &str = r#"
[coarse]
closure_file = "unused"
mould_diameter_m = 0.04
specimen_mass_kg = 0.025
"#;
    const CFG_BINDER: &str = "[[binder]]\nname = \"b240\"\neta_fl_pa_s = 0.24\n";

    /// The small mould's config (its mix shared with the tests/ of the small moulds).
    fn cfg() -> String {
        format!(
            "{CFG_HEAD}{}{CFG_BINDER}",
            include_str!("../tests/data/small_mould_mix.toml")
        )
    }

    /// The config `text`, its mould's geometry and its scene built (first binder).
    fn built(
        text: &str,
    ) -> (
        CoarseConfig,
        MouldGeometry,
        dem::engine::simulation::Simulation,
    ) {
        let (cfg, binders) = crate::config::load(text, None).unwrap();
        let mix = cfg.mix.summary().unwrap();
        let g = geometry(&cfg, &mix);
        let regime = cfg
            .regime(&mix, &gsr::GsrParams::paper_table2(), &binders)
            .unwrap();
        let closure =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reference/paper-table2.toml");
        let (scene, _) = scene_text(
            &cfg,
            &mix,
            &binders[0],
            &regime,
            &closure,
            MouldPhase::Gyration,
        )
        .unwrap();
        let (sim, _) = dem::io::scene::Scene::from_toml(&scene, "test")
            .unwrap()
            .build()
            .unwrap();
        (cfg, g, sim)
    }

    /// The mould's wall reaches below the bottom plate all round its rim, so that no sphere
    /// on the plate can pass under it; checked on the built scene's walls for the default
    /// 150 mm mould (whose rim gap, 1.6 mm, exceeds the smallest sphere radius) at the
    /// default angle, the standard's internal 1.16 deg and 1.5 deg: a sphere resting on the plate against the wall, at
    /// every azimuth, is touched by the wall.
    #[test]
    fn mould_wall_reaches_below_the_bottom_plate_all_round() {
        for angle in ["1.16", "1.25", "1.5"] {
            let text = cfg()
                .replace("mould_diameter_m = 0.04", "mould_diameter_m = 0.150")
                .replace(
                    "[coarse]\n",
                    &format!("[coarse]\ngyration_angle_deg = {angle}\n"),
                );
            let (cfg, g, sim) = built(&text);
            let t = cfg.gyration_angle_rad();
            assert!(
                g.radius_m * t.tan() > 1.18e-3,
                "the premise: a rim gap above r_min"
            );
            let mould = sim.walls[0].placed(0.0);
            // The mould's frame: axis a, and e1, e2 across it (e1 in the tilt's plane).
            let a = dem::Vec3::new(t.sin(), 0.0, t.cos());
            let e1 = dem::Vec3::new(t.cos(), 0.0, -t.sin());
            let e2 = dem::Vec3::new(0.0, 1.0, 0.0);
            // The smallest sphere resting on the plate (centre at height r), half its radius
            // into the wall, at every azimuth psi.
            let r = 1.18e-3;
            let rho = g.radius_m - 0.5 * r;
            for k in 0..72 {
                let psi = k as f64 * std::f64::consts::PI / 36.0;
                let across = rho * (psi.cos() * e1 + psi.sin() * e2);
                // Axial coordinate putting the centre at height r (negative where the
                // rim rises above the plate).
                let s = (r - across.z) / t.cos();
                let x = s * a + across;
                assert!((x.z - r).abs() < 1e-12);
                assert!(
                    mould.touch(&x, r).is_some(),
                    "angle {angle} deg, azimuth {k} x 5 deg (axial {s:.2e} m): a sphere on the plate half its radius into the wall is not touched by it"
                );
            }
        }
    }

    /// The loose spheres are inserted inside the tilted mould (every centre within the
    /// insert radius of the tilted axis less its own radius) with the specimen's count, and
    /// the column holds them at the loose fraction: checked on the built scene.
    #[test]
    fn loose_column_lies_inside_the_tilted_mould() {
        let (cfg, g, sim) = built(&cfg());
        let p = &sim.particles;
        assert_eq!(p.len(), g.count);
        let t = cfg.gyration_angle_rad();
        let a = dem::Vec3::new(t.sin(), 0.0, t.cos());
        for i in 0..p.len() {
            let x = p.pos[i];
            let off = (x - x.dot(&a) * a).norm();
            assert!(
                off + p.radius[i] <= g.insert_radius_m + 1e-12,
                "sphere {i} outside"
            );
            assert!(g.insert_radius_m + 0.25 * cfg.mix.sieves_m[0] - g.radius_m < 1e-15);
            assert!(x.z - p.radius[i] >= -1e-12 && x.z + p.radius[i] <= g.insert_height_m + 1e-12);
        }
    }
}
