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
//!   bulk rate is compared with the target, and the speed is corrected only when it is off
//!   by more than [`ADAPTIVE_RATE_TOLERANCE`] *and* by more than its own noise (below), and
//!   at least [`ADAPTIVE_SETTLE_STRAIN`] after the previous correction; the transient is not
//!   allowed to end within that strain after a correction, so the measurement window never
//!   starts on a kicked packing. This is what reaches K = 1, where the packing dilates for
//!   several units of strain after the nominal transient.
//!
//! Control version 2 ([`ADAPTIVE_CONTROL_VERSION`]). Version 1 judged each 0.5-strain window
//! alone against the 10 % tolerance. At low K the bulk rate is noisy: sampled every 0.01
//! of strain its scatter is 19-25 % of the mean at K <= 1e-6, and the block error of a
//! window's mean plateaus at blocks of about 0.1 strain (measured on the committed
//! measurement windows of results/validation/fine_lowk/: 3-7 % per unit of strain), so one
//! half-unit window's mean carries ~7 % of noise and two windows differ by ~10 % from noise
//! alone. Version 1 then chased it: at K = 1e-8 (r01_km8) the rate/target gain read 0.113,
//! 0.135, 0.149, 0.107, 0.146 per 1e-4 m/s of wall speed in five successive judgements,
//! each a correction, and the transient ran to its limit. Version 2 judges the mean of the
//! settled samples at the current speed over up to the last unit of strain
//! ([`ADAPTIVE_HORIZON_SAMPLES`]), and corrects only when that mean is off the target by
//! more than the 95 % Student t bound of its block error ([`ADAPTIVE_BLOCK_SAMPLES`]). A
//! rate more than 10 % off but within its noise holds the transient and is judged again, on
//! more samples, a window later; a full horizon decides by its mean alone. (Without the
//! hold, the first version 2 let the K = 1e-6, J/I^2 = 10 point start measuring at 1.19x
//! its target rate after one window.)
//! It also reads the settle strain with a slack ([`ADAPTIVE_SETTLE_SLACK`]): window ends
//! fall on the first step past them, so "1.0 strain since the correction" read
//! 0.99999... and version 1 waited a further 0.5.

use crate::config::{FineConfig, ResolvedPoint};
use crate::measure::{block_stats, t975};

/// Strain between two corrections of the nominal transient.
pub const CONTROL_STRAIN: f64 = 0.1;
/// Strain between two bulk-rate samples of the control (ten per CONTROL_STRAIN).
pub const CONTROL_SAMPLE_STRAIN: f64 = 0.1 * CONTROL_STRAIN;
/// Adaptive stage: a bulk rate within this fraction of the target is left alone (K then
/// misses its target by at most ~10-20 %, a fraction of the sweep's half-decade spacing;
/// the row records the K measured, which is what the fit uses).
pub const ADAPTIVE_RATE_TOLERANCE: f64 = 0.1;
/// Adaptive stage: strain after a correction before the next one and before the transient
/// may end: the transient rules look back one unit of strain (transient::TRANSIENT_WALL_IMBALANCE).
pub const ADAPTIVE_SETTLE_STRAIN: f64 = 1.0;
/// Slack of the settle test (see the module notes): far below a window (0.5), far above
/// one step's strain (~1e-6).
pub const ADAPTIVE_SETTLE_SLACK: f64 = 0.01;
/// Version of the adaptive stage's rules, part of the input hash of adaptive points only
/// (sweep::input_hash), so that changing them reruns those points and no others.
pub const ADAPTIVE_CONTROL_VERSION: u32 = 2;

/// Adaptive stage: bulk-rate samples per block of the block error: 0.1 of strain at one
/// sample per 0.01, where the block error of the rate plateaus at low K (module notes).
pub const ADAPTIVE_BLOCK_SAMPLES: usize = 10;
/// Adaptive stage: fewest blocks a correction is judged on (0.4 of strain). A window
/// restart comes with a single sample, which is noise; the nominal stage leaves at most 8.
pub const ADAPTIVE_MIN_BLOCKS: usize = 4;
/// Adaptive stage: the judgement reads at most the last this many samples (one unit of
/// strain), so that a packing still dilating (at K ~ 1) is judged on its recent rate.
pub const ADAPTIVE_HORIZON_SAMPLES: usize = 100;

