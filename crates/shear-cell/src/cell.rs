//! The planar shear cell as a `dem` scene: periodic in x (flow) and y (vorticity), bounded
//! in z by two rough walls of glued spheres of the FAM size. The bottom wall is fixed; the
//! top wall carries the normal load sigma A (free in z, so the packing dilates) and, once
//! compressed, moves at v_wall in x. The scene is written next to each point's results, so
//! any point can be rerun or inspected with `dem run`.
use crate::config::{FineConfig, ResolvedPoint};
use anyhow::{bail, Result};

/// Solid fraction the cell is sized for (dense sheared FAM, phi ~ 0.55-0.6).
const PHI_SIZING: f64 = 0.58;
/// Loose insertion fraction of the initial random packing.
const PHI_LOOSE: f64 = 0.25;
/// Area fraction of spheres in each rough wall layer (before hole filling).
const WALL_COVERAGE: f64 = 0.8;
/// Grid spacing of the leak check, in mean diameters.
const LEAK_GRID_D: f64 = 0.05;

/// One rough wall: glued spheres of the FAM distribution placed at random (non-overlapping)
/// in a slab 2 d_max thick, then holes filled until no free sphere fits through.
///
/// Why random: a lattice wall was tried and templated layering through the whole 20 d gap
/// (phi alternating 0.58 / 0.66 bin to bin, mu_s 0.241 instead of 0.268, slip at the walls;
/// measured), the known artefact of ordered walls. Why the filling: the random layer alone
/// has holes, and at high inertial number free spheres leaked through them (7 of 1000
/// within a strain of 20 at I = 0.4; measured); a leaked sphere is lost to the bulk and
/// pushes the loaded wall from behind.
#[derive(Debug, Clone)]
pub struct WallLayer {
    /// Centres (x, y, z) and radii.
    pub centres: Vec<[f64; 3]>,
    pub radii: Vec<f64>,
    /// Spheres added by the hole filling (the last ones of the lists).
    pub filled: usize,
}

#[derive(Debug, Clone)]
pub struct CellGeometry {
    pub length_m: f64,
    pub wall_layer_m: f64,
    pub loose_height_m: f64,
    pub bottom: WallLayer,
    pub top: WallLayer,
    pub area_m2: f64,
}

impl CellGeometry {
    pub fn wall_spheres(&self) -> usize {
        self.bottom.radii.len() + self.top.radii.len()
    }
}

/// Clearance map of a wall on the plane z = z_plane: at each node of a square grid of
/// spacing `h` (periodic length `length`), min over the wall spheres of (3-D distance to
/// the centre - radius). Every path through the wall crosses the plane; a free sphere of
/// radius r crosses at a point only if the clearance there is at least r.
pub struct ClearanceMap {
    pub n: usize,
    pub h: f64,
    pub length: f64,
    pub z_plane: f64,
    pub value: Vec<f64>,
}

impl ClearanceMap {
    pub fn new(length: f64, z_plane: f64, h_target: f64) -> Self {
        let n = ((length / h_target).ceil() as usize).max(4);
        ClearanceMap {
            n,
            h: length / n as f64,
            length,
            z_plane,
            value: vec![f64::INFINITY; n * n],
        }
    }

    pub fn add(&mut self, c: [f64; 3], r: f64) {
        let img = |d: f64| d - self.length * (d / self.length).round();
        let dz2 = (c[2] - self.z_plane).powi(2);
        for j in 0..self.n {
            let dy = img((j as f64 + 0.5) * self.h - c[1]);
            for i in 0..self.n {
                let dx = img((i as f64 + 0.5) * self.h - c[0]);
                let v = (dx * dx + dy * dy + dz2).sqrt() - r;
                let slot = &mut self.value[j * self.n + i];
                if v < *slot {
                    *slot = v;
                }
            }
        }
    }

    /// Largest clearance and where (x, y).
    pub fn worst(&self) -> (f64, f64, f64) {
        let (mut best, mut at) = (f64::NEG_INFINITY, 0);
        for (k, &v) in self.value.iter().enumerate() {
            if v > best {
                best = v;
                at = k;
            }
        }
        let (i, j) = (at % self.n, at / self.n);
        (best, (i as f64 + 0.5) * self.h, (j as f64 + 0.5) * self.h)
    }

    /// Upper bound of the clearance anywhere on the plane (it is 1-Lipschitz).
    pub fn bound(&self) -> f64 {
        self.worst().0 + self.h * std::f64::consts::FRAC_1_SQRT_2
    }
}

