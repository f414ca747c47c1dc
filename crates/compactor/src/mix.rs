//! Mix design of the specimen: which part of the aggregate is simulated (the coarse
//! spheres), which part is the FAM coating, and the coating's solid fraction, fine
//! diameter and thickness (issue 6; paper Sec. 2.3: "We calculate the coating thickness of
//! FAM on the surface of coarse particles based on the volume ratio among binder, fine
//! aggregates and coarse aggregates").
//!
//! Decisions (the paper gives no formulas):
//! - Coarse = aggregate retained on `coarse_min_m` (2.36 mm): simulated as spheres, diameters
//!   uniform within each sieve interval, numbers per interval from its mass.
//! - FAM = binder + all aggregate passing `coarse_min_m`, void-free. Its *granular* phase
//!   (the closure's solid fraction phi) is the fines retained on `mastic_max_m`; the finer
//!   filler is counted with the binder as the suspending fluid (mastic), as the paper counts
//!   GNP with the binder. With every fine counted as solid, a 5.5 % binder mix has
//!   phi ~ 0.76, above any closure's phi_m (0.62 in Table 2), where Eq. 10 diverges.
//! - Fine diameter d (Eqs. 12-13): mass-weighted mean diameter of the granular fines
//!   (1.08 mm for the default gradation; the paper: "~ 1 mm").
//! - Coating thickness t: the one shell thickness, equal on every coarse sphere, whose shells
//!   hold the FAM volume exactly: sum over spheres of (4/3) pi ((R + t)^3 - R^3) = V_FAM
//!   (model 7). The thin-film value V_FAM / S_coarse is its limit for t << R, but here
//!   t / R is about 0.6 and the thin film overstates t by 40 % (1.24 mm against 0.88 mm
//!   for the default mix); it is still reported.
//! - Lubrication scales ([`LubricationScales`]; paper Sec. 2.1: delta_g,min = <d>/10, a
//!   "roughness scale", delta_g,max = <d>, a "coating scale", without saying which <d>):
//!   by default the coating reading. Two coated spheres' shells meet at a surface gap 2 t,
//!   so the coating lubricates up to h_max = 2 t; a coated sphere meets the bare steel of
//!   the mould and plates at one shell, so the walls reach t; the roughness scale is that
//!   of what touches in the gap, the coating's fines: h_min = d / 10. The other reading,
//!   <d> the mean coarse diameter D (h_min = D/10, h_max = D, walls as pairs), is the
//!   option `paper_mean_diameter`: it ties the coating's reach to the sphere size, not to
//!   the FAM volume the paper says the thickness comes from.
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixDesign {
    /// Sieve openings, strictly descending, m.
    pub sieves_m: Vec<f64>,
    /// Percent passing by mass at each sieve; the first must be 100.
    pub passing_percent: Vec<f64>,
    /// Binder mass over mix mass.
    pub binder_mass_fraction: f64,
    pub binder_density_kg_m3: f64,
    pub aggregate_density_kg_m3: f64,
    /// Smallest simulated particle: a sieve of the table.
    pub coarse_min_m: f64,
    /// Fines passing this sieve count with the binder as the fluid of the FAM.
    pub mastic_max_m: f64,
    /// Override of the coating thickness t (otherwise the exact shell, module notes).
    #[serde(default)]
    pub coating_thickness_m: Option<f64>,
    /// Which reading of the paper's roughness and coating scales sets h_min and h_max.
    #[serde(default)]
    pub lubrication_scales: LubricationScales,
}

/// The paper's delta_g,min = <d>/10 and delta_g,max = <d> (Sec. 2.1), read two ways.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LubricationScales {
    /// h_max = 2 t (two shells meet), walls t (one shell), h_min = d_fine / 10.
    #[default]
    CoatingShell,
    /// h_max = D, h_min = D / 10, walls D: <d> the mean coarse diameter.
    PaperMeanDiameter,
}

/// One sieve interval of the coarse fraction.
#[derive(Debug, Clone, PartialEq)]
pub struct CoarseClass {
    pub d_min_m: f64,
    pub d_max_m: f64,
    /// Mass of the class over the mass of the coarse fraction.
    pub mass_fraction: f64,
    /// Number of particles of the class over the number of coarse particles.
    pub number_fraction: f64,
}

