//! The numerical-stability matrix (issue 9): fluid viscosity x time step x Young's modulus x
//! size ratio, for a two-particle collision (at two speeds) and a dense, sheared,
//! collisional box. Each cell
//! is either refused when the scene is built (the message must name the limit it breaks) or
//! runs to its end with finite state, speeds bounded by the driving ones and no energy made
//! by the integrator. A run guard stopping the cell with its diagnostic is loud but not
//! either of those (`stop`); a run that ends out of bounds unnoticed fails it (`FAIL`).
use dem::engine::simulation::Simulation;
use dem::io::scene::Scene;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Fluid viscosities (Pa s): dry, then Table 2's range and beyond.
pub const VISCOSITIES: [f64; 5] = [0.0, 1e-7, 1e-4, 1e-1, 10.0];
/// Time step over the reported stability limit (above 1: must be refused).
pub const DT_FACTORS: [f64; 4] = [0.1, 0.5, 1.0, 2.0];
pub const MODULI: [f64; 3] = [1e6, 1e8, 29e9];
pub const SIZE_RATIOS: [f64; 3] = [1.0, 3.0, 6.0];

/// The energy the integrator may create, as a fraction of the energy put through the
/// system (initial mechanical energy plus the external work): velocity Verlet conserves a
/// shadow energy, and its error at dt at the limit is a few per mille in our Hertz tests.
pub const ENERGY_TOLERANCE: f64 = 1e-2;
/// Speeds may not exceed this multiple of the largest driving speed (initial or wall).
pub const SPEED_FACTOR: f64 = 10.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Case {
    /// Head-on pair closing at 2 x 0.5 m/s.
    TwoParticles,
    /// The same pair closing at 2 x 5 m/s: where a soft material's Hertz overlap at the
    /// declared impact speed passes the overlap guard, the scene is refused when built.
    FastPair,
    ShearedBox,
}

impl Case {
    pub const ALL: [Case; 3] = [Case::TwoParticles, Case::FastPair, Case::ShearedBox];

    pub fn name(self) -> &'static str {
        match self {
            Case::TwoParticles => "two_particles",
            Case::FastPair => "fast_pair",
            Case::ShearedBox => "sheared_box",
        }
    }

    /// The driving speed: each sphere of a pair, the box's free spheres and its top wall.
    pub fn speed_m_s(self) -> f64 {
        match self {
            Case::FastPair => 5.0,
            Case::TwoParticles | Case::ShearedBox => 0.5,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub case: Case,
    pub viscosity_pa_s: f64,
    pub dt_factor: f64,
    pub youngs_modulus_pa: f64,
    pub size_ratio: f64,
    pub max_overlap_fraction: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Refused when built, with this message.
    Refused(String),
    /// Ran to the end within every bound.
    Bounded,
    /// Stopped by a run guard (overlap, speed, non-finite) with its diagnostic: loud, but
    /// not what the matrix asks for (refused up front or bounded).
    Stopped(String),
    /// Failed silently: ran to the end out of bounds, or refused without naming a limit.
    Failed(String),
}

impl Verdict {
    /// Its name in `matrix.csv` and the provenance counts.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Refused(_) => "refused",
            Verdict::Bounded => "bounded",
            Verdict::Stopped(_) => "stopped",
            Verdict::Failed(_) => "failed",
        }
    }

    /// The refusal or guard message, or "" for a bounded run.
    pub fn message(&self) -> &str {
        match self {
            Verdict::Refused(m) | Verdict::Stopped(m) | Verdict::Failed(m) => m,
            Verdict::Bounded => "",
        }
    }
}

#[derive(Debug, Clone)]
pub struct CellResult {
    pub cell: Cell,
    pub verdict: Verdict,
    pub dt_s: f64,
    pub limit_s: f64,
    pub steps: u64,
    pub max_force_n: f64,
    pub max_speed_m_s: f64,
    pub max_overlap_fraction: f64,
    /// -min(dissipated, 0) over the energy put through.
    pub energy_created_fraction: f64,
    pub wall_s: f64,
}

/// The axes of a matrix; the default is issue 9's.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes {
    pub cases: Vec<Case>,
    pub viscosities: Vec<f64>,
    pub dt_factors: Vec<f64>,
    pub moduli: Vec<f64>,
    pub size_ratios: Vec<f64>,
    /// The overlap guard of every cell's scene (`contact.max_overlap_fraction`).
    pub max_overlap_fraction: f64,
}

impl Default for Axes {
    fn default() -> Self {
        Axes {
            cases: Case::ALL.to_vec(),
            viscosities: VISCOSITIES.to_vec(),
            dt_factors: DT_FACTORS.to_vec(),
            moduli: MODULI.to_vec(),
            size_ratios: SIZE_RATIOS.to_vec(),
            max_overlap_fraction: dem::engine::overlap_guard::DEFAULT_MAX_OVERLAP_FRACTION,
        }
    }
}

