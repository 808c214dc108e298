//! Axis ranges that are never empty, equal scale for the world plane, tick labels and the
//! one mesh style every chart uses.

use super::error::DrawError;
use super::style::{AXIS_DESC, FAMILY, GRID_BOLD, GRID_LIGHT, LABEL};
use super::{Area, Backend};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// A point of a chart, in its data coordinates.
pub(super) type Point = (f64, f64);

/// Axis ranges `(x0, x1, y0, y1)`.
pub(super) type Ranges = (f64, f64, f64, f64);

/// A chart with `f64` axes: the world plane in metres, or a time plot.
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Whether both coordinates are finite.
pub(super) fn finite_point(p: Point) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

/// An axis range `[lo, hi]` with `lo < hi`, both finite, covering the finite `values`
/// with a margin of `pad` times the span on each side. Empty input gives `[0, 1]`; a
/// constant (or numerically constant) series gets a range around its value.
pub(super) fn axis_range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    const LIMIT: f64 = 1e300;
    lo = lo.max(-LIMIT);
    hi = hi.min(LIMIT);
    let mid = 0.5 * lo + 0.5 * hi;
    let span = hi - lo;
    if span <= (1e-6 * mid.abs()).max(1e-9) {
        let half = if mid.abs() > 1e-9 {
            0.1 * mid.abs()
        } else {
            1.0
        };
        return (mid - half, mid + half);
    }
    let margin = span * pad;
    ((lo - margin).max(-LIMIT), (hi + margin).min(LIMIT))
}

/// Splits a polyline at its non-finite points.
pub(super) fn segments(points: &[Point]) -> Vec<Vec<Point>> {
    let mut out = Vec::new();
    let mut current = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            current.push((x, y));
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// Draws the mesh: light and bold grid lines, tick labels with as many decimals as the
/// `ranges` need, and the axis descriptions.
pub(super) fn mesh<'a, DB: Backend + 'a>(
    chart: &mut Chart<'a, DB>,
    x_desc: &str,
    y_desc: &str,
    ranges: Ranges,
) -> Result<(), DrawError> {
    let (x0, x1, y0, y1) = ranges;
    mesh_with(
        chart,
        (x_desc, y_desc),
        &|v| tick_label(*v, x1 - x0),
        &|v| tick_label(*v, y1 - y0),
    )
}

/// Draws the mesh in the house style with the tick labels `x_label` and `y_label` give.
pub(super) fn mesh_with<'a, DB: Backend + 'a>(
    chart: &mut Chart<'a, DB>,
    (x_desc, y_desc): (&str, &str),
    x_label: &dyn Fn(&f64) -> String,
    y_label: &dyn Fn(&f64) -> String,
) -> Result<(), DrawError> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(x_label)
        .y_label_formatter(y_label)
        .max_light_lines(4)
        .label_style((FAMILY, LABEL))
        .axis_desc_style((FAMILY, AXIS_DESC))
        .light_line_style(GRID_LIGHT)
        .bold_line_style(GRID_BOLD)
        .draw()?;
    Ok(())
}

/// A chart in world metres at equal scale on both axes (the narrower range widened to the
/// plotting area's aspect), with its mesh drawn; returns the chart and its final ranges.
pub(super) fn world_chart<DB: Backend>(
    root: &Area<DB>,
    ranges: Ranges,
) -> Result<(Chart<'_, DB>, Ranges), DrawError> {
    let build = |(x0, x1, y0, y1): Ranges| {
        ChartBuilder::on(root)
            .margin(15)
            .margin_right(25)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
    };
    let size = build(ranges)?.plotting_area().dim_in_pixel();
    let r = equal_scale(ranges, size);
    let mut chart = build(r)?;
    mesh(&mut chart, "x [m]", "y [m]", r)?;
    Ok((chart, r))
}

/// Widens the narrower axis of `ranges` about its centre so that a metre spans as many
/// pixels on both axes of a plotting area of `size` pixels.
fn equal_scale(ranges: Ranges, size: (u32, u32)) -> Ranges {
    let (x0, x1, y0, y1) = ranges;
    let (w, h) = size;
    if w == 0 || h == 0 {
        return ranges;
    }
    let per_px = ((x1 - x0) / f64::from(w)).max((y1 - y0) / f64::from(h));
    let (cx, cy) = (0.5 * x0 + 0.5 * x1, 0.5 * y0 + 0.5 * y1);
    let (hw, hh) = (0.5 * per_px * f64::from(w), 0.5 * per_px * f64::from(h));
    if hw.is_finite() && hh.is_finite() && hw > 0.0 && hh > 0.0 {
        (cx - hw, cx + hw, cy - hh, cy + hh)
    } else {
        ranges
    }
}

/// A tick label with as many decimals as ticks `span / 10` apart need, never `-0`.
fn tick_label(v: f64, span: f64) -> String {
    let step = span / 10.0;
    let decimals = if step.is_finite() && step > 0.0 {
        (-step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    let text = format!("{v:.decimals$}");
    let unsigned = text.trim_start_matches('-');
    if unsigned.chars().all(|c| c == '0' || c == '.') {
        unsigned.to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_never_empty() {
        assert_eq!(axis_range(std::iter::empty(), 0.1), (0.0, 1.0));
        assert_eq!(axis_range([f64::NAN, f64::INFINITY], 0.1), (0.0, 1.0));
        let (lo, hi) = axis_range([2.0, 2.0], 0.1);
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = axis_range([0.0], 0.1);
        assert!(lo < 0.0 && hi > 0.0);
        let (lo, hi) = axis_range([-1e308, 1e308], 0.1);
        assert!(lo.is_finite() && hi.is_finite() && lo < hi);
    }

    #[test]
    fn segments_break_at_gaps() {
        let s = segments(&[(0.0, 1.0), (1.0, f64::NAN), (2.0, 1.0), (3.0, 2.0)]);
        assert_eq!(s, vec![vec![(0.0, 1.0)], vec![(2.0, 1.0), (3.0, 2.0)]]);
    }

    #[test]
    fn equal_scale_widens_the_narrower_axis() {
        // 2 m by 1 m on a square area: y widens to 2 m about its centre.
        assert_eq!(
            equal_scale((0.0, 2.0, 0.0, 1.0), (100, 100)),
            (0.0, 2.0, -0.5, 1.5)
        );
        assert_eq!(
            equal_scale((0.0, 2.0, 0.0, 1.0), (0, 100)),
            (0.0, 2.0, 0.0, 1.0)
        );
    }

    #[test]
    fn tick_labels_fit_the_span_and_are_never_negative_zero() {
        assert_eq!(tick_label(0.26, 1.0), "0.3");
        assert_eq!(tick_label(-0.0001, 1.0), "0.0");
        assert_eq!(tick_label(12.0, 100.0), "12");
        assert_eq!(tick_label(1.0, f64::NAN), "1.000");
    }
}