/// A wall layer in the slab [z_base, z_base + 2 d_max], seeded by (seed, stream).
fn wall_layer(cfg: &FineConfig, length: f64, z_base: f64, stream: u64) -> Result<WallLayer> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(cfg.seed);
    rng.set_stream(stream);
    let (dmin, dmax) = (
        cfg.diameter_mean_m - cfg.diameter_half_range_m,
        cfg.diameter_mean_m + cfg.diameter_half_range_m,
    );
    let draw_r = |rng: &mut rand_chacha::ChaCha8Rng| {
        0.5 * if dmax > dmin {
            rng.random_range(dmin..dmax)
        } else {
            dmin
        }
    };
    let img = |d: f64| d - length * (d / length).round();
    let r_mean = 0.5 * cfg.diameter_mean_m;
    let count = (WALL_COVERAGE * length * length / (std::f64::consts::PI * r_mean * r_mean)).round()
        as usize;
    let (mut centres, mut radii) = (Vec::<[f64; 3]>::new(), Vec::<f64>::new());
    // Random sequential addition without overlap (as dem's [[packing]] places spheres).
    let mut attempts = 0u64;
    while centres.len() < count {
        attempts += 1;
        if attempts > 10_000_000 {
            bail!("could not place {count} wall spheres without overlap in the wall slab");
        }
        let r = draw_r(&mut rng);
        let c = [
            rng.random_range(0.0..length),
            rng.random_range(0.0..length),
            z_base + r + rng.random::<f64>() * (2.0 * dmax - 2.0 * r),
        ];
        let free = centres.iter().zip(&radii).all(|(q, &rq)| {
            let (dx, dy, dz) = (img(c[0] - q[0]), img(c[1] - q[1]), c[2] - q[2]);
            dx * dx + dy * dy + dz * dz >= (r + rq).powi(2)
        });
        if free {
            centres.push(c);
            radii.push(r);
        }
    }
    // Fill holes at the mid-plane until no free sphere of the smallest size fits through.
    let z_mid = z_base + dmax;
    let mut map = ClearanceMap::new(length, z_mid, LEAK_GRID_D * cfg.diameter_mean_m);
    for (c, &r) in centres.iter().zip(&radii) {
        map.add(*c, r);
    }
    let mut filled = 0;
    while map.bound() >= 0.5 * dmin {
        if filled > count {
            bail!("wall hole filling did not converge after {filled} spheres");
        }
        let (_, x, y) = map.worst();
        let r = draw_r(&mut rng);
        map.add([x, y, z_mid], r);
        centres.push([x, y, z_mid]);
        radii.push(r);
        filled += 1;
    }
    Ok(WallLayer {
        centres,
        radii,
        filled,
    })
}

/// Upper bound of the clearance of a wall at its mid-plane (see [`ClearanceMap`]).
pub fn leak_clearance(w: &WallLayer, length: f64, z_plane: f64, h: f64) -> f64 {
    let mut map = ClearanceMap::new(length, z_plane, h);
    for (c, &r) in w.centres.iter().zip(&w.radii) {
        map.add(*c, r);
    }
    map.bound()
}

pub fn geometry(cfg: &FineConfig) -> Result<CellGeometry> {
    let (dmin, dmax) = (
        cfg.diameter_mean_m - cfg.diameter_half_range_m,
        cfg.diameter_mean_m + cfg.diameter_half_range_m,
    );
    let v_free = cfg.particle_count as f64 * std::f64::consts::PI / 6.0
        * dem::setup::packing::uniform_moment(dmin, dmax, 3);
    let length = (v_free / (PHI_SIZING * cfg.gap_m())).sqrt();
    let h_max = cfg.diameter_mean_m; // lubrication range, default <d>
    let need = 2.0 * (dmax + 1e-4 + h_max);
    if length <= need {
        bail!(
            "fine.particle_count = {} with gap_diameters = {} gives a periodic length of {:.3e} m; it must exceed \
             {need:.3e} m: raise particle_count or lower gap_diameters",
            cfg.particle_count,
            cfg.gap_diameters,
            length
        );
    }
    // Each layer is 2 dmax thick; the free spheres start above the bottom one.
    let w = 2.0 * dmax;
    let loose = v_free / (PHI_LOOSE * length * length);
    let bottom = wall_layer(cfg, length, 0.0, 1)?;
    let top = wall_layer(cfg, length, w + loose, 2)?;
    Ok(CellGeometry {
        length_m: length,
        wall_layer_m: w,
        loose_height_m: loose,
        bottom,
        top,
        area_m2: length * length,
    })
}