/// Volumes per kilogram of mix and the coating derived from them.
#[derive(Debug, Clone, PartialEq)]
pub struct MixSummary {
    pub classes: Vec<CoarseClass>,
    /// Coarse aggregate mass over mix mass.
    pub coarse_mass_fraction: f64,
    pub coarse_volume_m3_per_kg: f64,
    pub fam_volume_m3_per_kg: f64,
    /// Solid fraction of the FAM (granular fines over FAM volume): the closure's phi.
    pub fam_solid_fraction: f64,
    pub fine_diameter_m: f64,
    /// The shell thickness t the lubrication scales come from (exact shell, or the override).
    pub coating_thickness_m: f64,
    /// V_FAM / S_coarse: the thin-film thickness, for comparison.
    pub thin_film_thickness_m: f64,
    pub h_min_m: f64,
    pub h_max_m: f64,
    /// Reach of the coating between a sphere and a wall.
    pub wall_h_max_m: f64,
    /// Mean coarse diameter (number mean).
    pub coarse_mean_diameter_m: f64,
}

use dem::setup::packing::uniform_moment as moment;

impl MixDesign {
    pub fn validate(&self) -> Result<()> {
        let (s, p) = (&self.sieves_m, &self.passing_percent);
        if s.len() < 2 || s.len() != p.len() {
            bail!(
                "coarse.mix.sieves_m and passing_percent need the same length >= 2, got {} and {}",
                s.len(),
                p.len()
            );
        }
        for k in 0..s.len() {
            if !(s[k].is_finite() && s[k] > 0.0) {
                bail!("coarse.mix.sieves_m[{k}] must be > 0, got {}", s[k]);
            }
            if k > 0 && s[k] >= s[k - 1] {
                bail!("coarse.mix.sieves_m must be strictly descending (entry {k})");
            }
            if !(0.0..=100.0).contains(&p[k]) || (k > 0 && p[k] > p[k - 1]) {
                bail!(
                    "coarse.mix.passing_percent[{k}] = {} must be in [0, 100] and not above the \
                     entry before it",
                    p[k]
                );
            }
        }
        if p[0] != 100.0 {
            bail!(
                "coarse.mix.passing_percent[0] must be 100 (the largest sieve bounds the size), got {}",
                p[0]
            );
        }
        let idx = |v: f64, f: &str| {
            self.sieve_index(v)
                .ok_or_else(|| anyhow::anyhow!("coarse.mix.{f} = {v} must be one of sieves_m"))
        };
        let (ic, im) = (
            idx(self.coarse_min_m, "coarse_min_m")?,
            idx(self.mastic_max_m, "mastic_max_m")?,
        );
        if ic == 0 || im < ic {
            bail!("coarse.mix needs sieves_m[0] > coarse_min_m >= mastic_max_m");
        }
        if p[0] - p[ic] <= 0.0 || p[ic] - p[im] <= 0.0 {
            bail!("coarse.mix: no coarse aggregate or no granular fines with this gradation");
        }
        if !(self.binder_mass_fraction > 0.0 && self.binder_mass_fraction < 0.2) {
            bail!(
                "coarse.mix.binder_mass_fraction must be in (0, 0.2), got {}",
                self.binder_mass_fraction
            );
        }
        for (v, f) in [
            (self.binder_density_kg_m3, "binder_density_kg_m3"),
            (self.aggregate_density_kg_m3, "aggregate_density_kg_m3"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                bail!("coarse.mix.{f} must be > 0, got {v}");
            }
        }
        if let Some(t) = self.coating_thickness_m {
            if !(t.is_finite() && t > 0.0) {
                bail!("coarse.mix.coating_thickness_m must be > 0, got {t}");
            }
        }
        Ok(())
    }

    /// Index of the sieve of opening `v` (to 1e-9 relative).
    fn sieve_index(&self, v: f64) -> Option<usize> {
        self.sieves_m
            .iter()
            .position(|&x| (x / v - 1.0).abs() < 1e-9)
    }

