//! A sweep's figures, PNG and SVG, from its result data (`kairos_sweep::report::Data`,
//! the axes and rows the report reads): each metric against each axis — every row's value
//! as a point, the min–max band and the median per axis value — and a histogram per
//! metric.
//!
//! A metric whose finite values are all positive and span three decades or more (an
//! arrival error from 1e-15 m to 1e-9 m) is drawn on a log10 scale; non-finite values are
//! left out; a metric without values gets empty axes with a "no values" note, so every
//! figure exists whatever the sweep.

use super::axes::axis_range;
use super::error::{DrawError, PlotError};
use super::render::{Area, Backend, Figure, Format, render};
use super::style::{
    self, AXIS_DESC, CAPTION, FAMILY, GRID_BOLD, GRID_LIGHT, LABEL, MARK, NOTE, PALETTE,
};
use kairos_sweep::report::{Axis, Data, REPORT_METRICS};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Pixel size of a sweep figure.
pub const SWEEP_FIG_SIZE: (u32, u32) = (900, 600);

/// One metric of a sweep: its values over every row, and split by each axis's values.
#[derive(Debug, Clone, PartialEq)]
struct Metric {
    /// Its name, the y description and the files' prefix.
    name: String,
    /// Every row's value.
    values: Vec<f64>,
    /// `by_axis[a][l]`: the values of the rows where axis `a` takes its value `l`.
    by_axis: Vec<Vec<Vec<f64>>>,
}

impl Metric {
    /// Metric `k` of [`REPORT_METRICS`] over the rows of `data`.
    fn of(data: &Data, k: usize) -> Self {
        Self {
            name: REPORT_METRICS[k].to_owned(),
            values: data.values(k, None),
            by_axis: (0..data.axes.len())
                .map(|a| {
                    (0..data.axes[a].values.len())
                        .map(|l| data.values(k, Some((a, l))))
                        .collect()
                })
                .collect(),
        }
    }
}

/// Writes into `out` (created if missing), for each metric, `<metric>_vs_<axis>.png` and
/// `.svg` per axis, then `<metric>_hist.png` and `.svg`; returns the files written.
/// Axis names are made file-safe in the file names.
///
/// # Errors
///
/// [`PlotError::Font`] when the embedded font cannot be registered, [`PlotError::Io`] when
/// `out` cannot be created, [`PlotError::Draw`] or [`PlotError::Write`] for the first figure
/// that cannot be drawn or written (the figures after it are not attempted).
pub fn sweep_figures(out: &Path, data: &Data) -> Result<Vec<PathBuf>, PlotError> {
    let metrics: Vec<Metric> = (0..REPORT_METRICS.len())
        .map(|k| Metric::of(data, k))
        .collect();
    let axes = &data.axes;
    style::register_font()?;
    std::fs::create_dir_all(out).map_err(|source| PlotError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    for m in &metrics {
        let scale = Scale::of(&m.values);
        for (a, axis) in axes.iter().enumerate() {
            let groups = m.by_axis.get(a).map_or(&[][..], Vec::as_slice);
            let fig = AxisFigure {
                metric: &m.name,
                axis,
                groups,
                scale,
            };
            let stem = format!("{}_vs_{}", m.name, kairos_scenario::file_safe(&axis.name));
            written.extend(both(out, &stem, &fig)?);
        }
        let fig = Histogram {
            metric: &m.name,
            values: &m.values,
            scale,
        };
        written.extend(both(out, &format!("{}_hist", m.name), &fig)?);
    }
    Ok(written)
}

/// Linear or log10 values.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scale {
    Linear,
    Log,
}

impl Scale {
    fn of(values: &[f64]) -> Self {
        let finite = values.iter().copied().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
        if lo > 0.0 && hi / lo >= 1e3 {
            Self::Log
        } else {
            Self::Linear
        }
    }

    /// The plotted coordinate of a value (`None`: not drawn).
    fn at(self, v: f64) -> Option<f64> {
        let t = match self {
            Self::Linear => v,
            Self::Log => v.log10(),
        };
        t.is_finite().then_some(t)
    }

