//! `DIR/compaction_curves.png`, the Fig. 7 analogue: %Gmm against gyrations (log N) for every
//! binder with a curve, as solid lines, and the user's measured curves (optional
//! `coarse.measured_curves_csv`) as markers, a binder's measured points in its line's colour.
//! Redrawn only when a curve, the measured file or the code changed (its provenance file
//! holds the hash of those inputs).
use anyhow::{bail, Context, Result};
use dem::output::{atomic_write, sha256_bytes};
use figures::PALETTE;
use plotters::prelude::*;
use std::path::Path;

/// One measured point: `label,gyration,gmm_percent` (header required; any other columns are
/// ignored). A label equal to a binder's name is drawn in that binder's colour.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct MeasuredPoint {
    pub label: String,
    pub gyration: f64,
    pub gmm_percent: f64,
}

/// A measured-curves file as read: where, its SHA-256 (for provenance), its points.
#[derive(Debug, Clone)]
pub struct MeasuredCurves {
    pub path: std::path::PathBuf,
    pub sha256: String,
    pub points: Vec<MeasuredPoint>,
}

/// Read and check a measured-curves CSV (errors name the file, the row and the field).
pub fn read_measured(path: &Path) -> Result<MeasuredCurves> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    let mut out = Vec::new();
    for (k, row) in r.deserialize::<MeasuredPoint>().enumerate() {
        let p = row.with_context(|| {
            format!(
                "{} row {}: expected columns label,gyration,gmm_percent",
                path.display(),
                k + 2
            )
        })?;
        if !(p.gyration.is_finite() && p.gyration >= 1.0) {
            bail!(
                "{} row {}: gyration must be >= 1, got {}",
                path.display(),
                k + 2,
                p.gyration
            );
        }
        if !(p.gmm_percent.is_finite() && p.gmm_percent > 0.0 && p.gmm_percent <= 150.0) {
            bail!(
                "{} row {}: gmm_percent must be in (0, 150], got {}",
                path.display(),
                k + 2,
                p.gmm_percent
            );
        }
        out.push(p);
    }
    if out.is_empty() {
        bail!("{}: no measured points", path.display());
    }
    Ok(MeasuredCurves {
        path: path.to_path_buf(),
        sha256: sha256_bytes(&bytes),
        points: out,
    })
}

/// A simulated curve: binder name and (gyration, %Gmm).
pub type Curve = (String, Vec<(f64, f64)>);

/// Draw (or keep, if its inputs are unchanged) `out/compaction_curves.png`.
pub fn write_curves(
    out: &Path,
    curves: &[Curve],
    curves_sha256: &serde_json::Map<String, serde_json::Value>,
    measured: Option<&MeasuredCurves>,
) -> Result<()> {
    if curves.is_empty() {
        return Ok(());
    }
    let measured_sha = measured.map(|m| m.sha256.clone());
    let inputs = serde_json::json!({
        "code_version": crate::CODE_VERSION,
        "curves_sha256": curves_sha256,
        "measured_curves_sha256": measured_sha,
    });
    let input_sha256 = sha256_bytes(inputs.to_string().as_bytes());
    let png = out.join("compaction_curves.png");
    let prov_path = out.join("compaction_curves.provenance.json");
    if crate::outputs::unchanged(&prov_path, &input_sha256, &png) {
        return Ok(());
    }
    let footer = format!(
        "{} · curves {} · measured {}",
        crate::CODE_VERSION,
        &input_sha256[..12],
        measured_sha.as_deref().map(|s| &s[..12]).unwrap_or("none")
    );
    let measured_points = measured.iter().flat_map(|m| &m.points);
    let all_points = curves
        .iter()
        .flat_map(|c| c.1.iter().copied())
        .chain(measured_points.map(|p| (p.gyration, p.gmm_percent)));
    let (mut n_max, mut lo, mut hi) = (1.0f64, f64::MAX, f64::MIN);
    for (n, g) in all_points {
        n_max = n_max.max(n);
        lo = lo.min(g);
        hi = hi.max(g);
    }
    let pad = 0.05 * (hi - lo).max(0.5);
    let colour = |name: &str, k_new: &mut usize| -> RGBColor {
        match curves.iter().position(|c| c.0 == name) {
            Some(k) => PALETTE[k % PALETTE.len()],
            None => {
                *k_new += 1;
                PALETTE[(curves.len() + *k_new - 1) % PALETTE.len()]
            }
        }
    };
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
            .x_desc("gyrations N")
            .y_desc("%Gmm")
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
        if let Some(MeasuredCurves { points, .. }) = measured {
            let mut labels: Vec<&str> = Vec::new();
            for p in points {
                if !labels.contains(&p.label.as_str()) {
                    labels.push(&p.label);
                }
            }
            let mut k_new = 0;
            for label in labels {
                let c = colour(label, &mut k_new);
                chart
                    .draw_series(
                        points.iter().filter(|p| p.label == label).map(|p| {
                            TriangleMarker::new((p.gyration, p.gmm_percent), 6, c.filled())
                        }),
                    )
                    .map_err(e)?
                    .label(format!("{label} (measured)"))
                    .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, c.filled()));
            }
        }
        figures::draw_legend(&mut chart)
    })
    .map_err(|m| anyhow::anyhow!("writing {}: {m}", png.display()))?;
    let prov = serde_json::json!({
        "code_version": crate::CODE_VERSION,
        "build_commit": dem::BUILD_COMMIT,
        "input_sha256": input_sha256,
        "curves_sha256": curves_sha256,
        "measured_curves_sha256": measured_sha,
        "png_sha256": dem::output::sha256_file(&png)?,
    });
    atomic_write(&prov_path, serde_json::to_string_pretty(&prov)?.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("m.csv");
        std::fs::write(&p, text).unwrap();
        (d, p)
    }

    #[test]
    fn measured_curves_are_checked() {
        let (_d, p) = write("label,gyration,gmm_percent\ngnp_0.0,1,85.0\ngnp_0.0,10,90.5\n");
        assert_eq!(read_measured(&p).unwrap().points.len(), 2);
        let (_d, p) = write("label,gyration,gmm_percent\ngnp_0.0,0,85.0\n");
        let e = format!("{:#}", read_measured(&p).unwrap_err());
        assert!(e.contains("row 2: gyration must be >= 1"), "{e}");
        let (_d, p) = write("label,gyration,gmm_percent\ngnp_0.0,3,NaN\n");
        let e = format!("{:#}", read_measured(&p).unwrap_err());
        assert!(e.contains("gmm_percent must be in (0, 150]"), "{e}");
        let (_d, p) = write("label,n\nx,1\n");
        let e = format!("{:#}", read_measured(&p).unwrap_err());
        assert!(
            e.contains("expected columns label,gyration,gmm_percent"),
            "{e}"
        );
    }
}