/// Whether the adaptive stage steers this point: an (I, J) target in a config with
/// `rate_control_adaptive` (the driver's switch, and what decides whether the stage's
/// version enters the point's input hash).
pub fn steers_adaptively(cfg: &FineConfig, p: &ResolvedPoint) -> bool {
    cfg.rate_control_adaptive && p.target_inertial_number.is_some()
}

/// The wall speed after one correction: v scaled by (target / measured)^0.7 (damped: the
/// gap and the slip respond to the speed), by at most 2x either way per correction and to
/// [0.5, 3] x the nominal speed in total (where the walls slip outright, at high I, a
/// faster wall only slips more).
pub fn corrected_speed(v: f64, nominal: f64, target: f64, measured: f64) -> f64 {
    (v * (target / measured).powf(0.7).clamp(0.5, 2.0)).clamp(0.5 * nominal, 3.0 * nominal)
}

/// The bulk rate the adaptive stage judges: mean and block error (1/s) over `blocks`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateEstimate {
    pub rate: f64,
    pub rate_stderr: f64,
    pub blocks: usize,
}

impl RateEstimate {
    /// "(0.86 +- 0.01) x the target over the last 0.50 strain", for the driver's notes.
    pub fn relative_to(&self, target: f64) -> String {
        let strain = (self.blocks * ADAPTIVE_BLOCK_SAMPLES) as f64 * CONTROL_SAMPLE_STRAIN;
        format!(
            "({:.2} +- {:.2}) x the target over the last {strain:.2} strain",
            self.rate / target,
            self.rate_stderr / target
        )
    }
}

/// What the adaptive stage makes of the bulk rates at the end of a transient window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Judgement {
    /// Fewer than [`ADAPTIVE_MIN_BLOCKS`] blocks, a rate that is not positive, or a speed
    /// already at its bound: nothing to do, and no reason to hold the transient.
    Unjudged,
    /// Within the tolerance of the target.
    OnTarget(RateEstimate),
    /// More than the tolerance off but within its own noise, on fewer samples than the
    /// horizon: the transient is held, and the rate judged again on more samples.
    Uncertain(RateEstimate),
    /// More than the tolerance off, and beyond its noise (or on a full horizon): correct.
    Correct { v_wall: f64, estimate: RateEstimate },
}

/// The adaptive stage's judgement at the end of a transient window, on `rates`, the bulk
/// rates sampled at the current speed since the packing settled (only the newest
/// [`ADAPTIVE_HORIZON_SAMPLES`], in whole blocks, are read). A rate more than the tolerance
/// off is corrected when the 95 % t bound of its block error excludes the target, or when a
/// full horizon says so by its mean alone (its error is then ~5 % at low K: deciding is
/// better than holding the transient for ever).
pub fn adaptive_judgement(v: f64, nominal: f64, target: f64, rates: &[f64]) -> Judgement {
    let recent = &rates[rates.len().saturating_sub(ADAPTIVE_HORIZON_SAMPLES)..];
    let blocks = recent.len() / ADAPTIVE_BLOCK_SAMPLES;
    if blocks < ADAPTIVE_MIN_BLOCKS {
        return Judgement::Unjudged;
    }
    // Whole blocks only, the newest ones.
    let used = &recent[recent.len() - blocks * ADAPTIVE_BLOCK_SAMPLES..];
    let (rate, rate_stderr, _) = block_stats(used, blocks);
    let estimate = RateEstimate {
        rate,
        rate_stderr,
        blocks,
    };
    if rate.is_nan() || rate <= 0.0 {
        return Judgement::Unjudged;
    }
    if (rate / target - 1.0).abs() <= ADAPTIVE_RATE_TOLERANCE {
        return Judgement::OnTarget(estimate);
    }
    let full = blocks * ADAPTIVE_BLOCK_SAMPLES >= ADAPTIVE_HORIZON_SAMPLES;
    if !full && (rate - target).abs() <= t975(blocks - 1) * rate_stderr {
        return Judgement::Uncertain(estimate);
    }
    let next = corrected_speed(v, nominal, target, rate);
    if next == v {
        return Judgement::Unjudged;
    }
    Judgement::Correct {
        v_wall: next,
        estimate,
    }
}

