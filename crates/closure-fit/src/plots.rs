//! PNG figures of a fit (plotters, bitmap backend, a shipped DejaVu Sans through ab_glyph so
//! no system font library is needed):
//! - `fig5_mu_eff_vs_k.png`: mu_eff against K (log-log), error bars, Eq. 8 fit (paper Fig. 5);
//! - `fig5_phi_vs_k.png`: phi against K (log K), error bars, Eq. 9 fit (paper Fig. 5);
//! - `fig6_mu_over_k_vs_phi.png`: mu_eff / K against phi (log y), Eq. 10 fit (paper Fig. 6).
//!
//! Points are coloured by their ratio J / I^2 (the families whose collapse on K the figures
//! test). Each figure carries a provenance footer (code version, closure hash, a, seed).
use crate::fit::Outcome;
use crate::sweep_data::{DataPoint, SweepData};
use crate::{FitError, Result};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use std::path::Path;

use figures::PALETTE;

/// Families of points by J / I^2, rounded to the nearest half decade; dry points (J = 0)
/// form their own family. Returns (label, indices) in a fixed order.
fn families(points: &[DataPoint]) -> Vec<(String, Vec<usize>)> {
    let mut keys: Vec<(i64, Vec<usize>)> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let key = if p.viscous_number == 0.0 {
            i64::MIN
        } else {
            (2.0 * p.ratio().log10()).round() as i64
        };
        match keys.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(i),
            None => keys.push((key, vec![i])),
        }
    }
    keys.sort_by_key(|(k, _)| *k);
    keys.into_iter()
        .map(|(k, v)| {
            let label = if k == i64::MIN {
                "dry (J = 0)".to_string()
            } else {
                format!("J/I² ≈ {:.3}", 10f64.powf(k as f64 / 2.0))
            };
            (label, v)
        })
        .collect()
}

fn io(path: &Path, e: impl std::fmt::Display) -> FitError {
    FitError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// (x, y, y_low, y_high) of one point.
type Marker = (f64, f64, f64, f64);
/// A labelled family of markers.
type Family = (String, Vec<Marker>);

struct Series {
    points: Vec<Family>,
    curve: Vec<(f64, f64)>,
    curve_label: String,
}

fn padded_log(lo: f64, hi: f64) -> std::ops::Range<f64> {
    (lo / 1.5)..(hi * 1.5)
}

fn padded_lin(lo: f64, hi: f64) -> std::ops::Range<f64> {
    let pad = 0.08 * (hi - lo).max(1e-6);
    (lo - pad)..(hi + pad)
}

#[allow(clippy::too_many_arguments)]
fn draw<X, Y>(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    x: X,
    y: Y,
    s: &Series,
    footer: &str,
) -> Result<()>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    figures::write_png(path, footer, |main| {
        let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
        let mut chart = ChartBuilder::on(main)
            .caption(title, ("sans-serif", 22))
            .margin(figures::MARGIN_PX)
            .x_label_area_size(figures::X_LABEL_PX)
            .y_label_area_size(figures::Y_LABEL_PX)
            .build_cartesian_2d(x, y)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&figures::tick_label)
            .y_label_formatter(&figures::tick_label)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()
            .map_err(e)?;
        chart
            .draw_series(LineSeries::new(
                s.curve.iter().copied(),
                BLACK.stroke_width(2),
            ))
            .map_err(e)?
            .label(s.curve_label.as_str())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        for (k, (label, pts)) in s.points.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            chart
                .draw_series(pts.iter().map(|&(x, y, lo, hi)| {
                    ErrorBar::new_vertical(x, lo, y, hi, c.stroke_width(1), 6)
                }))
                .map_err(e)?;
            chart
                .draw_series(
                    pts.iter()
                        .map(|&(x, y, _, _)| Circle::new((x, y), 4, c.filled())),
                )
                .map_err(e)?
                .label(label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
        }
        // Every marker, error-bar end and curve sample, so the legend sits where none is.
        let labels: Vec<&str> = std::iter::once(s.curve_label.as_str())
            .chain(s.points.iter().map(|(label, _)| label.as_str()))
            .collect();
        let data: Vec<(f64, f64)> = s
            .curve
            .iter()
            .copied()
            .chain(s.points.iter().flat_map(|(_, pts)| {
                pts.iter()
                    .flat_map(|&(x, y, lo, hi)| [(x, y), (x, lo), (x, hi)])
            }))
            .collect();
        figures::draw_legend_clear_of(&mut chart, &labels, &data)
    })
    .map_err(|m| io(path, m))
}

fn log_grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    let (a, b) = (lo.ln(), hi.ln());
    (0..=n).map(move |i| (a + (b - a) * i as f64 / n as f64).exp())
}

fn bounds(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)))
}