impl Axes {
    /// Every cell, in a fixed order.
    pub fn cells(&self) -> Vec<Cell> {
        let mut out = Vec::new();
        for &case in &self.cases {
            for &viscosity_pa_s in &self.viscosities {
                for &dt_factor in &self.dt_factors {
                    for &youngs_modulus_pa in &self.moduli {
                        for &size_ratio in &self.size_ratios {
                            out.push(Cell {
                                case,
                                viscosity_pa_s,
                                dt_factor,
                                youngs_modulus_pa,
                                size_ratio,
                                max_overlap_fraction: self.max_overlap_fraction,
                            });
                        }
                    }
                }
            }
        }
        out
    }
}

const SEED: u64 = 9;

fn scene_text(c: &Cell, time: &str) -> String {
    let fluid = if c.viscosity_pa_s > 0.0 {
        format!("[fluid]\nviscosity_pa_s = {:e}\n", c.viscosity_pa_s)
    } else {
        String::new()
    };
    let material = format!(
        "[contact]\nmax_overlap_fraction = {}\n[[material]]\nname = \"granite\"\nyoungs_modulus_pa = {:e}\n",
        c.max_overlap_fraction, c.youngs_modulus_pa
    );
    let speed = c.case.speed_m_s();
    match c.case {
        Case::TwoParticles | Case::FastPair => {
            // Head-on, 0.2 mm apart (inside the lubrication range), closing at 2 x speed.
            let (r1, r2) = (0.5e-3, 0.5e-3 * c.size_ratio);
            let gap = 0.2e-3;
            format!(
                "schema_version = 1\nseed = {SEED}\n[time]\n{time}\n[domain]\nlo_m = [-0.01, -0.01, -0.01]\n\
                 hi_m = [0.01, 0.01, 0.01]\n{material}{fluid}\
                 [[particle]]\npos_m = [{:e}, 0.0, 0.0]\nvel_m_s = [{speed}, 0.0, 0.0]\nradius_m = {r1:e}\n\
                 [[particle]]\npos_m = [{:e}, 0.0, 0.0]\nvel_m_s = [-{speed}, 0.0, 0.0]\nradius_m = {r2:e}\n",
                -(r1 + 0.5 * gap),
                r2 + 0.5 * gap
            )
        }
        Case::ShearedBox => {
            // Free spheres of mean diameter 1.25 mm whatever the ratio, at a solid fraction
            // of ~0.3 (about what random placement reaches) in a 10 x 10 x 9 mm box between
            // rough walls of glued 1.25 mm spheres; the top wall slides at 0.5 m/s under
            // 100 Pa; the free spheres start at 0.5 m/s in random directions (set after the
            // build), so contacts form from the first step.
            let lo = 2.5e-3 / (1.0 + c.size_ratio);
            let hi = lo * c.size_ratio;
            // E[d^3] of a uniform diameter distribution on [lo, hi].
            let d3 = if hi > lo {
                (hi.powi(4) - lo.powi(4)) / (4.0 * (hi - lo))
            } else {
                lo.powi(3)
            };
            let count = (0.3 * 0.01 * 0.01 * 0.009 / (std::f64::consts::PI / 6.0 * d3)) as usize;
            let dia = format!(
                "diameter = {{ distribution = \"uniform\", min_m = {lo:e}, max_m = {hi:e} }}"
            );
            let wall =
                "diameter = { distribution = \"uniform\", min_m = 1.25e-3, max_m = 1.25e-3 }";
            format!(
                "schema_version = 1\nseed = {SEED}\n[time]\n{time}\n[domain]\nlo_m = [0.0, 0.0, 0.0]\n\
                 hi_m = [0.01, 0.01, 0.016]\nperiodic = [true, true, false]\n{material}{fluid}\
                 [[group]]\nname = \"bottom\"\n[[group]]\nname = \"top\"\nvelocity_m_s = [{speed}, 0.0, 0.0]\n\
                 load = {{ force_n = [0.0, 0.0, -0.01], mass_kg = 3.0e-5 }}\n\
                 [[packing]]\ncount = 40\nbox_lo_m = [0.0, 0.0, 0.0]\nbox_hi_m = [0.01, 0.01, 0.0025]\n{wall}\ngroup = \"bottom\"\n\
                 [[packing]]\ncount = {count}\nbox_lo_m = [0.0, 0.0, 0.0025]\nbox_hi_m = [0.01, 0.01, 0.0115]\n{dia}\n\
                 [[packing]]\ncount = 40\nbox_lo_m = [0.0, 0.0, 0.0115]\nbox_hi_m = [0.01, 0.01, 0.014]\n{wall}\ngroup = \"top\"\n"
            )
        }
    }
}

