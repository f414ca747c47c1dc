//! `DIR/slope_vs_viscosity.png`: the compaction slope (phi_coarse per decade of N, with its
//! standard error as a bar) against the binder's eta_fl, one point per binder, from
//! `summary.csv`, and the least-squares line through them, with the lines of the coefficient
//! +- one standard error pivoted at the mean eta_fl (`viscosity_trend.csv`'s first row),
//! when there are three binders or more.
//! Redrawn only when the summary or the code changed (provenance beside it).
use anyhow::Result;
use figures::PALETTE;
use plotters::prelude::*;
use stage::sha256_bytes;
use std::path::Path;

/// The layout, in the figure's input hash: a committed figure drawn by an older layout is
/// redrawn (2: room above the data for the legend; 3: phi_coarse, not %Gmm).
const LAYOUT: u32 = 3;

/// One binder's slope: name, eta_fl (Pa s), slope, its standard error.
pub type SlopePoint = (String, f64, f64, f64);

/// The trend line: intercept, coefficient per Pa s, its standard error.
pub type TrendLine = (f64, f64, f64);

pub fn write_slopes(
    out: &Path,
    points: &[SlopePoint],
    line: Option<TrendLine>,
    summary_sha256: &str,
) -> Result<()> {
    if points.is_empty() {
        return Ok(());
    }
    let inputs = serde_json::json!({
        "code_version": crate::CODE_VERSION,
        "layout": LAYOUT,
        "summary_csv_sha256": summary_sha256,
        "trend_line": line.map(|(a, b, se)| [a, b, se]),
    });
    let input_sha256 = sha256_bytes(inputs.to_string().as_bytes());
    let png = out.join("slope_vs_viscosity.png");
    let prov_path = out.join("slope_vs_viscosity.provenance.json");
    if crate::record::unchanged(&prov_path, &input_sha256, &png) {
        return Ok(());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (_, x, y, se) in points {
        let se = if se.is_finite() { *se } else { 0.0 };
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(y - se);
        y1 = y1.max(y + se);
    }
    // The fitted line and, pivoted at the mean eta_fl, the lines of its coefficient +- one
    // standard error: each as its two ends over the points' eta_fl range.
    let lines: Vec<[(f64, f64); 2]> = line.map_or_else(Vec::new, |(a, b, se)| {
        let xm = points.iter().map(|p| p.1).sum::<f64>() / points.len() as f64;
        let ym = a + b * xm;
        [b, b - se, b + se]
            .iter()
            .map(|s| [(x0, ym + s * (x0 - xm)), (x1, ym + s * (x1 - xm))])
            .collect()
    });
    for (_, y) in lines.iter().flatten() {
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    let (px, py) = (0.1 * (x1 - x0).max(0.01), 0.1 * (y1 - y0).max(1e-3));
    // Room above the data for the legend: the fitted line's row and one per binder.
    let (lo, hi) = (y0 - py, y1 + py);
    let hi = figures::top_clear_of_legend(lo, hi, points.len() + usize::from(line.is_some()));
    let footer = format!(
        "{} · summary.csv sha256 {}",
        crate::CODE_VERSION,
        &summary_sha256[..12]
    );
    figures::write_png(&png, &footer, |area| {
        let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
        let mut chart = ChartBuilder::on(area)
            .caption(
                "Compaction slope against binder viscosity",
                ("sans-serif", 22),
            )
            .margin(figures::MARGIN_PX)
            .x_label_area_size(figures::X_LABEL_PX)
            .y_label_area_size(figures::Y_LABEL_PX)
            .build_cartesian_2d((x0 - px)..(x1 + px), lo..hi)
            .map_err(e)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc("binder eta_fl (Pa s)")
            .y_label_formatter(&|y| format!("{y:.4}"))
            .y_desc("slope (phi_coarse per decade of N)")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()
            .map_err(e)?;
        if let (Some((_, b, se)), [fitted, band @ ..]) = (line, lines.as_slice()) {
            let style = ShapeStyle::from(&BLACK.mix(0.6)).stroke_width(2);
            chart
                .draw_series(LineSeries::new(*fitted, style))
                .map_err(e)?
                .label(format!(
                    "least squares: {b:+.4} +- {se:.4} per decade per Pa s (thin: +- 1 s.e.)"
                ))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
            let thin = ShapeStyle::from(&BLACK.mix(0.3)).stroke_width(1);
            for ends in band {
                chart.draw_series(LineSeries::new(*ends, thin)).map_err(e)?;
            }
        }
        for (k, (name, x, y, se)) in points.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let se = if se.is_finite() { *se } else { 0.0 };
            chart
                .draw_series(std::iter::once(ErrorBar::new_vertical(
                    *x,
                    y - se,
                    *y,
                    y + se,
                    c.filled(),
                    8,
                )))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Circle::new((*x, *y), 5, c.filled())))
                .map_err(e)?
                .label(name.clone())
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        }
        figures::draw_legend(&mut chart)
    })
    .map_err(|m| anyhow::anyhow!("writing {}: {m}", png.display()))?;
    let prov = crate::provenance::FigureProvenance {
        origin: stage::provenance::Origin::now(crate::CODE_VERSION),
        input_sha256,
        curves_sha256: None,
        summary_csv_sha256: Some(summary_sha256.to_string()),
        png_sha256: stage::sha256_file(&png)?,
    };
    stage::provenance::write(&prov_path, &prov)?;
    Ok(())
}
