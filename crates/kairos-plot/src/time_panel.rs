//! A panel with time on the x axis: the curves, dashed vertical marks and a note, used by
//! figs. 2, 4 and 5.

use super::axes::{Point, axis_range, finite_point, mesh, segments};
use super::error::DrawError;
use super::legend;
use super::style::{CAPTION, FAMILY, MARK, NOTE};
use super::view::ArmView;
use super::{Area, Backend};
use plotters::prelude::*;

/// One curve of a time plot.
pub(super) struct Curve {
    label: String,
    colour: RGBColor,
    points: Vec<Point>,
}

impl Curve {
    pub(super) fn new(label: impl Into<String>, colour: RGBColor, points: Vec<Point>) -> Self {
        Self {
            label: label.into(),
            colour,
            points,
        }
    }
}

/// A panel with time on the x axis.
pub(super) struct TimePanel<'a> {
    pub(super) caption: &'a str,
    pub(super) x_desc: &'a str,
    pub(super) y_desc: &'a str,
    /// Time axis; `None` fits the curves.
    pub(super) x_range: Option<(f64, f64)>,
    /// Value axis; `None` fits the curves.
    pub(super) y_range: Option<(f64, f64)>,
    pub(super) curves: Vec<Curve>,
    /// Vertical marks `(t, colour, label)`; the first mark of each non-empty label goes to
    /// the legend.
    pub(super) marks: Vec<(f64, RGBColor, String)>,
    /// Text shown in the middle of the panel (e.g. "no samples").
    pub(super) note: Option<&'a str>,
}

/// Draws `panel` on `area`.
pub(super) fn time_panel<DB: Backend>(
    area: &Area<DB>,
    panel: TimePanel<'_>,
) -> Result<(), DrawError> {
    let (x0, x1) = panel.x_range.unwrap_or_else(|| {
        axis_range(
            panel
                .curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.0)),
            0.0,
        )
    });
    let (y0, y1) = panel.y_range.unwrap_or_else(|| {
        axis_range(
            panel
                .curves
                .iter()
                .flat_map(|c| c.points.iter().filter(|p| finite_point(**p)).map(|p| p.1)),
            0.06,
        )
    });

    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .margin_right(20)
        .x_label_area_size(46)
        .y_label_area_size(78);
    if !panel.caption.is_empty() {
        builder.caption(panel.caption, (FAMILY, CAPTION));
    }
    let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
    mesh(&mut chart, panel.x_desc, panel.y_desc, (x0, x1, y0, y1))?;

    let mut has_legend = false;
    let mut labelled: Vec<String> = Vec::new();
    for (t, colour, label) in &panel.marks {
        if !(t.is_finite() && *t >= x0 && *t <= x1) {
            continue;
        }
        let style = ShapeStyle::from(colour).stroke_width(1);
        let anno =
            chart.draw_series(DashedLineSeries::new(vec![(*t, y0), (*t, y1)], 7, 5, style))?;
        if !label.is_empty() && !labelled.contains(label) {
            labelled.push(label.clone());
            has_legend = true;
            anno.label(label.as_str())
                .legend(move |c| legend::line_key(c, style));
        }
    }

    for curve in &panel.curves {
        let style = ShapeStyle::from(&curve.colour).stroke_width(2);
        let parts = segments(&curve.points);
        let lone: Vec<Point> = parts
            .iter()
            .filter(|p| p.len() == 1)
            .map(|p| p[0])
            .collect();
        chart
            .draw_series(
                parts
                    .into_iter()
                    .filter(|p| p.len() > 1)
                    .map(move |p| PathElement::new(p, style)),
            )?
            .label(curve.label.as_str())
            .legend(move |c| legend::line_key(c, style));
        has_legend = true;
        chart.draw_series(lone.into_iter().map(|p| Circle::new(p, 3, style.filled())))?;
    }

    if let Some(note) = panel.note {
        chart.draw_series(std::iter::once(Text::new(
            note.to_string(),
            (0.5 * (x0 + x1), 0.5 * (y0 + y1)),
            (FAMILY, NOTE).into_font().color(&MARK),
        )))?;
    }

    if has_legend {
        let mut labels: Vec<&str> = labelled.iter().map(String::as_str).collect();
        labels.extend(panel.curves.iter().map(|c| c.label.as_str()));
        let points = panel.curves.iter().flat_map(|c| c.points.iter().copied());
        legend::draw(&mut chart, points, (x0, x1, y0, y1), &labels)?;
    }
    Ok(())
}

/// A panel of one arm over its recorded time span, with its task arrivals marked and a
/// "no samples" note when it has none.
pub(super) fn arm_panel<'a>(
    view: &ArmView<'_>,
    caption: &'a str,
    y_desc: &'a str,
    curves: Vec<Curve>,
) -> TimePanel<'a> {
    TimePanel {
        caption,
        x_desc: "t [s]",
        y_desc,
        x_range: Some(view.time_range()),
        y_range: None,
        curves,
        marks: view
            .arrivals
            .iter()
            .map(|t| (*t, MARK, "task arrival".to_string()))
            .collect(),
        note: view.samples().is_empty().then_some("no samples"),
    }
}
