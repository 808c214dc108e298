//! The legend: the corner it goes to, its look, the keys its entries show, and the base
//! marker that fig. 3 and the cell both draw and explain.

use super::Backend;
use super::axes::{Chart, Point, Ranges, finite_point};
use super::error::DrawError;
use super::style::{FAMILY, GRID_BOLD, LABEL};
use plotters::chart::SeriesAnno;
use plotters::element::IntoDynElement;
use plotters::prelude::*;

/// A pixel position on the canvas (plotters' `BackendCoord`), where a key is drawn.
type Pixel = (i32, i32);

/// Draws the legend of `chart` in the corner that covers the fewest `occupied` points.
///
/// `ranges` are the chart's axis ranges; `labels` are the entries' texts, which size the
/// legend box for the placement.
pub(super) fn draw<'a, DB: Backend + 'a>(
    chart: &mut Chart<'a, DB>,
    occupied: impl Iterator<Item = Point>,
    ranges: Ranges,
    labels: &[&str],
) -> Result<(), DrawError> {
    let position = position(
        occupied,
        ranges,
        chart.plotting_area().dim_in_pixel(),
        labels,
    );
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(GRID_BOLD)
        .label_font((FAMILY, LABEL))
        .draw()?;
    Ok(())
}

/// Adds a legend entry that belongs to no drawn series: `label` with the key `key` draws.
pub(super) fn entry<'a, DB, E, F>(
    chart: &mut Chart<'a, DB>,
    label: &str,
    key: F,
) -> Result<(), DrawError>
where
    DB: Backend + 'a,
    E: IntoDynElement<'a, DB, Pixel>,
    F: Fn(Pixel) -> E + 'a,
{
    chart
        .draw_series(std::iter::empty::<PathElement<Point>>())?
        .label(label)
        .legend(key);
    Ok(())
}

/// The key of a line: a horizontal stroke in `style`.
pub(super) fn line_key((x, y): Pixel, style: ShapeStyle) -> PathElement<Pixel> {
    PathElement::new(vec![(x, y), (x + 22, y)], style)
}

/// The key of a goal: a cross in `style`.
pub(super) fn goal_key((x, y): Pixel, style: ShapeStyle) -> Cross<Pixel, i32> {
    Cross::new((x + 11, y), 7, style)
}

/// The key of an arm's base: a small black square.
pub(super) fn base_key((x, y): Pixel) -> Rectangle<Pixel> {
    Rectangle::new([(x + 5, y - 6), (x + 17, y + 6)], BLACK.filled())
}

/// Draws a black square at every arm base, as one series (to be labelled with
/// [`base_key`] where the legend explains it).
pub(super) fn draw_bases<'c, 'a, DB: Backend + 'a>(
    chart: &'c mut Chart<'a, DB>,
    bases: impl IntoIterator<Item = Point>,
) -> Result<&'c mut SeriesAnno<'a, DB>, DrawError> {
    Ok(chart.draw_series(bases.into_iter().map(|b| {
        EmptyElement::at(b) + Rectangle::new([(-7, -7), (7, 7)], ShapeStyle::from(&BLACK).filled())
    }))?)
}

/// Points along a polyline, `per_segment` per segment, so that a long straight stroke
/// counts as occupying the area it crosses.
pub(super) fn densify(points: &[Point], per_segment: usize) -> Vec<Point> {
    let mut out = Vec::new();
    for pair in points.windows(2) {
        let ((ax, ay), (bx, by)) = (pair[0], pair[1]);
        for k in 0..per_segment {
            let f = k as f64 / per_segment as f64;
            out.push((ax + (bx - ax) * f, ay + (by - ay) * f));
        }
    }
    out.extend(points.last().copied());
    out
}

/// The legend corner that covers the fewest data points.
///
/// `ranges` is `(x0, x1, y0, y1)`, `size` the plotting area in pixels; the legend's size
/// is estimated from its labels (15 px font).
fn position(
    points: impl Iterator<Item = Point>,
    ranges: Ranges,
    size: (u32, u32),
    labels: &[&str],
) -> SeriesLabelPosition {
    use SeriesLabelPosition::{
        LowerLeft, LowerMiddle, LowerRight, UpperLeft, UpperMiddle, UpperRight,
    };
    let (x0, x1, y0, y1) = ranges;
    let (w, h) = (f64::from(size.0.max(1)), f64::from(size.1.max(1)));
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    // Legend box as a fraction of the plotting area, with its 5 px offset and a margin.
    let bw = ((30.0 + 10.0 + 8.5 * chars as f64 + 15.0) / w).min(1.0);
    let bh = ((10.0 + 19.0 * labels.len() as f64 + 15.0) / h).min(1.0);
    let candidates = [
        (UpperRight, 1.0 - bw, 1.0 - bh),
        (UpperLeft, 0.0, 1.0 - bh),
        (LowerRight, 1.0 - bw, 0.0),
        (LowerLeft, 0.0, 0.0),
        (UpperMiddle, 0.5 - 0.5 * bw, 1.0 - bh),
        (LowerMiddle, 0.5 - 0.5 * bw, 0.0),
    ];
    let mut counts = [0_usize; 6];
    let (sx, sy) = (x1 - x0, y1 - y0);
    if sx > 0.0 && sy > 0.0 {
        for (x, y) in points.filter(|p| finite_point(*p)) {
            let (u, v) = ((x - x0) / sx, (y - y0) / sy);
            for (count, (_, u0, v0)) in counts.iter_mut().zip(&candidates) {
                if u >= *u0 && u <= u0 + bw && v >= *v0 && v <= v0 + bh {
                    *count += 1;
                }
            }
        }
    }
    let mut best = 0;
    for (k, count) in counts.iter().enumerate() {
        if *count < counts[best] {
            best = k;
        }
    }
    candidates
        .into_iter()
        .nth(best)
        .map_or(UpperRight, |(position, _, _)| position)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corner(p: SeriesLabelPosition) -> &'static str {
        match p {
            SeriesLabelPosition::UpperRight => "upper right",
            SeriesLabelPosition::UpperLeft => "upper left",
            SeriesLabelPosition::LowerRight => "lower right",
            SeriesLabelPosition::LowerLeft => "lower left",
            SeriesLabelPosition::UpperMiddle => "upper middle",
            SeriesLabelPosition::LowerMiddle => "lower middle",
            _ => "other",
        }
    }

    #[test]
    fn the_legend_avoids_the_data() {
        let ranges = (0.0, 1.0, 0.0, 1.0);
        let empty = position(std::iter::empty(), ranges, (800, 600), &["a"]);
        assert_eq!(corner(empty), "upper right");
        let upper_right = [(0.99, 0.99), (0.98, 0.97)];
        let moved = position(upper_right.into_iter(), ranges, (800, 600), &["a"]);
        assert_eq!(corner(moved), "upper left");
    }

    #[test]
    fn densify_fills_segments_and_keeps_the_end() {
        assert_eq!(
            densify(&[(0.0, 0.0), (1.0, 0.0)], 2),
            vec![(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)]
        );
        assert!(densify(&[], 3).is_empty());
    }
}
