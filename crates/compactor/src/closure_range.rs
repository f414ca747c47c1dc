//! Is the coating inside what the closure was fitted on (issue 9, closure edge cases)?
//!
//! The closure is a regression over a sweep: its `[validity]` holds the range of K and phi
//! of the data. The coarse scale evaluates it at one point, the coating's solid fraction phi
//! and the K that Eq. 9 gives for it. Outside the data's range the regression is an
//! extrapolation, and towards phi_m one that diverges: eta_2 grows as (phi_m - phi)^-2
//! (Eq. 13) and f(phi) as (phi_m - phi)^-n (Eq. 10), so the lubrication time-step limit
//! shrinks with them. Defined behaviour: phi at or above phi_m is an error (gsr's
//! `Closure::new`); a coating outside the validity range is refused like an out-of-bounds
//! lever, unless `coarse.levers.force`, and then recorded as forced in the provenance
//! (`closure_range`), with a warning on stderr. Nothing is clamped: a clamped closure would
//! be a different model than the one the file describes.
//!
//! The shear rate needs no range: eta_1 and eta_2 are affine in gamma_dot (Eqs. 12-13),
//! finite at gamma_dot = 0 (the viscous limit f(phi) eta_fl) and growing linearly; the
//! engine sizes the time step for the viscosities at its impact speed over h_min, and its
//! speed guard stops a run whose speeds (hence shear rates) run past what that step covers.
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

/// The coating against the closure's validity range, as recorded in the provenance.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ClosureRange {
    pub coating_solid_fraction: f64,
    /// K(phi) of the coating by the inverse of Eq. 9.
    pub coating_k_number: f64,
    pub validity_phi_min_max: [f64; 2],
    pub validity_k_min_max: [f64; 2],
    pub inside: bool,
    /// Outside and run anyway under `coarse.levers.force`.
    pub forced: bool,
}

impl ClosureRange {
    /// Check `phi` against `closure`; refuses outside the range unless `force`.
    pub fn check(closure: &gsr::ClosureFile, phi: f64, force: bool) -> Result<Self> {
        let p = &closure.parameters;
        let k = p.k_of_phi(phi).map_err(|e| {
            anyhow::anyhow!("the coating's solid fraction (coarse.mix, FAM design): {e}")
        })?;
        let v = &closure.validity;
        let inside_phi = phi >= v.phi.min && phi <= v.phi.max;
        let inside_k = k >= v.k.min && k <= v.k.max;
        let mut out = Vec::new();
        if !inside_phi {
            out.push(format!(
                "the coating's solid fraction phi = {phi:.4} is outside the closure's validity.phi = {:.4} .. {:.4}",
                v.phi.min, v.phi.max
            ));
        }
        if !inside_k {
            out.push(format!(
                "its K = {k:.3e} (Eq. 9) is outside the closure's validity.k = {:.3e} .. {:.3e}",
                v.k.min, v.k.max
            ));
        }
        let inside = out.is_empty();
        if !inside {
            let what = format!(
                "{}: the closure would be extrapolated (phi_m = {})",
                out.join("; "),
                p.phi_m
            );
            if !force {
                bail!(
                    "{what}; change the mix design's FAM (coarse.mix) or the closure, \
                     or set coarse.levers.force = true (it is recorded)"
                );
            }
            eprintln!("warning: {what}; run under coarse.levers.force, recorded in the provenance as closure_range.forced");
        }
        Ok(ClosureRange {
            coating_solid_fraction: phi,
            coating_k_number: k,
            validity_phi_min_max: [v.phi.min, v.phi.max],
            validity_k_min_max: [v.k.min, v.k.max],
            inside,
            forced: !inside,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> gsr::ClosureFile {
        gsr::ClosureFile::paper_table2()
    }

    /// The default mix's coating (phi = 0.556) is inside the paper closure's range.
    #[test]
    fn default_coating_is_inside() {
        let r = ClosureRange::check(&paper(), 0.5558, false).unwrap();
        assert!(r.inside && !r.forced);
        // K(phi) inverts Eq. 9.
        let phi_back = paper().parameters.phi_of_k(r.coating_k_number);
        assert!((phi_back - 0.5558).abs() < 1e-12);
    }

    /// Towards phi_m the coating leaves the range: refused, naming the field and range;
    /// forced, it runs and says so.
    #[test]
    fn near_phi_m_is_refused_unless_forced() {
        let c = paper();
        let phi = c.parameters.phi_m * (1.0 - 1e-6);
        let e = ClosureRange::check(&c, phi, false).unwrap_err().to_string();
        assert!(
            e.contains("validity.phi") && e.contains("validity.k"),
            "{e}"
        );
        assert!(e.contains("coarse.levers.force"), "{e}");
        let r = ClosureRange::check(&c, phi, true).unwrap();
        assert!(!r.inside && r.forced);
    }

    /// At and above phi_m the closure is undefined: an error even when forced.
    #[test]
    fn at_phi_m_is_an_error() {
        let c = paper();
        for phi in [c.parameters.phi_m, 0.9, f64::NAN, 0.0] {
            let e = ClosureRange::check(&c, phi, true).unwrap_err().to_string();
            assert!(e.contains("solid fraction"), "{phi}: {e}");
        }
    }

    /// A dilute coating (K above the data) is refused too.
    #[test]
    fn dilute_coating_is_refused() {
        let e = ClosureRange::check(&paper(), 0.2, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("phi = 0.2000"), "{e}");
    }
}
