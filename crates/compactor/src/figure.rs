//! `DIR/compaction_curves.png`, the Fig. 7 analogue: the coarse solid fraction phi_coarse
//! against gyrations (log N) for every binder with a curve. Not %Gmm: the FAM has no volume
//! in this model (issue 39), so the curves cannot be set beside a lab's %Gmm. Redrawn only
//! when a curve or the code changed (its provenance file holds the hash of those inputs).
use anyhow::Result;
use figures::PALETTE;
use plotters::prelude::*;
use stage::sha256_bytes;
use std::path::Path;

/// The layout, in the figure's input hash (2: phi_coarse, no measured markers).
const LAYOUT: u32 = 2;

/// A simulated curve: binder name and (gyration, phi_coarse).
pub type Curve = (String, Vec<(f64, f64)>);

/// Draw (or keep, if its inputs are unchanged) `out/compaction_curves.png`.
pub fn write_curves(
    out: &Path,
    curves: &[Curve],
    curves_sha256: &crate::provenance::Hashes,
) -> Result<()> {
    if curves.is_empty() {
        return Ok(());
    }
    let inputs = serde_json::json!({
        "code_version": crate::CODE_VERSION,
        "layout": LAYOUT,
        "curves_sha256": curves_sha256,
    });
    let input_sha256 = sha256_bytes(inputs.to_string().as_bytes());
    let png = out.join("compaction_curves.png");
    let prov_path = out.join("compaction_curves.provenance.json");
    if crate::record::unchanged(&prov_path, &input_sha256, &png) {
        return Ok(());
    }
    let footer = format!("{} · curves {}", crate::CODE_VERSION, &input_sha256[..12]);
    let (mut n_max, mut lo, mut hi) = (1.0f64, f64::MAX, f64::MIN);
    for (n, phi) in curves.iter().flat_map(|c| c.1.iter().copied()) {
        n_max = n_max.max(n);
        lo = lo.min(phi);
        hi = hi.max(phi);
    }
    let pad = 0.05 * (hi - lo).max(0.005);
    figures::write_png(&png, &footer, |area| {
        let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
        let mut chart = ChartBuilder::on(area)
            .caption("Compaction curves (Fig. 7 analogue)", ("sans-serif", 22))
            .margin(figures::MARGIN_PX)
            .x_label_area_size(figures::X_LABEL_PX)
            .y_label_area_size(figures::Y_LABEL_PX)
            .build_cartesian_2d((1.0..n_max * 1.1).log_scale(), (lo - pad)..(hi + pad))
            .map_err(e)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.3}"))
            .x_desc("gyrations N")
            .y_desc("coarse solid fraction phi_coarse")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()
            .map_err(e)?;
        for (k, (name, pts)) in curves.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(e)?
                .label(format!("{name} (DEM)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        figures::draw_legend(&mut chart)
    })
    .map_err(|m| anyhow::anyhow!("writing {}: {m}", png.display()))?;
    let prov = crate::provenance::FigureProvenance {
        origin: stage::provenance::Origin::now(crate::CODE_VERSION),
        input_sha256,
        curves_sha256: Some(curves_sha256.clone()),
        summary_csv_sha256: None,
        png_sha256: stage::sha256_file(&png)?,
    };
    stage::provenance::write(&prov_path, &prov)?;
    Ok(())
}
