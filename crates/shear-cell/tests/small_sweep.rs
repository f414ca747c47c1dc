//! A small sweep end to end: columns, K = J + a I^2 per row, the expected trends between a
//! low-K and a high-K point, skip-on-rerun, and bad input refused before any simulation.
use shear_cell::sweep::{run_sweep, SweepOptions};

const SMALL: &str = r#"
[fine]
name = "small"
particle_count = 300
gap_diameters = 10.0
transient_strain = 0.5
measure_strain = 2.0
blocks = 4

[[fine.target]]
id = "low_k"
inertial_number = 0.01
viscous_number = 0.0

[[fine.target]]
id = "high_k"
inertial_number = 0.15
viscous_number = 0.0
"#;

#[test]
fn small_sweep_columns_trends_and_skip() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("pipeline.toml");
    std::fs::write(&cfg, SMALL).unwrap();
    let out = tmp.path().join("out");
    let rows = run_sweep(&cfg, &SweepOptions::quiet(&out)).unwrap();
    assert_eq!(rows.len(), 2);
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for c in [
        "point_id",
        "eta_fl_pa_s",
        "sigma_pa",
        "v_wall_m_s",
        "shear_rate_1_s",
        "inertial_number",
        "viscous_number",
        "k_number",
        "mu_eff",
        "mu_eff_stderr",
        "phi",
        "phi_stderr",
        "strain",
        "steady",
        "steps",
        "wall_s",
        "youngs_modulus_pa",
        "stiffness_number",
        "transient_strain_used",
        "tau_wall_imbalance",
        "sigma_wall_imbalance",
        "phi_drift",
    ] {
        assert!(header.contains(&c), "sweep.csv lacks {c}");
    }
    for r in &rows {
        let k = r.viscous_number + r.a_coefficient * r.inertial_number.powi(2);
        assert!(
            (r.k_number / k - 1.0).abs() < 1e-12,
            "K = J + a I^2 for {}",
            r.point_id
        );
        // The bulk shear rate comes from the velocity profile, not v_wall / gap: at high I
        // the rough walls slip and the bulk rate falls below the nominal one (see README).
        let nominal = r.v_wall_m_s / (10.0 * r.diameter_mean_m);
        assert!(
            r.shear_rate_1_s > 0.0,
            "{}: rate {}",
            r.point_id,
            r.shear_rate_1_s
        );
        eprintln!(
            "{}: bulk rate / nominal v_wall/(10 d) = {:.3}",
            r.point_id,
            r.shear_rate_1_s / nominal
        );
        assert!(r.mu_eff_stderr > 0.0 && r.phi_stderr > 0.0);
        for f in ["timeseries.csv", "profiles.csv", "scene.toml", "row.json"] {
            assert!(
                out.join("points").join(&r.point_id).join(f).exists(),
                "{} lacks {f}",
                r.point_id
            );
        }
        eprintln!(
            "{}: I {:.4e} mu_eff {:.4} +- {:.4} phi {:.4} +- {:.4} steady {}",
            r.point_id, r.inertial_number, r.mu_eff, r.mu_eff_stderr, r.phi, r.phi_stderr, r.steady
        );
        eprintln!(
            "{}: bulk tensor tau {:.3} Pa sigma {:.3} Pa mu {:.4}; walls sigma {:.3} Pa",
            r.point_id, r.tau_bulk_pa, r.sigma_bulk_pa, r.mu_eff_bulk, r.sigma_measured_pa
        );
        // Cross-check: the bulk stress tensor carries the wall stresses (quasi-static point,
        // within 5 %: the tensor of a 300-sphere slab fluctuates; measured 1 %).
        if r.point_id == "low_k" {
            assert!(
                (r.sigma_bulk_pa / r.sigma_measured_pa - 1.0).abs() < 0.05,
                "bulk sigma {} vs walls {}",
                r.sigma_bulk_pa,
                r.sigma_measured_pa
            );
            assert!(
                (r.mu_eff_bulk / r.mu_eff - 1.0).abs() < 0.05,
                "bulk mu {} vs walls {}",
                r.mu_eff_bulk,
                r.mu_eff
            );
        }
    }
    let (lo, hi) = (&rows[0], &rows[1]);
    // mu(I) rises and phi(I) falls with the inertial number (GDR MiDi 2004; Eqs. 8-9).
    assert!(
        hi.mu_eff > lo.mu_eff + 2.0 * (hi.mu_eff_stderr + lo.mu_eff_stderr),
        "mu_eff {} -> {}",
        lo.mu_eff,
        hi.mu_eff
    );
    assert!(
        hi.phi < lo.phi - 2.0 * (hi.phi_stderr + lo.phi_stderr),
        "phi {} -> {}",
        lo.phi,
        hi.phi
    );
    assert!(out.join("provenance.json").exists());
    // A rerun with nothing changed runs nothing and gives the same rows.
    let again = run_sweep(&cfg, &SweepOptions::quiet(&out)).unwrap();
    assert_eq!(again, rows);
    // A point added to the config: --assemble-only gathers the two finished points and
    // runs nothing (the new point has no folder, the sweep.csv still has two rows).
    let more = format!(
        "{SMALL}\n[[fine.target]]\nid = \"added\"\ninertial_number = 0.05\nviscous_number = 0.0\n"
    );
    std::fs::write(&cfg, more).unwrap();
    let o = SweepOptions {
        assemble_only: true,
        ..SweepOptions::quiet(&out)
    };
    assert_eq!(run_sweep(&cfg, &o).unwrap(), rows);
    assert!(!out.join("points/added/row.json").exists());
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(
        text.lines().count(),
        3,
        "a header and the two finished rows"
    );
}