    /// Mass fraction of the aggregate in each sieve interval between sieves lo..=hi (indices).
    fn intervals(&self, from: usize, to: usize) -> Vec<(f64, f64, f64)> {
        (from..to)
            .map(|k| {
                let w = (self.passing_percent[k] - self.passing_percent[k + 1]) / 100.0;
                (self.sieves_m[k + 1], self.sieves_m[k], w)
            })
            .filter(|c| c.2 > 0.0)
            .collect()
    }

    pub fn summary(&self) -> Result<MixSummary> {
        self.validate()?;
        let find = |v: f64| self.sieve_index(v).expect("validated");
        let (ic, im) = (find(self.coarse_min_m), find(self.mastic_max_m));
        let rho = self.aggregate_density_kg_m3;
        let agg = 1.0 - self.binder_mass_fraction;
        let coarse = self.intervals(0, ic);
        let fines = self.intervals(ic, im);
        let w_coarse: f64 = coarse.iter().map(|c| c.2).sum();
        // Numbers per unit coarse mass: w / (rho pi/6 E[d^3]).
        let numbers: Vec<f64> = coarse
            .iter()
            .map(|c| c.2 / (rho * PI / 6.0 * moment(c.0, c.1, 3)))
            .collect();
        let n_total: f64 = numbers.iter().sum();
        let classes = coarse
            .iter()
            .zip(&numbers)
            .map(|(c, n)| CoarseClass {
                d_min_m: c.0,
                d_max_m: c.1,
                mass_fraction: c.2 / w_coarse,
                number_fraction: n / n_total,
            })
            .collect::<Vec<_>>();
        // Per kg of mix.
        let coarse_mass = agg * w_coarse;
        let coarse_volume = coarse_mass / rho;
        let surface: f64 = coarse
            .iter()
            .map(|c| agg * c.2 / (rho * PI / 6.0 * moment(c.0, c.1, 3)) * PI * moment(c.0, c.1, 2))
            .sum();
        let w_fines_granular: f64 = fines.iter().map(|c| c.2).sum();
        let fines_volume = agg * self.passing_percent[ic] / 100.0 / rho;
        let granular_volume = agg * w_fines_granular / rho;
        let fam_volume = fines_volume + self.binder_mass_fraction / self.binder_density_kg_m3;
        let fine_diameter =
            fines.iter().map(|c| c.2 * moment(c.0, c.1, 1)).sum::<f64>() / w_fines_granular;
        // Per kg of mix: the number of spheres of each class and its (E[R], E[R^2]).
        let shells: Vec<(f64, f64, f64)> = coarse
            .iter()
            .map(|c| {
                let count = agg * c.2 / (rho * PI / 6.0 * moment(c.0, c.1, 3));
                (count, moment(c.0, c.1, 1) / 2.0, moment(c.0, c.1, 2) / 4.0)
            })
            .collect();
        let thin_film = fam_volume / surface;
        let t = self
            .coating_thickness_m
            .unwrap_or_else(|| shell_thickness(&shells, fam_volume, thin_film));
        let mean_d = coarse
            .iter()
            .zip(&numbers)
            .map(|(c, n)| n * moment(c.0, c.1, 1))
            .sum::<f64>()
            / n_total;
        let (h_min, h_max, wall_h_max) = match self.lubrication_scales {
            LubricationScales::CoatingShell => (fine_diameter / 10.0, 2.0 * t, t),
            LubricationScales::PaperMeanDiameter => (mean_d / 10.0, mean_d, mean_d),
        };
        Ok(MixSummary {
            classes,
            coarse_mass_fraction: coarse_mass,
            coarse_volume_m3_per_kg: coarse_volume,
            fam_volume_m3_per_kg: fam_volume,
            fam_solid_fraction: granular_volume / fam_volume,
            fine_diameter_m: fine_diameter,
            coating_thickness_m: t,
            thin_film_thickness_m: thin_film,
            h_min_m: h_min,
            h_max_m: h_max,
            wall_h_max_m: wall_h_max,
            coarse_mean_diameter_m: mean_d,
        })
    }
}