/// The figures' layout, in the fit's input hash, so that figures drawn by an older layout
/// are redrawn (the fit with them) when `--plots` is given (2: the legend in the corner
/// that covers the fewest data).
pub const LAYOUT: u32 = 2;

/// The files [`write_plots`] writes.
pub const FILES: [&str; 3] = [
    "fig5_mu_eff_vs_k.png",
    "fig5_phi_vs_k.png",
    "fig6_mu_over_k_vs_phi.png",
];

/// Write the three figures into `dir` (created if missing).
pub fn write_plots(dir: &Path, data: &SweepData, o: &Outcome, footer: &str) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let p = &o.params;
    let pts = &data.points;
    let fam = families(pts);
    let (k_lo, k_hi) = bounds(pts.iter().map(|d| d.k(p.a)));
    let k_range = padded_log(k_lo, k_hi);
    let grid: Vec<f64> = log_grid(k_range.start, k_range.end, 200).collect();
    let per = |f: &dyn Fn(&DataPoint) -> Marker| -> Vec<Family> {
        fam.iter()
            .map(|(l, idx)| (l.clone(), idx.iter().map(|&i| f(&pts[i])).collect()))
            .collect()
    };
    // Fig. 5, mu_eff.
    let mu = Series {
        points: per(&|d| {
            let k = d.k(p.a);
            (
                k,
                d.mu_eff,
                (d.mu_eff - d.mu_eff_stderr).max(d.mu_eff * 0.05),
                d.mu_eff + d.mu_eff_stderr,
            )
        }),
        curve: grid.iter().map(|&k| (k, p.mu_eff(k))).collect(),
        curve_label: format!(
            "Eq. 8: mu_1 = {:.3}, mu_2 = {:.3}, K_0 = {:.3e}",
            p.mu_1, p.mu_2, p.k_0
        ),
    };
    let (m_lo, m_hi) = bounds(
        mu.points
            .iter()
            .flat_map(|f| f.1.iter().flat_map(|q| [q.2, q.3]))
            .chain(mu.curve.iter().map(|c| c.1)),
    );
    draw(
        &dir.join(FILES[0]),
        "Effective friction against K (paper Fig. 5)",
        "K = J + a I²  (-)",
        "mu_eff = tau / sigma  (-)",
        k_range.clone().log_scale(),
        (m_lo / 1.2..m_hi * 1.2)
            .log_scale()
            .with_key_points(figures::log_ticks(m_lo / 1.2, m_hi * 1.2)),
        &mu,
        footer,
    )?;
    // Fig. 5, phi.
    let phi = Series {
        points: per(&|d| (d.k(p.a), d.phi, d.phi - d.phi_stderr, d.phi + d.phi_stderr)),
        curve: grid.iter().map(|&k| (k, p.phi_of_k(k))).collect(),
        curve_label: format!("Eq. 9: phi_m = {:.4}, b = {:.3}", p.phi_m, p.b),
    };
    let (f_lo, f_hi) = bounds(
        phi.points
            .iter()
            .flat_map(|f| f.1.iter().flat_map(|q| [q.2, q.3]))
            .chain(phi.curve.iter().map(|c| c.1)),
    );
    draw(
        &dir.join(FILES[1]),
        "Solid fraction against K (paper Fig. 5)",
        "K = J + a I²  (-)",
        "phi  (-)",
        k_range.log_scale(),
        padded_lin(f_lo, f_hi),
        &phi,
        footer,
    )?;
    // Fig. 6: mu_eff / K against phi.
    let ratio = Series {
        points: per(&|d| {
            let k = d.k(p.a);
            let f = d.mu_eff / k;
            let rel = d.mu_eff_stderr / d.mu_eff;
            (d.phi, f, f * (1.0 - rel).max(0.05), f * (1.0 + rel))
        }),
        curve: {
            let (lo, _) = bounds(pts.iter().map(|d| d.phi));
            let hi = p.phi_m - 1e-4 * p.phi_m;
            (0..=200)
                .map(|i| lo + (hi - lo) * i as f64 / 200.0)
                .filter_map(|x| p.f_of_phi(x).ok().map(|y| (x, y)))
                .collect()
        },
        curve_label: format!("Eq. 10: (phi_m - phi)^-{:.3} / {:.3}", p.n, p.big_a),
    };
    let (x_lo, x_hi) = bounds(pts.iter().map(|d| d.phi).chain([p.phi_m]));
    let (r_lo, r_hi) = bounds(
        ratio
            .points
            .iter()
            .flat_map(|f| f.1.iter().flat_map(|q| [q.2, q.3])),
    );
    draw(
        &dir.join(FILES[2]),
        "mu_eff / K against phi (paper Fig. 6)",
        "phi  (-)",
        "mu_eff / K  (-)",
        padded_lin(x_lo, x_hi),
        padded_log(r_lo, r_hi).log_scale(),
        &ratio,
        footer,
    )
}