#[test]
fn bad_sweeps_are_refused_before_running() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            SMALL.replace(
                "viscous_number = 0.0\n\n[[fine.target]]",
                "viscous_number = 0.0\nsigma_pa = -5.0\n\n[[fine.target]]",
            ),
            "sigma_pa",
        ),
        (
            SMALL.replace("blocks = 4", "blocks = 4\nbogus = 1"),
            "unknown field `bogus`",
        ),
        (
            SMALL.split("[[fine.target]]").next().unwrap().to_string(),
            "sweep is empty",
        ),
        (
            SMALL.replace("blocks = 4", "blocks = 4\ntarget_sigma_pa = 1.0e7"),
            "cannot be reached",
        ),
        (
            SMALL.replace("particle_count = 300", "particle_count = 60"),
            "periodic length",
        ),
        (
            SMALL.replace(
                "blocks = 4",
                "blocks = 4\nmax_transient_strain = 0.5\nrate_control_adaptive = true",
            ),
            "fine.rate_control_adaptive = true needs an adaptive transient",
        ),
    ];
    for (text, expect) in cases {
        let cfg = tmp.path().join("bad.toml");
        std::fs::write(&cfg, &text).unwrap();
        let out = tmp.path().join("bad_out");
        let err = format!(
            "{:#}",
            run_sweep(&cfg, &SweepOptions::quiet(&out)).unwrap_err()
        );
        assert!(err.contains(expect), "`{err}` does not mention `{expect}`");
        assert!(
            !out.exists(),
            "a refused sweep created its folder ({expect})"
        );
    }
}

/// A point killed mid-run resumes from its checkpoint and ends bit-identical to an
/// uninterrupted run (all but the wall-clock column).
#[test]
fn killed_point_resumes_from_its_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("pipeline.toml");
    let text = SMALL
        .split("[[fine.target]]\nid = \"high_k\"")
        .next()
        .unwrap()
        .to_string();
    std::fs::write(&cfg, &text).unwrap();
    let whole = tmp.path().join("whole");
    let cut = tmp.path().join("cut");
    let mut a = run_sweep(&cfg, &SweepOptions::quiet(&whole)).unwrap();
    let steps = a[0].steps;
    for stop in [steps / 3, steps / 3] {
        let o = SweepOptions {
            checkpoint_every_steps: Some(1000),
            stop_after_steps: Some(stop),
            ..SweepOptions::quiet(&cut)
        };
        assert!(
            run_sweep(&cfg, &o).unwrap().is_empty(),
            "stopped runs finish no point"
        );
        assert!(cut.join("points/low_k/checkpoint.bin").exists());
    }
    let mut b = run_sweep(
        &cfg,
        &SweepOptions {
            checkpoint_every_steps: Some(1000),
            ..SweepOptions::quiet(&cut)
        },
    )
    .unwrap();
    assert!(
        !cut.join("points/low_k/checkpoint.bin").exists(),
        "a finished point drops its checkpoint"
    );
    a[0].wall_s = 0.0;
    b[0].wall_s = 0.0;
    assert_eq!(a, b);
    for f in ["timeseries.csv", "profiles.csv"] {
        let x = std::fs::read(whole.join("points/low_k").join(f)).unwrap();
        let y = std::fs::read(cut.join("points/low_k").join(f)).unwrap();
        assert!(x == y, "{f} differs after resume");
    }
}