/// Steps per cell: the collision is followed through; the box runs a fixed count (its
/// physical time then spans strains from ~1e-3 at 29 GPa to ~1 at 1 MPa).
fn steps_for(c: &Cell, dt: f64) -> u64 {
    match c.case {
        // Closing the gap, the contact (at most a few ms at 1 MPa) and separation.
        Case::TwoParticles | Case::FastPair => ((4e-3 / dt).ceil() as u64).clamp(1_000, 400_000),
        Case::ShearedBox => 20_000,
    }
}

fn empty(cell: Cell, verdict: Verdict) -> CellResult {
    CellResult {
        cell,
        verdict,
        dt_s: f64::NAN,
        limit_s: f64::NAN,
        steps: 0,
        max_force_n: f64::NAN,
        max_speed_m_s: f64::NAN,
        max_overlap_fraction: f64::NAN,
        energy_created_fraction: f64::NAN,
        wall_s: 0.0,
    }
}

/// Build the cell's scene at dt = factor x the reported limit.
fn build(c: &Cell) -> Result<(Simulation, f64, f64), String> {
    // The reported limit (`limit_s` of `dem check`), from a build at a small dt.
    let probe = Scene::from_toml(&scene_text(c, "duration_s = 1.0\ndt_safety = 0.1"), "probe")
        .and_then(|s| s.build())
        .map_err(|e| e.to_string())?;
    let limit = probe.1.limits.limit_s();
    let time = format!("duration_s = 1.0\ndt_s = {:e}", c.dt_factor * limit);
    let (sim, info) = Scene::from_toml(&scene_text(c, &time), "cell")
        .and_then(|s| s.build())
        .map_err(|e| e.to_string())?;
    Ok((sim, info.dt_s, limit))
}

pub fn run_cell(cell: Cell) -> CellResult {
    let start = std::time::Instant::now();
    let (mut sim, dt, limit) = match build(&cell) {
        Ok(b) => b,
        Err(m) => {
            // The time-step refusal names "the stability limit"; the others their key.
            let named = m.contains("limit") || crate::guard::names_a_field(&m);
            let v = if named {
                Verdict::Refused(m)
            } else {
                Verdict::Failed(format!("refused without naming a limit or field: {m}"))
            };
            return empty(cell, v);
        }
    };
    if cell.case == Case::ShearedBox {
        let mut rng = ChaCha8Rng::seed_from_u64(SEED);
        let p = &mut sim.particles;
        for i in 0..p.len() {
            if p.group[i] == dem::geometry::particles::FREE {
                let d = dem::Vec3::new(
                    rng.random::<f64>() - 0.5,
                    rng.random::<f64>() - 0.5,
                    rng.random::<f64>() - 0.5,
                );
                p.vel[i] = cell.case.speed_m_s() * d.normalize();
            }
        }
        sim.initialize();
    }
    let steps = steps_for(&cell, dt);
    let bound = SPEED_FACTOR * cell.case.speed_m_s();
    let (mut max_force, mut max_speed, mut max_overlap) = (0.0f64, 0.0f64, 0.0f64);
    let mut failed = None;
    let mut done = 0;
    for k in 0..steps {
        if let Err(e) = sim.step() {
            failed = Some(e.to_string());
            break;
        }
        done = k + 1;
        if done % 50 == 0 || done == steps {
            let p = &sim.particles;
            for i in 0..p.len() {
                max_force = max_force.max(p.force[i].norm());
                max_speed = max_speed.max(p.vel[i].norm());
            }
            if let Some(w) = sim.worst_overlap() {
                max_overlap = max_overlap.max(w.fraction);
            }
        }
    }
    let e = sim.energy();
    let through = sim.initial_energy_j.abs() + e.external_work_j.abs();
    let created = (-e.dissipated_j).max(0.0) / through;
    let verdict = if let Some(m) = failed {
        Verdict::Stopped(m)
    } else if !(max_force.is_finite() && e.mechanical_j().is_finite()) {
        Verdict::Failed("non-finite force or energy".into())
    } else if max_speed > bound || max_speed.is_nan() {
        Verdict::Failed(format!("speed {max_speed:.3e} m/s above {bound} m/s"))
    } else if created > ENERGY_TOLERANCE || created.is_nan() {
        Verdict::Failed(format!(
            "the integrator made {created:.3e} of the energy put through (bound {ENERGY_TOLERANCE})"
        ))
    } else {
        Verdict::Bounded
    };
    CellResult {
        cell,
        verdict,
        dt_s: dt,
        limit_s: limit,
        steps: done,
        max_force_n: max_force,
        max_speed_m_s: max_speed,
        max_overlap_fraction: max_overlap,
        energy_created_fraction: created,
        wall_s: start.elapsed().as_secs_f64(),
    }
}

