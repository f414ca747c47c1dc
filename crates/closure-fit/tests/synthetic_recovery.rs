//! The fit recovers known parameters from data drawn from the model, and its reported
//! standard errors match the scatter of the estimates over repeated seeds.
//!
//! Tolerances: over 40 seeds each parameter must fall within 2 reported standard errors of
//! the truth in at least 85 % of the seeds (95 % expected; Binomial(40, 0.95) puts 85 % at
//! about 3 of its standard deviations below), and the standard deviation of the estimates
//! must be 0.7-1.4 times the mean reported error (the sample standard deviation of 40 draws
//! has a relative error of about 11 %; the linearised error of a nonlinear fit a few % more).
//! (A single seed with all 7 parameters within 2 errors happens only 0.95^7 = 70 % of the
//! time, so coverage is the honest form of "recovers each parameter within 2 errors".)
mod common;
use closure_fit::fit;
use common::{data, rows, spec, Spec, Truth};
use gsr::closure_file::FitOptions;
use gsr::GsrParams;

const SEEDS: u64 = 40;

fn study(s: Spec, opts: FitOptions, names: &[&str]) {
    let p = GsrParams::paper_table2();
    let truth_of = |n: &str| p.named().iter().find(|x| x.1 == n).unwrap().0;
    let mut est: Vec<Vec<f64>> = vec![vec![]; names.len()];
    let mut se: Vec<Vec<f64>> = vec![vec![]; names.len()];
    for seed in 0..SEEDS {
        let o = fit::run(&data(&rows(&p, &s, seed)), &opts)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        if let Some(k0) = opts.k_0_held {
            assert_eq!((o.params.k_0, o.standard_errors.k_0), (k0, 0.0));
        }
        for (k, n) in names.iter().enumerate() {
            let v = o.params.named().iter().find(|x| x.1 == *n).unwrap().0;
            let e = o
                .standard_errors
                .named()
                .iter()
                .find(|x| x.1 == *n)
                .unwrap()
                .0;
            est[k].push(v);
            se[k].push(e);
        }
    }
    for (k, n) in names.iter().enumerate() {
        check(n, truth_of(n), &est[k], &se[k]);
    }
}

fn check(n: &str, t: f64, est: &[f64], se: &[f64]) {
    let covered = est
        .iter()
        .zip(se)
        .filter(|(v, e)| (*v - t).abs() <= 2.0 * *e)
        .count();
    let mean = est.iter().sum::<f64>() / SEEDS as f64;
    let sd = (est.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (SEEDS - 1) as f64).sqrt();
    let mean_se = se.iter().sum::<f64>() / SEEDS as f64;
    println!(
        "{n}: truth {t}, mean {mean:.5}, sd {sd:.3e}, mean se {mean_se:.3e}, ratio {:.3}, within 2 se {covered}/{SEEDS}",
        sd / mean_se
    );
    assert!(
        covered as f64 >= 0.85 * SEEDS as f64,
        "{n}: only {covered}/{SEEDS} within 2 se"
    );
    let ratio = sd / mean_se;
    assert!(
        (0.7..=1.4).contains(&ratio),
        "{n}: scatter / reported error = {ratio}"
    );
}

#[test]
fn eq8_and_eq9_recover_table2_with_honest_errors() {
    study(
        spec(Truth::Eq8Eq9),
        FitOptions::default(),
        &["mu_1", "mu_2", "k_0", "phi_m", "b"],
    );
}

/// K_0 held (`[fit] k_0_held`, the pipeline's default): data that stop at K = 1e-2, well
/// below the plateau (Eq. 8 is there a sixth of the way from mu_1 to mu_2), still give
/// mu_1 and mu_2 with honest errors when K_0 is held at its true value, and K_0 comes back
/// as held (its value, standard error 0).
#[test]
fn held_k0_recovers_mu_1_and_mu_2_below_the_plateau() {
    let p = GsrParams::paper_table2();
    let s = Spec {
        k_decades: (-5.0, -2.0),
        ..spec(Truth::Eq8Eq9)
    };
    let opts = FitOptions {
        k_0_held: Some(p.k_0),
        ..FitOptions::default()
    };
    study(s, opts, &["mu_1", "mu_2", "phi_m", "b"]);
}

/// Eq. 10 on its own (phi_m at its true value): data drawn from Eq. 9 and Eq. 10 are not
/// described by Eq. 8 (the paper's Eq. 10 with A = 26, n = 5/2 makes mu_eff fall with K
/// below K ~ 1, while Eq. 8 rises), so the three-equation run cannot be used for it.
#[test]
fn eq10_recovers_a_and_n_with_honest_errors() {
    use closure_fit::equations::Eq10;
    use closure_fit::least_squares::fit;
    let p = GsrParams::paper_table2();
    let s = spec(Truth::Eq9Eq10);
    let (mut a_est, mut a_se, mut n_est, mut n_se) = (vec![], vec![], vec![], vec![]);
    for seed in 0..SEEDS {
        let d = data(&rows(&p, &s, seed));
        let pb = Eq10 {
            phi_m: p.phi_m,
            obs: d
                .points
                .iter()
                .map(|q| {
                    let k = q.k(p.a);
                    (
                        q.phi,
                        q.phi_stderr,
                        q.mu_eff / k,
                        q.mu_eff_stderr / q.mu_eff,
                    )
                })
                .collect(),
        };
        let r = fit(&pb).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        a_est.push(r.params[0]);
        a_se.push(r.standard_errors[0]);
        n_est.push(r.params[1]);
        n_se.push(r.standard_errors[1]);
    }
    check("a_prefactor", p.big_a, &a_est, &a_se);
    check("n", p.n, &n_est, &n_se);
}

#[test]
fn collapse_recovers_a() {
    // Data made with a = 0.03 and fitted with a free: the best collapse finds it.
    let p = GsrParams::paper_table2();
    let s = spec(Truth::Eq8Eq9);
    let opts = FitOptions {
        a_mode: gsr::closure_file::AMode::Collapse,
        ..FitOptions::default()
    };
    let o = fit::run(&data(&rows(&p, &s, 3)), &opts).unwrap();
    println!("a = {} +- {}", o.params.a, o.standard_errors.a);
    assert!(o.standard_errors.a > 0.0 && o.standard_errors.a.is_finite());
    assert!(
        (o.params.a - 0.03).abs() <= 3.0 * o.standard_errors.a,
        "a = {} +- {}",
        o.params.a,
        o.standard_errors.a
    );
}

#[test]
fn fit_is_deterministic_and_bootstrap_is_seeded() {
    let p = GsrParams::paper_table2();
    let d = data(&rows(&p, &spec(Truth::Eq8Eq9), 5));
    let opts = FitOptions {
        bootstrap_samples: 30,
        seed: 9,
        ..FitOptions::default()
    };
    let a = fit::run(&d, &opts).unwrap();
    let b = fit::run(&d, &opts).unwrap();
    assert_eq!(a, b);
    let c = fit::run(&d, &FitOptions { seed: 10, ..opts }).unwrap();
    assert_eq!(a.params, c.params);
    assert_ne!(a.bootstrap, c.bootstrap);
    let bs = a.bootstrap.unwrap();
    assert!(bs.ci95_low.mu_1 <= a.params.mu_1 && a.params.mu_1 <= bs.ci95_high.mu_1);
}
