//! What every PNG figure of the pipeline shares: plotters' bitmap backend with a DejaVu Sans
//! shipped in `assets/` (through ab_glyph, so no fontconfig/freetype on the host), one
//! palette, a provenance footer under the chart, and an atomic write (a `.part.png` renamed
//! into place, so a killed run never leaves half a figure).
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

mod legend;
pub use legend::{draw_legend, draw_legend_clear_of, top_clear_of_legend};

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Colours of successive series (matplotlib's tab10 order).
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Figure size in pixels, and the height of the footer strip.
pub const SIZE: (u32, u32) = (900, 640);
const FOOTER_PX: u32 = 30;
/// The chart layout the pipeline's figures use (`ChartBuilder` margin, x- and y-label areas, and
/// the height a 22 px caption takes), so that legend room is computed from the same numbers.
pub const MARGIN_PX: u32 = 12;
pub const X_LABEL_PX: u32 = 48;
pub const Y_LABEL_PX: u32 = 72;
const CAPTION_PX: u32 = 30;
/// The plot's height in pixels: the figure less its footer, margins, caption and x labels.
pub(crate) const PLOT_PX: u32 = SIZE.1 - FOOTER_PX - 2 * MARGIN_PX - CAPTION_PX - X_LABEL_PX;

fn register_font() {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType font shipped with the crate.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// The chart area handed to `draw`.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Draw a figure into `path`: white background, `footer` (provenance) in a strip at the
/// bottom, the rest given to `draw`. Errors carry plotters' message.
pub fn write_png(
    path: &Path,
    footer: &str,
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<(), String> {
    register_font();
    let tmp = stage::part_path(path).with_extension("part.png");
    draw_into(&tmp, footer, draw)
        .and_then(|()| {
            std::fs::rename(&tmp, path).map_err(|e| format!("renaming {}: {e}", tmp.display()))
        })
        .inspect_err(|_| {
            // A full disk, say: leave nothing half-written beside the previous figure.
            let _ = std::fs::remove_file(&tmp);
        })
}

fn draw_into(
    tmp: &Path,
    footer: &str,
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<(), String> {
    {
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (main, foot) = root.split_vertically(SIZE.1 - FOOTER_PX);
        foot.draw(&Text::new(
            footer,
            (10, 8),
            ("sans-serif", 13).into_font().color(&BLACK.mix(0.6)),
        ))
        .map_err(|e| e.to_string())?;
        draw(&main)?;
        root.present()
            .map_err(|e| format!("writing {}: {e}", tmp.display()))?;
    }
    Ok(())
}

/// An axis tick's label: at most 3 significant digits, plain from 1e-3 to 1e4 and
/// `1e-5`-style outside, trailing zeros dropped. Plotters' default prints a log axis's
/// ticks with their float noise (`9.999999999999999e-6`).
pub fn tick_label(v: &f64) -> String {
    let v = *v;
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let e = a.log10().floor() as i32;
        let decimals = (2 - e).max(0) as usize;
        // Above 100, round to 3 significant digits before printing without decimals.
        let v = if e > 2 {
            let q = 10f64.powi(e - 2);
            (v / q).round() * q
        } else {
            v
        };
        trim(format!("{v:.decimals$}"))
    } else {
        let s = format!("{v:.2e}");
        let (mantissa, exponent) = s.split_once('e').expect("exponent form");
        format!("{}e{exponent}", trim(mantissa.to_string()))
    }
}

/// Ticks of a log axis from `lo` to `hi` (both > 0): 1, 2, 3 and 5 times each power of ten in
/// the range, or only the powers when it spans more than two decades. Plotters labels
/// only the powers, which leaves a one-decade axis (mu_eff) with a single label.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let steps: &[f64] = if hi / lo > 100.0 {
        &[1.0]
    } else {
        &[1.0, 2.0, 3.0, 5.0]
    };
    let (e0, e1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    (e0..=e1)
        .flat_map(|e| steps.iter().map(move |m| m * 10f64.powi(e)))
        .filter(|t| (lo..=hi).contains(t))
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn log_ticks_are_1_2_3_5_in_a_narrow_range_and_decades_in_a_wide_one() {
        let t = super::log_ticks(0.18, 2.6);
        let want = [0.2, 0.3, 0.5, 1.0, 2.0];
        assert_eq!(t.len(), want.len(), "{t:?}");
        for (a, b) in t.iter().zip(want) {
            assert!((a / b - 1.0).abs() < 1e-12, "{t:?}");
        }
        assert_eq!(super::log_ticks(3e-8, 0.2).len(), 7);
    }

    #[test]
    fn tick_labels_drop_float_noise() {
        let cases = [
            (9.999999999999999e-6, "1e-5"),
            (1e-7, "1e-7"),
            (2.5e-8, "2.5e-8"),
            (0.0010000000000000002, "0.001"),
            (0.01, "0.01"),
            (0.56, "0.56"),
            (0.6049999999, "0.605"),
            (1.0, "1"),
            (30.000000000000004, "30"),
            (1234.5, "1230"),
            (2.0e5, "2e5"),
            (-0.25, "-0.25"),
            (0.0, "0"),
        ];
        for (v, want) in cases {
            assert_eq!(super::tick_label(&v), want, "{v}");
        }
    }

    /// A figure is written whole (PNG signature) and no `.part` file is left.
    #[test]
    fn writes_a_png_atomically() {
        let dir = std::env::temp_dir().join(format!("figures-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f.png");
        super::write_png(&path, "footer", |a| {
            a.fill(&plotters::style::RED).map_err(|e| e.to_string())
        })
        .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