pub const CSV_HEADER: &str = "case,viscosity_pa_s,dt_factor,youngs_modulus_pa,size_ratio,verdict,dt_s,limit_s,steps,max_force_n,max_speed_m_s,max_overlap_fraction,energy_created_fraction,wall_s,message";

impl CellResult {
    /// The row's fields before the message: what a cell is and what it measured.
    fn csv_fields(&self) -> String {
        let c = &self.cell;
        format!(
            "{},{:e},{},{:e},{},{},{:e},{:e},{},{:e},{:e},{:e},{:e},{:.3}",
            c.case.name(),
            c.viscosity_pa_s,
            c.dt_factor,
            c.youngs_modulus_pa,
            c.size_ratio,
            self.verdict.name(),
            self.dt_s,
            self.limit_s,
            self.steps,
            self.max_force_n,
            self.max_speed_m_s,
            self.max_overlap_fraction,
            self.energy_created_fraction,
            self.wall_s,
        )
    }

    /// One row of `matrix.csv` (the message quoted, its own quotes made single).
    pub fn csv_row(&self) -> String {
        format!(
            "{},\"{}\"",
            self.csv_fields(),
            self.verdict.message().replace('"', "'")
        )
    }
}

/// The distinct values of one axis among `rows`, in first-seen order.
fn present(rows: &[&CellResult], f: impl Fn(&Cell) -> f64) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for r in rows {
        let v = f(&r.cell);
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

/// The matrix as Markdown: per case, one row per (viscosity, E), one column per dt factor,
/// each entry the verdicts for the size ratios in order (`ok` bounded, `ref` refused up
/// front, `stop` stopped by a guard, `FAIL` failed silently), then the reasons.
pub fn markdown(results: &[CellResult]) -> String {
    let mut s = String::new();
    for case in Case::ALL {
        let rows: Vec<&CellResult> = results.iter().filter(|r| r.cell.case == case).collect();
        if rows.is_empty() {
            continue;
        }
        let ratios = present(&rows, |c| c.size_ratio);
        let factors = present(&rows, |c| c.dt_factor);
        s += &format!(
            "\n### {} (entries: size ratio {})\n\n| viscosity_pa_s | youngs_modulus_pa |",
            case.name(),
            ratios
                .iter()
                .map(|r| r.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
        for f in &factors {
            s += &format!(" dt = {f} x limit |");
        }
        s += "\n|---|---|";
        s += &"---|".repeat(factors.len());
        s.push('\n');
        for &eta in &present(&rows, |c| c.viscosity_pa_s) {
            for &e in &present(&rows, |c| c.youngs_modulus_pa) {
                let line: Vec<&&CellResult> = rows
                    .iter()
                    .filter(|r| r.cell.viscosity_pa_s == eta && r.cell.youngs_modulus_pa == e)
                    .collect();
                if line.is_empty() {
                    continue;
                }
                s += &format!("| {eta:e} | {e:e} |");
                for &f in &factors {
                    let v: Vec<&str> = ratios
                        .iter()
                        .filter_map(|&x| {
                            line.iter()
                                .find(|r| r.cell.dt_factor == f && r.cell.size_ratio == x)
                        })
                        .map(|r| match r.verdict {
                            Verdict::Bounded => "ok",
                            Verdict::Refused(_) => "ref",
                            Verdict::Stopped(_) => "stop",
                            Verdict::Failed(_) => "FAIL",
                        })
                        .collect();
                    s += &format!(" {} |", v.join(" "));
                }
                s.push('\n');
            }
        }
    }
    let failures: Vec<String> = results
        .iter()
        .filter(|r| matches!(r.verdict, Verdict::Failed(_) | Verdict::Stopped(_)))
        .map(|r| format!("- `{}`: {}", r.csv_fields(), r.verdict.message()))
        .collect();
    if !failures.is_empty() {
        s += &format!("\nStopped or failed cells:\n{}\n", failures.join("\n"));
    }
    s
}
/// The stress suite's crate and version, as its provenance names it.
pub const CODE_VERSION: &str = concat!("stress ", env!("CARGO_PKG_VERSION"));

/// `provenance.json` of a stability matrix (written with the CSV and the table at once).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct MatrixProvenance {
    #[serde(flatten)]
    pub origin: stage::provenance::Origin,
    pub dem_version: String,
    pub command: String,
    pub axes: String,
    pub cells: usize,
    pub bounded: usize,
    pub refused: usize,
    pub stopped: usize,
    pub failed: usize,
    pub matrix_csv_sha256: String,
}
