//! The figures' legend: its one style, and two ways to keep it off the data. Either the
//! legend goes in the corner of the plot whose box covers the fewest of the figure's data
//! (the closure fit's phi-against-K figure had its dry point under the upper-left legend),
//! or the y range is raised so the data stay below an upper-left legend (the slope figure).
use plotters::coord::CoordTranslate;
use plotters::prelude::*;

/// The legend's font, and plotters' default box layout (`SeriesLabelStyle`: 10 px margin
/// inside the box, 30 px for the series' marks, the box 5 px from the plot's edge). The box
/// measured here is the box plotters draws, because both come from the same numbers.
const FONT_PX: u32 = 15;
const BOX_MARGIN_PX: i32 = 10;
const MARK_AREA_PX: i32 = 30;
const EDGE_PX: i32 = 5;
/// One legend row at that font: 19.5 px measured on the rendered figures, rounded up.
const ROW_PX: f64 = 20.0;
/// A marker's radius counts as covered too (the figures draw 4 px circles).
const MARKER_PX: i32 = 4;

/// The corners tried, in order of preference: on a tie the earlier one wins, so a figure
/// whose upper left is free keeps its legend there (and its bytes).
const CORNERS: [SeriesLabelPosition; 4] = [
    SeriesLabelPosition::UpperLeft,
    SeriesLabelPosition::UpperRight,
    SeriesLabelPosition::LowerLeft,
    SeriesLabelPosition::LowerRight,
];

/// The corner whose box of `box_dim` pixels (in a plot of `area_dim` pixels) covers the
/// fewest of `points` (pixel positions relative to the plot's upper-left corner).
fn least_covered_corner(
    area_dim: (u32, u32),
    box_dim: (i32, i32),
    points: &[(i32, i32)],
) -> SeriesLabelPosition {
    let (aw, ah) = (area_dim.0 as i32, area_dim.1 as i32);
    let (w, h) = box_dim;
    let covered = |corner: &SeriesLabelPosition| -> usize {
        let x0 = match corner {
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerLeft => EDGE_PX,
            _ => aw - w - EDGE_PX,
        };
        let y0 = match corner {
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::UpperRight => EDGE_PX,
            _ => ah - h - EDGE_PX,
        };
        let (x1, y1) = (x0 + w + MARKER_PX, y0 + h + MARKER_PX);
        let (x0, y0) = (x0 - MARKER_PX, y0 - MARKER_PX);
        points
            .iter()
            .filter(|(x, y)| (x0..=x1).contains(x) && (y0..=y1).contains(y))
            .count()
    };
    // `min_by_key` keeps the first of equal minima: the order of CORNERS breaks ties.
    CORNERS
        .into_iter()
        .min_by_key(covered)
        .expect("CORNERS is not empty")
}

/// The top of a y range [lo, hi] raised so that data up to `hi` stay below the legend
/// [`draw_legend`] puts in the upper left, for a legend of `rows` series on a chart of
/// this layout. Without it a point near the top of the range can sit under the
/// legend box (the 150 mm slope figure's first binder did). The legend's height is its rows
/// plus the box's padding above and below.
pub fn top_clear_of_legend(lo: f64, hi: f64, rows: usize) -> f64 {
    top_clear_of_legend_on(lo, hi, rows, crate::PLOT_PX)
}

fn top_clear_of_legend_on(lo: f64, hi: f64, rows: usize, plot_px: u32) -> f64 {
    if rows == 0 || hi <= lo {
        return hi;
    }
    let legend_px = ROW_PX * rows as f64 + 2.0 * f64::from(BOX_MARGIN_PX);
    // The data keep at least a third of the plot, however many series the legend lists.
    let data_share = (1.0 - legend_px / plot_px as f64).max(1.0 / 3.0);
    lo + (hi - lo) / data_share
}

/// The legend of a chart in the pipeline's one style (upper left, translucent box).
pub fn draw_legend<'a, DB, CT>(chart: &mut ChartContext<'a, DB, CT>) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    draw_legend_at(chart, SeriesLabelPosition::UpperLeft)
}

