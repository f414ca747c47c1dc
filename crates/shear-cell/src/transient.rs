//! The adaptive transient's rule (`fine.max_transient_strain`): whether the packing is still
//! changing at the end of a transient window, and why (the reason is printed on long runs).
use serde::{Deserialize, Serialize};

/// Adaptive transient (`max_transient_strain`): phi and the two walls' stresses are probed
/// every PHI_PROBE_STRAIN; the transient is extended by TRANSIENT_EXTENSION while either
/// - the mean phi of its last 0.25 strain and of the 0.25 before differ by more than
///   TRANSIENT_PHI_DRIFT (a drift of 0.008 per unit strain; steady points scatter by about
///   5e-4): the packing still dilates or compacts; or
/// - over its last unit of strain, the mean top-minus-bottom wall stress (normal, or shear)
///   exceeds TRANSIENT_WALL_IMBALANCE of the mean stress: the packing's momentum is still
///   changing. At I ~ 0.4 the packing's centre of mass sloshes between the walls for a
///   strain of about 8 after the start (bottom-wall sigma 0-20 % of the top's at strain 1-3,
///   170 % at 6; measured), while in the steady state the one-strain means scatter by up to
///   18 %; hence 25 %.
pub const PHI_PROBE_STRAIN: f64 = 0.025;
pub const TRANSIENT_PHI_DRIFT: f64 = 2e-3;
pub const TRANSIENT_WALL_IMBALANCE: f64 = 0.25;
pub const TRANSIENT_EXTENSION: f64 = 0.5;

/// One probe of the transient.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Probe {
    pub strain: f64,
    pub phi: f64,
    pub tau_pa: f64,
    pub sigma_pa: f64,
    pub tau_wall_diff_pa: f64,
    pub sigma_wall_diff_pa: f64,
}

/// Mean of `f` over the probes with strain in (lo, hi]; None when there are none.
fn probe_mean(probes: &[Probe], lo: f64, hi: f64, f: impl Fn(&Probe) -> f64) -> Option<f64> {
    let v: Vec<f64> = probes
        .iter()
        .filter(|p| p.strain > lo && p.strain <= hi)
        .map(f)
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Why the transient ending at `end` is unfinished (rules at [`TRANSIENT_PHI_DRIFT`]), or
/// None when it may end.
pub fn transient_unfinished(probes: &[Probe], end: f64) -> Option<String> {
    let hi = end + PHI_PROBE_STRAIN;
    if let (Some(a), Some(b)) = (
        probe_mean(probes, end - 0.5, end - 0.25, |p| p.phi),
        probe_mean(probes, end - 0.25, hi, |p| p.phi),
    ) {
        if (b - a).abs() > TRANSIENT_PHI_DRIFT {
            return Some(format!(
                "phi moved by {:+.4} between the last two 0.25 of strain (limit {TRANSIENT_PHI_DRIFT})",
                b - a
            ));
        }
    }
    // Only once a whole unit of strain has been probed.
    if probes
        .first()
        .is_none_or(|p| p.strain > end - 1.0 + PHI_PROBE_STRAIN)
    {
        return None;
    }
    let unbalanced = |name: &str, diff: fn(&Probe) -> f64, value: fn(&Probe) -> f64| match (
        probe_mean(probes, end - 1.0, hi, diff),
        probe_mean(probes, end - 1.0, hi, value),
    ) {
        (Some(d), Some(v)) if d.abs() > TRANSIENT_WALL_IMBALANCE * v.abs() => Some(format!(
            "top minus bottom wall {name} is {:+.0} % of the mean over the last unit of \
                 strain (limit {:.0} %)",
            100.0 * d / v,
            100.0 * TRANSIENT_WALL_IMBALANCE
        )),
        _ => None,
    };
    unbalanced("sigma", |p| p.sigma_wall_diff_pa, |p| p.sigma_pa)
        .or_else(|| unbalanced("tau", |p| p.tau_wall_diff_pa, |p| p.tau_pa))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unfinished(p: &[Probe], end: f64) -> bool {
        transient_unfinished(p, end).is_some()
    }
    fn finished(p: &[Probe], end: f64) -> bool {
        transient_unfinished(p, end).is_none()
    }

    fn probes(f: impl Fn(f64) -> Probe) -> Vec<Probe> {
        (0..=40).map(|k| f(k as f64 * PHI_PROBE_STRAIN)).collect()
    }

    fn balanced(strain: f64, phi: f64) -> Probe {
        Probe {
            strain,
            phi,
            tau_pa: 30.0,
            sigma_pa: 100.0,
            tau_wall_diff_pa: 0.0,
            sigma_wall_diff_pa: 0.0,
        }
    }

    /// +-1 alternating with the probe index.
    fn alt(s: f64) -> f64 {
        if ((s / PHI_PROBE_STRAIN).round() as i64) % 2 == 0 {
            1.0
        } else {
            -1.0
        }
    }

    #[test]
    fn drift_is_found_and_a_steady_phi_is_not() {
        // Dilating by 0.1 per unit strain (a viscous point early on): the halves differ by 0.025.
        assert!(unfinished(&probes(|s| balanced(s, 0.58 - 0.1 * s)), 1.0));
        // Steady with +-5e-4 alternating scatter.
        assert!(finished(&probes(|s| balanced(s, 0.6 + 5e-4 * alt(s))), 1.0));
        // The reason names the rule.
        let why = transient_unfinished(&probes(|s| balanced(s, 0.58 - 0.1 * s)), 1.0);
        assert!(why.is_some_and(|w| w.starts_with("phi moved by -0.0250")));
        // No probes: no decision to extend.
        assert!(finished(&[], 1.0));
    }

    #[test]
    fn sloshing_is_found_and_balanced_noise_is_not() {
        // Bottom wall at 60 % of the top's (mean sigma 80, diff 40): unfinished.
        let slosh = probes(|s| Probe {
            sigma_pa: 80.0,
            sigma_wall_diff_pa: 40.0,
            ..balanced(s, 0.4)
        });
        assert!(unfinished(&slosh, 1.0));
        // A 10 % shear imbalance is within the rule; 40 % is not.
        let shear = |x: f64| {
            probes(move |s| Probe {
                tau_wall_diff_pa: x * 30.0,
                ..balanced(s, 0.4)
            })
        };
        assert!(finished(&shear(0.1), 1.0));
        assert!(unfinished(&shear(0.4), 1.0));
        let why = transient_unfinished(&slosh, 1.0).unwrap();
        assert!(
            why.starts_with("top minus bottom wall sigma is +50 %"),
            "{why}"
        );
        // Large instantaneous differences that cancel over the unit strain: finished.
        let noisy = probes(|s| Probe {
            sigma_wall_diff_pa: 80.0 * alt(s),
            ..balanced(s, 0.4)
        });
        assert!(finished(&noisy, 1.0));
        // Less than a unit of strain probed: the balance rule does not decide.
        assert!(finished(&slosh[20..], 1.0));
    }
}