    fn desc(self, name: &str) -> String {
        match self {
            Self::Linear => name.to_owned(),
            Self::Log => format!("{name} (log scale)"),
        }
    }

    fn label(self, t: f64, span: f64) -> String {
        match self {
            Self::Linear => short(t, span),
            // only whole decades: 1e-8.5 reads as noise
            Self::Log if (t - t.round()).abs() < 1e-9 => format!("1e{}", t.round() as i64),
            Self::Log => String::new(),
        }
    }
}

/// A tick label with as many decimals as an axis spanning `span` needs, in exponent form
/// when the values are small or huge.
fn short(v: f64, span: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let span = if span > 0.0 { span } else { v.abs() };
    if (1e-3..1e5).contains(&v.abs().max(span)) && span >= 1e-4 {
        let decimals = ((1.0 - span.log10()).ceil().max(0.0) as usize).min(6);
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            &s
        };
        if s == "-0" { "0".into() } else { s.to_owned() }
    } else {
        format!("{v:.1e}")
    }
}

/// Writes `stem.png` and `stem.svg` in `out`.
fn both(out: &Path, stem: &str, fig: &impl Figure) -> Result<[PathBuf; 2], PlotError> {
    Ok([
        render(out, stem, SWEEP_FIG_SIZE, Format::Png, fig)?,
        render(out, stem, SWEEP_FIG_SIZE, Format::Svg, fig)?,
    ])
}

/// A note in the middle of an empty chart.
fn note<DB: Backend>(root: &Area<DB>) -> Result<(), DrawError> {
    let (w, h) = root.dim_in_pixel();
    let style = TextStyle::from((FAMILY, NOTE).into_font())
        .color(&MARK)
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ));
    root.draw_text("no values", &style, (w as i32 / 2, h as i32 / 2))?;
    Ok(())
}

struct AxisFigure<'a> {
    metric: &'a str,
    axis: &'a Axis,
    groups: &'a [Vec<f64>],
    scale: Scale,
}

impl Figure for AxisFigure<'_> {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError> {
        let n = self.axis.values.len();
        let numbers = self.axis.numbers.as_ref().filter(|x| x.len() == n);
        let x_of = |l: usize| numbers.map_or(l as f64, |x| x[l]);
        let (x0, x1) = match numbers {
            Some(x) => axis_range(x.iter().copied(), 0.05),
            None => (-0.5, n.max(1) as f64 - 0.5),
        };
        // Per value: its x, its drawable coordinates (sorted) and its median, taken of the
        // values themselves (as the report's) before the scale.
        let cols: Vec<(f64, Vec<f64>, Option<f64>)> = (0..n)
            .map(|l| {
                let mut v: Vec<f64> = self
                    .groups
                    .get(l)
                    .map(|g| g.iter().copied().filter(|v| v.is_finite()).collect())
                    .unwrap_or_default();
                v.sort_by(f64::total_cmp);
                let k = v.len();
                let median = match k {
                    0 => None,
                    k if k % 2 == 1 => Some(v[k / 2]),
                    k => Some((v[k / 2 - 1] + v[k / 2]) / 2.0),
                };
                let t = v.iter().filter_map(|&v| self.scale.at(v)).collect();
                (x_of(l), t, median.and_then(|m| self.scale.at(m)))
            })
            .filter(|(x, _, _)| x.is_finite())
            .collect();
        let (y0, y1) = axis_range(cols.iter().flat_map(|(_, t, _)| t.iter().copied()), 0.05);
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{} against {}", self.metric, self.axis.name),
                (FAMILY, CAPTION),
            )
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let labels = &self.axis.values;
        let x_label = |x: &f64| match numbers {
            Some(_) => short(*x, x1 - x0),
            None => {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            }
        };
        let y_label = |y: &f64| self.scale.label(*y, y1 - y0);
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(GRID_LIGHT)
            .bold_line_style(GRID_BOLD)
            .label_style((FAMILY, LABEL))
            .axis_desc_style((FAMILY, AXIS_DESC))
            .x_desc(self.axis.name.as_str())
            .y_desc(self.scale.desc(self.metric))
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_label);
        if numbers.is_none() {
            mesh.x_labels(n.max(1));
        }
        mesh.draw()?;
        let filled: Vec<(f64, &[f64])> = cols
            .iter()
            .filter(|(_, t, _)| !t.is_empty())
            .map(|(x, t, _)| (*x, t.as_slice()))
            .collect();
        if filled.is_empty() {
            return note(root);
        }
        let band = PALETTE[0].mix(0.18);
        let mut outline: Vec<(f64, f64)> = filled.iter().map(|(x, t)| (*x, t[0])).collect();
        outline.extend(filled.iter().rev().map(|(x, t)| (*x, t[t.len() - 1])));
        chart.draw_series(std::iter::once(Polygon::new(outline, band.filled())))?;
        chart.draw_series(filled.iter().map(|(x, t)| {
            PathElement::new(
                vec![(*x, t[0]), (*x, t[t.len() - 1])],
                PALETTE[0].stroke_width(2),
            )
        }))?;
        chart.draw_series(filled.iter().flat_map(|(x, t)| {
            t.iter()
                .map(move |&y| Circle::new((*x, y), 2, MARK.mix(0.6).filled()))
        }))?;
        let median: Vec<(f64, f64)> = cols
            .iter()
            .filter_map(|(x, _, m)| m.map(|m| (*x, m)))
            .collect();
        chart.draw_series(LineSeries::new(median.clone(), PALETTE[1].stroke_width(2)))?;
        chart.draw_series(
            median
                .into_iter()
                .map(|p| Circle::new(p, 4, PALETTE[1].filled())),
        )?;
        Ok(())
    }
}