/// The legend in the pipeline's one style (translucent box) at `corner`.
fn draw_legend_at<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    corner: SeriesLabelPosition,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", FONT_PX))
        .position(corner)
        .draw()
        .map_err(|e| e.to_string())
}

/// The legend of a chart, in the pipeline's one style, in the corner that covers the fewest
/// of `data` (the chart's coordinates of every marker and curve sample the figure draws).
/// `labels` are the series' labels in the order they were given, which sets the box's size.
pub fn draw_legend_clear_of<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    labels: &[&str],
    data: &[CT::From],
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    let area = chart.plotting_area();
    let (bx, by) = area.get_base_pixel();
    let points: Vec<(i32, i32)> = data
        .iter()
        .map(|p| {
            let (x, y) = area.map_coordinate(p);
            (x - bx, y - by)
        })
        .collect();
    let mut text = MultiLineText::<_, &str>::new((0, 0), ("sans-serif", FONT_PX));
    for l in labels {
        text.push_line(*l);
    }
    let (w, h) = text.estimate_dimension().map_err(|e| e.to_string())?;
    let box_dim = (w + MARK_AREA_PX + 2 * BOX_MARGIN_PX, h + 2 * BOX_MARGIN_PX);
    let corner = least_covered_corner(area.dim_in_pixel(), box_dim, &points);
    draw_legend_at(chart, corner)
}

#[cfg(test)]
mod tests {
    use super::least_covered_corner;
    use plotters::prelude::SeriesLabelPosition as P;

    /// The raised top leaves the legend's share of the plot above the data, and nothing
    /// changes without a legend.
    #[test]
    fn the_data_stay_below_the_legend() {
        let top = super::top_clear_of_legend_on(1.0, 2.0, 4, 500);
        // 4 rows: 100 px of 500, so the data's range is 80 % of the axis.
        assert!(((2.0 - 1.0) / (top - 1.0) - 0.8).abs() < 1e-12);
        assert_eq!(super::top_clear_of_legend_on(1.0, 2.0, 0, 500), 2.0);
        // A legend taller than the plot still leaves the data a third of it.
        assert!((super::top_clear_of_legend_on(0.0, 1.0, 40, 500) - 3.0).abs() < 1e-12);
    }

    fn name(p: P) -> &'static str {
        match p {
            P::UpperLeft => "upper left",
            P::UpperRight => "upper right",
            P::LowerLeft => "lower left",
            P::LowerRight => "lower right",
            _ => "other",
        }
    }

    /// A curve that falls at the right (like phi against K) leaves the lower left free; one
    /// that climbs at the right (mu_eff against K) the upper left; a free plot keeps the
    /// upper left; and a point just outside the box's edge still counts (marker radius).
    #[test]
    fn the_legend_goes_where_the_data_are_not() {
        let area = (800, 500);
        // Pixel y grows downwards: phi(K) stays near the top, then drops at the right;
        // mu_eff(K) stays near the bottom, then climbs at the right.
        let drop = |i: i32| (500.0 * (f64::from(i) / 100.0).powi(4)) as i32;
        let falling: Vec<(i32, i32)> = (0..=100).map(|i| (8 * i, drop(i))).collect();
        let rising: Vec<(i32, i32)> = (0..=100).map(|i| (8 * i, 500 - drop(i))).collect();
        assert_eq!(
            name(least_covered_corner(area, (300, 120), &falling)),
            "lower left"
        );
        assert_eq!(
            name(least_covered_corner(area, (300, 120), &rising)),
            "upper left"
        );
        assert_eq!(
            name(least_covered_corner(area, (300, 120), &[])),
            "upper left"
        );
        // Upper left box spans x 5..305, y 5..125; a marker centred 3 px beyond it touches it.
        let edge = [(308, 60)];
        assert_eq!(
            name(least_covered_corner(area, (300, 120), &edge)),
            "upper right"
        );
        // Three corners each cover a point and the upper right none.
        let spread = [(20, 20), (20, 480), (780, 480), (400, 250)];
        assert_eq!(
            name(least_covered_corner(area, (300, 120), &spread)),
            "upper right"
        );
    }
}
