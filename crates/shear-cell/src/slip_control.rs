//! Slip control for (I, J) targets: the wall speed that makes the bulk shear rate (the
//! linear fit of the bulk velocity profile) hit the target.
//!
//! Rough walls slip, and a packing that dilates widens the gap, so the bulk shear rate falls
//! short of v_wall / gap: by 5x at I = 0.3 in a 10 d gap (slip), and by 2x at K = 0.5 in the
//! 16 d validation cell, where the gap grew from 16 to 30 d while the profile's rate stayed
//! at 95 % of v_wall / gap (dilation; results/validation/fine_highk/).
//!
//! Two stages:
//! - During the nominal `transient_strain`, every [`CONTROL_STRAIN`] the wall speed is scaled
//!   by [`corrected_speed`]. This is all a default run does: the speed is then frozen, so an
//!   adaptive extension relaxes the packing at a fixed wall speed (every correction kicks
//!   the packing: at I = 0.24, correcting every 0.1 up to a strain of 10 left the walls'
//!   shear stresses 46 % apart).
//! - With `fine.rate_control_adaptive = true`, the control also steers during the adaptive
//!   transient, gently: at the end of each transient window (every 0.5 of strain) the mean
//!   bulk rate over that window is compared with the target, and the speed is corrected
//!   only when it is off by more than [`ADAPTIVE_RATE_TOLERANCE`] and at least
//!   [`ADAPTIVE_SETTLE_STRAIN`] after the previous correction; the transient is not allowed
//!   to end within that strain after a correction, so the measurement window never starts
//!   on a kicked packing. This is what reaches K = 1, where the packing dilates for several
//!   units of strain after the nominal transient.

/// Strain between two corrections of the nominal transient.
pub const CONTROL_STRAIN: f64 = 0.1;
/// Adaptive stage: a bulk rate within this fraction of the target is left alone (K then
/// misses its target by at most ~10-20 %, a fraction of the sweep's half-decade spacing;
/// the row records the K measured, which is what the fit uses).
pub const ADAPTIVE_RATE_TOLERANCE: f64 = 0.1;
/// Adaptive stage: strain after a correction before the next one and before the transient
/// may end: the transient rules look back one unit of strain (transient::TRANSIENT_WALL_IMBALANCE).
pub const ADAPTIVE_SETTLE_STRAIN: f64 = 1.0;

/// Adaptive stage: fewest bulk-rate samples a correction is judged on. The nominal stage
/// judges each of its corrections on 8 (every 0.01 strain over the last 80 % of a
/// CONTROL_STRAIN); a window restart comes with a single sample, which is noise.
pub const ADAPTIVE_MIN_SAMPLES: usize = 8;

/// The wall speed after one correction: v scaled by (target / measured)^0.7 (damped: the
/// gap and the slip respond to the speed), by at most 2x either way per correction and to
/// [0.5, 3] x the nominal speed in total (where the walls slip outright, at high I, a
/// faster wall only slips more).
pub fn corrected_speed(v: f64, nominal: f64, target: f64, measured: f64) -> f64 {
    (v * (target / measured).powf(0.7).clamp(0.5, 2.0)).clamp(0.5 * nominal, 3.0 * nominal)
}

/// The adaptive stage's decision at the end of a transient window: the new wall speed, or
/// None when there are fewer than [`ADAPTIVE_MIN_SAMPLES`] `rates` (the bulk rates sampled
/// over the window), when their mean is within the tolerance of `target` or not positive,
/// or when the speed is already at its bound.
pub fn adaptive_correction(v: f64, nominal: f64, target: f64, rates: &[f64]) -> Option<f64> {
    if rates.len() < ADAPTIVE_MIN_SAMPLES {
        return None;
    }
    let measured = rates.iter().sum::<f64>() / rates.len() as f64;
    if measured.is_nan()
        || measured <= 0.0
        || (measured / target - 1.0).abs() <= ADAPTIVE_RATE_TOLERANCE
    {
        return None;
    }
    let next = corrected_speed(v, nominal, target, measured);
    (next != v).then_some(next)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rate_half_the_target_speeds_the_wall_up_by_2_to_the_0_7() {
        let v = corrected_speed(1.0, 1.0, 2.0, 1.0);
        assert!((v - 2f64.powf(0.7)).abs() < 1e-12);
    }

    #[test]
    fn corrections_are_bounded_per_step_and_in_total() {
        assert_eq!(corrected_speed(1.0, 1.0, 100.0, 1.0), 2.0);
        assert_eq!(corrected_speed(2.5, 1.0, 100.0, 1.0), 3.0);
        assert_eq!(corrected_speed(1.0, 1.0, 1.0, 100.0), 0.5);
    }

    #[test]
    fn the_adaptive_stage_leaves_a_rate_within_tolerance_alone() {
        // Eight samples each, so that the sample minimum is not what says None.
        let within = [0.95, 1.05, 0.99, 1.0, 1.02, 0.98, 1.0, 1.01];
        assert_eq!(adaptive_correction(1.0, 1.0, 1.0, &within), None);
        assert_eq!(adaptive_correction(1.0, 1.0, 1.0, &[0.0; 8]), None);
        // At the bound the speed cannot move: no correction, so no kick and no hold.
        assert_eq!(adaptive_correction(3.0, 1.0, 2.0, &[0.5; 8]), None);
    }

    #[test]
    fn too_few_samples_are_not_judged() {
        assert_eq!(adaptive_correction(1.0, 1.0, 1.0, &[]), None);
        let few = [0.5; ADAPTIVE_MIN_SAMPLES - 1];
        assert_eq!(adaptive_correction(1.0, 1.0, 1.0, &few), None);
        assert!(adaptive_correction(1.0, 1.0, 1.0, &[0.5; ADAPTIVE_MIN_SAMPLES]).is_some());
    }

    #[test]
    fn the_adaptive_stage_corrects_a_rate_off_by_more_than_tolerance() {
        let v = adaptive_correction(1.0, 1.0, 1.0, &[0.5; 8]).expect("a correction");
        assert!((v - 2f64.powf(0.7)).abs() < 1e-12);
        let v = adaptive_correction(1.0, 1.0, 1.0, &[1.2; 8]).expect("a correction");
        assert!(v < 1.0);
    }
}