/// The dem scene of one sweep point (TOML text), and the cell geometry.
pub fn scene_text(cfg: &FineConfig, p: &ResolvedPoint) -> Result<(String, CellGeometry)> {
    let g = geometry(cfg)?;
    let (l, w, h0) = (g.length_m, g.wall_layer_m, g.loose_height_m);
    let (dmin, dmax) = (
        cfg.diameter_mean_m - cfg.diameter_half_range_m,
        cfg.diameter_mean_m + cfg.diameter_half_range_m,
    );
    let top = 2.0 * w + h0;
    // Inertia of the loaded top wall: its own glued spheres.
    let top_mass: f64 = g
        .top
        .radii
        .iter()
        .map(|r| cfg.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let fluid = if p.eta_fl_pa_s > 0.0 {
        format!("[fluid]\nviscosity_pa_s = {}\n", p.eta_fl_pa_s)
    } else {
        String::new()
    };
    let diameter = format!("{{ distribution = \"uniform\", min_m = {dmin:e}, max_m = {dmax:e} }}");
    let preamble = dem::io::scene::generated_preamble(
        &format!(
            "Shear-cell point `{}` (generated by shear-cell from pipeline.toml [fine]).",
            p.point_id
        ),
        cfg.seed,
        cfg.dt_safety,
        (2.0 * p.v_wall_m_s).max(0.1),
    );
    let text = format!(
        r#"{preamble}
[domain]
lo_m = [0.0, 0.0, 0.0]
hi_m = [{l:e}, {l:e}, {zhi:e}]
periodic = [true, true, false]

[[material]]
name = "fam"
density_kg_m3 = {rho:e}
youngs_modulus_pa = {e:e}
poisson_ratio = {nu}
restitution = {rest}
friction = {mu}

{fluid}
[[group]]
name = "bottom_wall"

[[group]]
name = "top_wall"
load = {{ force_n = [0.0, 0.0, {load:e}], mass_kg = {top_mass:e} }}

[[packing]]
count = {n}
box_lo_m = [0.0, 0.0, {w:e}]
box_hi_m = [{l:e}, {l:e}, {wh:e}]
diameter = {diameter}
{walls}"#,
        zhi = top + 10.0 * w,
        rho = cfg.density_kg_m3,
        e = p.youngs_modulus_pa,
        nu = cfg.poisson_ratio,
        rest = cfg.restitution,
        mu = cfg.friction,
        load = -p.sigma_pa * g.area_m2,
        walls = walls_text(&g),
        n = cfg.particle_count,
        wh = w + h0,
    );
    Ok((text, g))
}

/// The two wall layers as explicit `[[particle]]` entries of their groups.
fn walls_text(g: &CellGeometry) -> String {
    let mut t = String::new();
    for (layer, group) in [(&g.bottom, "bottom_wall"), (&g.top, "top_wall")] {
        for (c, r) in layer.centres.iter().zip(&layer.radii) {
            t.push_str(&format!(
                "\n[[particle]]\npos_m = [{:e}, {:e}, {:e}]\nradius_m = {r:e}\ngroup = \"{group}\"\n",
                c[0], c[1], c[2]
            ));
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(half_range: f64) -> FineConfig {
        let text = format!(
            "[fine]\nparticle_count = 1000\ndiameter_half_range_m = {half_range:e}\n\
             [[fine.target]]\nid = \"a\"\ninertial_number = 0.01\nviscous_number = 0.0\n"
        );
        crate::config::load(&text, None).unwrap()
    }

    /// Lattice of equal spheres, row spacing sy, offset rows: isosceles triangles of base sx
    /// and legs a = sqrt(sx^2/4 + sy^2), whose largest clearance on the plane of the centres
    /// is the circumradius a^2 / (2 sy) less r (to the grid resolution).
    #[test]
    fn clearance_of_a_regular_lattice_is_the_circumradius_less_the_radius() {
        let (n, length, r) = (4usize, 4.0, 0.3);
        let (sx, sy) = (length / n as f64, length / n as f64);
        let mut centres = Vec::new();
        for j in 0..n {
            for i in 0..n {
                centres.push([(i as f64 + 0.5 * (j % 2) as f64) * sx, j as f64 * sy, 0.0]);
            }
        }
        let w = WallLayer {
            centres,
            radii: vec![r; n * n],
            filled: 0,
        };
        let expect = (0.25 * sx * sx + sy * sy) / (2.0 * sy) - r;
        let h = 0.01;
        let bound = leak_clearance(&w, length, 0.0, h);
        // The bound is above the true value by at most h / sqrt(2) (plus the grid's miss).
        assert!(
            bound >= expect && bound < expect + 1.5 * h,
            "{bound} vs {expect}"
        );
        // Off the plane of the centres the holes are wider.
        assert!(leak_clearance(&w, length, 0.2, h) > bound);
    }

    #[test]
    fn default_walls_do_not_leak_and_are_reproducible() {
        let c = cfg(0.25e-3);
        let g = geometry(&c).unwrap();
        let dmax = 1.5e-3;
        let top_mid = g.wall_layer_m + g.loose_height_m + dmax;
        for (layer, z_mid) in [(&g.bottom, dmax), (&g.top, top_mid)] {
            eprintln!(
                "{} wall spheres, {} of them filling holes",
                layer.radii.len(),
                layer.filled
            );
            // An independent, finer check than the one the filling used.
            let bound = leak_clearance(layer, g.length_m, z_mid, 0.01e-3);
            assert!(bound < 0.5e-3, "clearance bound {bound}");
            assert!(layer.filled > 0 && layer.filled < layer.radii.len() / 2);
        }
        let again = geometry(&c).unwrap();
        assert_eq!(again.bottom.centres, g.bottom.centres);
        assert_ne!(g.top.centres[0], g.bottom.centres[0]);
    }
}