/// Whether the packing has settled `since` strain after the last correction (with the slack).
pub fn settled(since: f64) -> bool {
    since + ADAPTIVE_SETTLE_SLACK >= ADAPTIVE_SETTLE_STRAIN
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `blocks` blocks of ADAPTIVE_BLOCK_SAMPLES samples, block k all at `means[k]`.
    fn in_blocks(means: &[f64]) -> Vec<f64> {
        means
            .iter()
            .flat_map(|&m| [m; ADAPTIVE_BLOCK_SAMPLES])
            .collect()
    }

    fn speed(j: Judgement) -> Option<f64> {
        match j {
            Judgement::Correct { v_wall, .. } => Some(v_wall),
            _ => None,
        }
    }

    fn judge(rates: &[f64]) -> Judgement {
        adaptive_judgement(1.0, 1.0, 1.0, rates)
    }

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
        // Enough blocks, so that the block minimum is not what decides.
        let within = in_blocks(&[0.95, 1.05, 0.99, 1.0, 1.02, 0.98]);
        assert!(matches!(judge(&within), Judgement::OnTarget(e) if e.blocks == 6));
        assert_eq!(judge(&[0.0; 60]), Judgement::Unjudged);
        // At the bound the speed cannot move: no correction, so no kick and no hold.
        assert_eq!(
            adaptive_judgement(3.0, 1.0, 2.0, &[0.5; 60]),
            Judgement::Unjudged
        );
    }

    #[test]
    fn too_few_blocks_are_not_judged() {
        let n = ADAPTIVE_MIN_BLOCKS * ADAPTIVE_BLOCK_SAMPLES;
        assert_eq!(judge(&[]), Judgement::Unjudged);
        assert_eq!(judge(&vec![0.5; n - 1]), Judgement::Unjudged);
        assert!(speed(judge(&vec![0.5; n])).is_some());
    }

    #[test]
    fn the_adaptive_stage_corrects_a_rate_off_by_more_than_tolerance() {
        let Judgement::Correct { v_wall, estimate } = judge(&[0.5; 50]) else {
            panic!("a correction")
        };
        assert!((v_wall - 2f64.powf(0.7)).abs() < 1e-12);
        assert_eq!((estimate.rate, estimate.rate_stderr), (0.5, 0.0));
        assert!(speed(judge(&[1.2; 50])).is_some_and(|v| v < 1.0));
    }

    #[test]
    fn a_deviation_within_the_rates_own_noise_holds_for_more_samples() {
        // Mean 0.8 (20 % off, twice the tolerance) in both; block error 0.13 in the first
        // (the 95 % bound, t(3) = 3.18 times it, covers the 0.2), 0.004 in the second.
        let noisy = in_blocks(&[0.5, 1.1, 0.9, 0.7]);
        assert!(matches!(judge(&noisy), Judgement::Uncertain(e) if e.blocks == 4));
        let quiet = in_blocks(&[0.79, 0.81, 0.8, 0.8]);
        assert!(speed(judge(&quiet)).is_some());
        // A full horizon decides by its mean: the same noise over 10 blocks is corrected
        // whatever its error (here 0.068, t(9) = 2.26: resolved anyway).
        let long = in_blocks(&[0.5, 1.1, 0.9, 0.7].repeat(10));
        assert!(speed(judge(&long)).is_some());
        let wild = in_blocks(&[0.1, 1.5].repeat(5));
        assert!(speed(judge(&wild)).is_some());
        assert!(matches!(judge(&wild[10..]), Judgement::Uncertain(_)));
    }

    #[test]
    fn only_the_last_unit_of_strain_is_judged() {
        let on_target = vec![1.0; ADAPTIVE_HORIZON_SAMPLES];
        let off = vec![0.5; ADAPTIVE_HORIZON_SAMPLES];
        let settled_back = [off.clone(), on_target.clone()].concat();
        assert!(matches!(judge(&settled_back), Judgement::OnTarget(_)));
        assert!(speed(judge(&[on_target, off].concat())).is_some());
        // Whole blocks only, the newest: a stray old sample does not shift the blocks.
        let mut rates = vec![9.0];
        rates.extend(in_blocks(&[1.0; 5]));
        assert!(matches!(judge(&rates), Judgement::OnTarget(e) if e.rate == 1.0));
    }

    #[test]
    fn a_window_end_one_unit_after_a_correction_counts_as_settled() {
        // Window ends fall on the first step past them: 1.0 reads 1 - 1e-9 or so.
        assert!(settled(1.0 - 1e-9));
        assert!(settled(1.5));
        assert!(!settled(0.5 + 1e-9));
        assert!(!settled(0.98));
    }
}