struct Histogram<'a> {
    metric: &'a str,
    values: &'a [f64],
    scale: Scale,
}

impl Figure for Histogram<'_> {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError> {
        let t: Vec<f64> = self
            .values
            .iter()
            .filter_map(|&v| self.scale.at(v))
            .collect();
        let (lo, hi) = axis_range(t.iter().copied(), 0.0);
        let bins = ((t.len() as f64).sqrt().ceil() as usize).clamp(1, 30);
        let width = (hi - lo) / bins as f64;
        let mut counts = vec![0u64; bins];
        for &v in &t {
            let b = (((v - lo) / width).floor().max(0.0) as usize).min(bins - 1);
            counts[b] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption(format!("{}: histogram", self.metric), (FAMILY, CAPTION))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(lo..hi, 0.0..top)?;
        let x_label = |x: &f64| self.scale.label(*x, hi - lo);
        let y_label = |y: &f64| style::number(*y);
        chart
            .configure_mesh()
            .light_line_style(GRID_LIGHT)
            .bold_line_style(GRID_BOLD)
            .label_style((FAMILY, LABEL))
            .axis_desc_style((FAMILY, AXIS_DESC))
            .x_desc(self.scale.desc(self.metric))
            .y_desc("rows")
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_label)
            .draw()?;
        if t.is_empty() {
            return note(root);
        }
        // each bar filled, then outlined so neighbours stay apart
        let bars = counts
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .flat_map(|(b, &c)| {
                let x = lo + b as f64 * width;
                let corners = [(x, 0.0), (x + width, c as f64)];
                [
                    Rectangle::new(corners, PALETTE[0].mix(0.7).filled()),
                    Rectangle::new(corners, PALETTE[0].stroke_width(1)),
                ]
            });
        chart.draw_series(bars)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wide_positive_ranges_go_to_log_scale() {
        assert_eq!(Scale::of(&[1e-15, 1e-10, f64::INFINITY]), Scale::Log);
        assert_eq!(Scale::of(&[0.0, 1e-10]), Scale::Linear);
        assert_eq!(Scale::of(&[1.0, 2.0]), Scale::Linear);
        assert_eq!(Scale::of(&[]), Scale::Linear);
        assert_eq!(Scale::Log.label(-9.0, 6.0), "1e-9");
        assert_eq!(Scale::Log.label(-8.5, 6.0), "");
        assert_eq!(short(1.5, 3.0), "1.5");
        assert_eq!(short(0.0165, 0.006), "0.0165");
        assert_eq!(short(2.0, 10.0), "2");
        assert_eq!(short(2e-15, 1e-15), "2.0e-15");
    }
}
