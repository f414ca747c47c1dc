//! The fast part of the numerical-stability matrix (issue 9) in `make test`: the extreme
//! corners of the viscosity and modulus axes at the widest size ratio, at 1 and 2 x the
//! reported time-step limit, each run for real. `stress-matrix` (in `make stress`) runs every cell into results/stress/.
use stress::matrix::{run_cell, Case, Cell, Verdict};

fn cell(case: Case, viscosity_pa_s: f64, dt_factor: f64, youngs_modulus_pa: f64) -> Cell {
    Cell {
        case,
        viscosity_pa_s,
        dt_factor,
        youngs_modulus_pa,
        size_ratio: 6.0,
        max_overlap_fraction: dem::engine::overlap_guard::DEFAULT_MAX_OVERLAP_FRACTION,
    }
}

#[test]
fn corners_end_bounded_refused_or_stopped_loudly() {
    for case in Case::ALL {
        for eta in [0.0, 10.0] {
            for e in [1e6, 29e9] {
                // At 1 MPa, a 2 x 5 m/s collision overlaps ~0.57 d under Hertz: refused when
                // built, naming the overlap guard's bound, at any time step.
                let too_soft = case == Case::FastPair && e == 1e6;
                // At the reported limit: runs bounded; or, for the soft material whose 1 m/s
                // collisions reach the overlap guard (0.25 d; up to 0.26 d measured), is
                // stopped by the guard naming it. Never a silent blow-up.
                let r = run_cell(cell(case, eta, 1.0, e));
                match &r.verdict {
                    Verdict::Refused(m) if too_soft => {
                        assert!(m.contains("above contact.max_overlap_fraction"), "{m}")
                    }
                    Verdict::Bounded if !too_soft => {}
                    Verdict::Stopped(m) if e == 1e6 && !too_soft => {
                        assert!(m.contains("contact.max_overlap_fraction"), "{m}")
                    }
                    v => panic!("at the limit: {v:?} {}", r.csv_row()),
                }
                // Twice the limit: refused before the first step, naming it.
                let r = run_cell(cell(case, eta, 2.0, e));
                let limit = if too_soft {
                    "above contact.max_overlap_fraction"
                } else {
                    "stability limit"
                };
                match &r.verdict {
                    Verdict::Refused(m) => assert!(m.contains(limit), "{m}"),
                    v => panic!("dt = 2 x limit not refused: {v:?} {}", r.csv_row()),
                }
            }
        }
    }
}
