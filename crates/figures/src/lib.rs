//! What every PNG figure of the pipeline shares: plotters' bitmap backend with a DejaVu Sans
//! shipped in `assets/` (through ab_glyph, so no fontconfig/freetype on the host), one
//! palette, a provenance footer under the chart, and an atomic write (a `.part.png` renamed
//! into place, so a killed run never leaves half a figure).
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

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
    let tmp = dem::output::part_path(path).with_extension("part.png");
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

/// The legend of a chart in the pipeline's one style (upper left, translucent box).
pub fn draw_legend<'a, DB, CT>(chart: &mut ChartContext<'a, DB, CT>) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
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