/// The shell thickness t with sum_k n_k (4/3) pi E_k[(R + t)^3 - R^3] = V_FAM, where
/// E[(R + t)^3 - R^3] = 3 t E[R^2] + 3 t^2 E[R] + t^3 (`shells`: n_k, E_k[R], E_k[R^2]).
/// The left side rises monotonically from 0 and is at least V_FAM at the thin-film value
/// (its first term alone is V_FAM there), so bisection on [0, thin film] converges.
fn shell_thickness(shells: &[(f64, f64, f64)], fam_volume: f64, thin_film: f64) -> f64 {
    let held = |t: f64| {
        shells
            .iter()
            .map(|(n, r1, r2)| n * 4.0 / 3.0 * PI * (3.0 * t * r2 + 3.0 * t * t * r1 + t.powi(3)))
            .sum::<f64>()
    };
    let (mut lo, mut hi) = (0.0, thin_film);
    while hi - lo > 1e-12 * thin_film {
        let mid = 0.5 * (lo + hi);
        if held(mid) < fam_volume {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl MixSummary {
    /// The FAM coating the closure sees for a fluid of viscosity `eta_fl_pa_s` (physical
    /// time; the run sets its time compression).
    pub fn coating(&self, eta_fl_pa_s: f64, density_kg_m3: f64) -> gsr::Coating {
        gsr::Coating::physical(
            eta_fl_pa_s,
            self.fine_diameter_m,
            density_kg_m3,
            self.fam_solid_fraction,
        )
    }

    /// FAM volume over coarse volume of the mix (void-free FAM).
    pub fn fam_to_coarse_volume(&self) -> f64 {
        self.fam_volume_m3_per_kg / self.coarse_volume_m3_per_kg
    }

    /// Particle counts per class for a given coarse mass (rounded; at least the expected
    /// total mass within one particle of the largest class).
    pub fn counts(&self, coarse_mass_kg: f64, density_kg_m3: f64) -> Vec<usize> {
        self.classes
            .iter()
            .map(|c| {
                let m = density_kg_m3 * PI / 6.0 * moment(c.d_min_m, c.d_max_m, 3);
                (coarse_mass_kg * c.mass_fraction / m).round() as usize
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// DESIGN.md's default gradation, 5.5 % binder.
    pub fn design() -> MixDesign {
        MixDesign {
            sieves_m: [19.0, 12.5, 9.5, 4.75, 2.36, 1.18, 0.6, 0.3, 0.15, 0.075]
                .map(|d| d * 1e-3)
                .to_vec(),
            passing_percent: vec![100.0, 97.0, 88.0, 65.0, 48.0, 35.0, 24.0, 13.0, 7.0, 4.5],
            binder_mass_fraction: 0.055,
            binder_density_kg_m3: 1030.0,
            aggregate_density_kg_m3: 2650.0,
            coarse_min_m: 2.36e-3,
            mastic_max_m: 0.3e-3,
            coating_thickness_m: None,
            lubrication_scales: LubricationScales::default(),
        }
    }

    /// Volumes by hand: coarse = 0.945 x 0.52 kg, fines 0.945 x 0.48 kg, binder 0.055 kg
    /// per kg of mix; granular fines 0.945 x 0.35 kg.
    #[test]
    fn volumes_and_solid_fraction_by_hand() {
        let m = design().summary().unwrap();
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(rel(m.coarse_mass_fraction, 0.945 * 0.52) < 1e-12);
        assert!(rel(m.coarse_volume_m3_per_kg, 0.945 * 0.52 / 2650.0) < 1e-12);
        let fam = 0.945 * 0.48 / 2650.0 + 0.055 / 1030.0;
        assert!(rel(m.fam_volume_m3_per_kg, fam) < 1e-12);
        assert!(rel(m.fam_solid_fraction, 0.945 * 0.35 / 2650.0 / fam) < 1e-12);
        assert!(
            (m.fam_solid_fraction - 0.5558).abs() < 1e-4,
            "{}",
            m.fam_solid_fraction
        );
        // Mass-weighted mean fine diameter: (13 x 1.77 + 11 x 0.89 + 11 x 0.45) / 35 mm.
        let d = (13.0 * 1.77 + 11.0 * 0.89 + 11.0 * 0.45) / 35.0 * 1e-3;
        assert!(rel(m.fine_diameter_m, d) < 1e-12, "{}", m.fine_diameter_m);
        let mass: f64 = m.classes.iter().map(|c| c.mass_fraction).sum();
        let num: f64 = m.classes.iter().map(|c| c.number_fraction).sum();
        assert!((mass - 1.0).abs() < 1e-12 && (num - 1.0).abs() < 1e-12);
        assert_eq!(m.classes.len(), 4);
    }

    /// One class of equal spheres, radius R: the thin film is t0 = V_FAM R / (3 V_coarse)
    /// and the exact shell solves (1 + t/R)^3 = 1 + V_FAM / V_coarse; h_max = 2 t, the
    /// walls t, h_min = d_fine / 10.
    #[test]
    fn coating_shell_of_monosized_coarse_is_exact() {
        let mut mix = design();
        mix.sieves_m = vec![5e-3, 4.999999e-3, 1e-3, 0.1e-3];
        mix.passing_percent = vec![100.0, 60.0, 40.0, 10.0];
        mix.coarse_min_m = 4.999999e-3;
        mix.mastic_max_m = 0.1e-3;
        let m = mix.summary().unwrap();
        let r = 0.25 * (5e-3 + 4.999999e-3);
        let x = m.fam_to_coarse_volume();
        let t0 = x * r / 3.0;
        assert!((m.thin_film_thickness_m / t0 - 1.0).abs() < 1e-6);
        let t = r * ((1.0 + x).cbrt() - 1.0);
        assert!(
            (m.coating_thickness_m / t - 1.0).abs() < 1e-6,
            "{} vs {t}",
            m.coating_thickness_m
        );
        assert!((m.h_max_m - 2.0 * m.coating_thickness_m).abs() < 1e-18);
        assert!((m.wall_h_max_m - m.coating_thickness_m).abs() < 1e-18);
        assert!((m.h_min_m - m.fine_diameter_m / 10.0).abs() < 1e-18);
        assert_eq!(m.counts(1.0, 2650.0).len(), 1);
    }

    /// The default mix: the exact shell is 0.88 mm where the thin film says 1.24 mm (issue
    /// 39); the paper's other reading takes the mean coarse diameter.
    #[test]
    fn coating_shell_of_the_default_mix() {
        let m = design().summary().unwrap();
        assert!(
            (m.thin_film_thickness_m - 1.24e-3).abs() < 0.01e-3,
            "{}",
            m.thin_film_thickness_m
        );
        assert!(
            (m.coating_thickness_m - 0.88e-3).abs() < 0.01e-3,
            "{}",
            m.coating_thickness_m
        );
        let mut paper = design();
        paper.lubrication_scales = LubricationScales::PaperMeanDiameter;
        let p = paper.summary().unwrap();
        let d = p.coarse_mean_diameter_m;
        assert_eq!((p.h_min_m, p.h_max_m, p.wall_h_max_m), (d / 10.0, d, d));
    }

    #[test]
    fn bad_gradations_are_refused_with_the_field() {
        let mut m = design();
        m.passing_percent[3] = 90.0;
        assert!(m
            .validate()
            .unwrap_err()
            .to_string()
            .contains("passing_percent[3]"));
        let mut m = design();
        m.coarse_min_m = 2.0e-3;
        assert!(m
            .validate()
            .unwrap_err()
            .to_string()
            .contains("coarse_min_m"));
        let mut m = design();
        m.binder_mass_fraction = 0.5;
        assert!(m
            .validate()
            .unwrap_err()
            .to_string()
            .contains("binder_mass_fraction"));
    }

    /// The default mix carries 1.21 m^3 of FAM per m^3 of coarse aggregate.
    #[test]
    fn fam_to_coarse_volume_of_the_default_mix() {
        let x = design().summary().unwrap().fam_to_coarse_volume();
        assert!((x - 1.21).abs() < 0.01, "{x}");
    }
}
