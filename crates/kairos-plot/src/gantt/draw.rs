//! Drawing the Gantt chart ([`Gantt`]) with plotters: the rows panel, the legend strip and
//! the clearance panel, and writing it to `gantt.<ext>`.

use super::{Gantt, GanttTask};
use crate::axes::{Point, axis_range, finite_point, mesh_with, segments};
use crate::error::{DrawError, PlotError};
use crate::legend;
use crate::render::{Area, Backend, Figure, Format, render};
use crate::style::{
    self, AXIS_DESC, CAPTION, FAMILY, GRID_BOLD, GRID_LIGHT, LABEL, MARK, NOTE, PALETTE, TITLE,
    number, seconds,
};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// Pixel height of one arm's row.
const ROW_HEIGHT: u32 = 64;
/// Pixel height of the clearance panel.
const CLEARANCE_HEIGHT: u32 = 330;
/// Pixel height of the legend strip between the panels.
const LEGEND_HEIGHT: u32 = 62;
/// Width of the value-label area on the left of both panels \[px\], so their time axes
/// line up.
const LEFT: u32 = 96;
/// Half the height of a task bar, in rows.
const BAR: f64 = 0.3;
/// Half the height of a hold bar, in rows.
const HOLD_BAR: f64 = 0.17;

const SYNC: RGBColor = RGBColor(106, 61, 154);
const AFTER: RGBColor = RGBColor(60, 60, 60);
const LOWER_BOUND: RGBColor = RGBColor(44, 160, 44);
const MAKESPAN: RGBColor = RGBColor(20, 20, 20);
const DANGER: RGBColor = RGBColor(214, 39, 40);
const ROW_BAND: RGBColor = RGBColor(246, 246, 246);

/// Pixel size of `gantt.png` for `rows` arms.
pub fn gantt_size(rows: usize) -> (u32, u32) {
    let rows = rows.max(1) as u32;
    (
        1400,
        150 + ROW_HEIGHT * rows + LEGEND_HEIGHT + CLEARANCE_HEIGHT,
    )
}

/// Writes `out/gantt.<ext>` (the directory created if missing); returns its path.
///
/// # Errors
///
/// [`PlotError::Font`] when the embedded font cannot be registered, [`PlotError::Io`] when
/// `out` cannot be created, [`PlotError::Draw`] or [`PlotError::Write`] when the chart
/// cannot be drawn or written.
pub fn gantt(out: &Path, chart: &Gantt, format: Format) -> Result<PathBuf, PlotError> {
    style::register_font()?;
    std::fs::create_dir_all(out).map_err(|source| PlotError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    render(out, "gantt", gantt_size(chart.rows.len()), format, chart)
}

impl Figure for Gantt {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError> {
        let mut title = if self.lower_bound.is_some() {
            format!(
                "Schedule of “{}”: makespan {}",
                self.scenario,
                secs3(self.makespan)
            )
        } else {
            format!(
                "Timing of “{}” (not scheduled): last arrival {}",
                self.scenario,
                secs3(self.makespan)
            )
        };
        if let Some(lb) = self.lower_bound {
            title.push_str(&format!(", lower bound {}", secs3(lb)));
        }
        if let Some((lb, proven)) = self.proven_bound {
            title.push_str(&format!(
                ", with collisions {}{}",
                secs3(lb),
                if proven { " (optimal)" } else { "" }
            ));
        }
        if let Some(seq) = self.sequential {
            title.push_str(&format!(", one arm at a time {}", secs3(seq)));
        }
        let root = root.titled(&title, (FAMILY, TITLE))?;
        let (_, h) = root.dim_in_pixel();
        let top_height = h.saturating_sub(LEGEND_HEIGHT + CLEARANCE_HEIGHT);
        let (top, rest) = root.split_vertically(top_height);
        let (strip, bottom) = rest.split_vertically(LEGEND_HEIGHT);
        let x_range = self.time_range();
        self.rows_panel(&top, x_range)?;
        self.legend_strip(&strip)?;
        self.clearance_panel(&bottom, x_range)
    }
}

/// A time with three decimals: `5.160 s`.
fn secs3(t: f64) -> String {
    format!("{t:.3} s")
}

impl Gantt {
    /// The time axis: from 0 to the end of the run (at least past the makespan).
    fn time_range(&self) -> (f64, f64) {
        let ends = [self.end, self.makespan, self.lower_bound.unwrap_or(0.0)]
            .into_iter()
            .chain(
                self.rows
                    .iter()
                    .flat_map(|r| r.tasks.iter().map(|t| t.timing.arrival + t.hold)),
            );
        let hi = ends.filter(|v| v.is_finite()).fold(0.0, f64::max);
        axis_range([0.0, hi * 1.01], 0.0)
    }

    /// The y coordinate of row `i`: the first arm on top.
    fn row_y(&self, i: usize) -> f64 {
        self.rows.len().saturating_sub(1 + i) as f64
    }

    fn task(&self, (i, k): (usize, usize)) -> Option<&GanttTask> {
        self.rows.get(i).and_then(|r| r.tasks.get(k))
    }

    /// The rows: bands, holds, bars with their minimal `t_f`, sync lines, dependency
    /// arrows, the lower bound and the makespan.
    fn rows_panel<DB: Backend>(
        &self,
        area: &Area<DB>,
        (x0, x1): (f64, f64),
    ) -> Result<(), DrawError> {
        let n = self.rows.len().max(1);
        let (y0, y1) = (-0.6, n as f64 - 0.4);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .margin_right(24)
            .x_label_area_size(34)
            .y_label_area_size(LEFT)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let names: Vec<&str> = self.rows.iter().map(|r| r.arm.as_str()).collect();
        let rows = self.rows.len();
        let y_label = |y: &f64| {
            let r = y.round();
            if (y - r).abs() < 1e-6 && r >= 0.0 && (r as usize) < rows {
                names[rows - 1 - r as usize].to_string()
            } else {
                String::new()
            }
        };
        let x_label = |x: &f64| number(*x);
        // Alternate row bands, so a row reads across the chart; the grid over them.
        chart.draw_series((0..self.rows.len()).filter(|i| i % 2 == 1).map(|i| {
            let y = self.row_y(i);
            Rectangle::new([(x0, y - 0.5), (x1, y + 0.5)], ROW_BAND.filled())
        }))?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(n + 1)
            .y_label_formatter(&y_label)
            .x_label_formatter(&x_label)
            .max_light_lines(4)
            .label_style((FAMILY, AXIS_DESC))
            .light_line_style(GRID_LIGHT)
            .bold_line_style(GRID_BOLD)
            .draw()?;

        let label_font = (FAMILY, LABEL).into_font();
        for (i, row) in self.rows.iter().enumerate() {
            let y = self.row_y(i);
            let colour = PALETTE[i % PALETTE.len()];
            for t in row
                .tasks
                .iter()
                .filter(|t| t.hold > 0.0 && t.timing.arrival.is_finite())
            {
                let corners = [
                    (t.timing.arrival, y - HOLD_BAR),
                    (t.timing.arrival + t.hold, y + HOLD_BAR),
                ];
                chart.draw_series([
                    Rectangle::new(corners, colour.mix(0.25).filled()),
                    Rectangle::new(corners, colour.stroke_width(1)),
                ])?;
            }
            for (k, t) in row.tasks.iter().enumerate() {
                if !(t.timing.start.is_finite() && t.timing.arrival.is_finite()) {
                    continue;
                }
                let corners = [(t.timing.start, y - BAR), (t.timing.arrival, y + BAR)];
                chart.draw_series([
                    Rectangle::new(corners, colour.mix(0.8).filled()),
                    Rectangle::new(corners, colour.stroke_width(1)),
                ])?;
                if let Some(m) = t.min_t_f {
                    let at = t.timing.start + m;
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(at, y - BAR - 0.06), (at, y + BAR + 0.06)],
                        BLACK.stroke_width(3),
                    )))?;
                }
                // The task's number and duration inside its bar, when they fit.
                let (px0, _) = chart.backend_coord(&(t.timing.start, y));
                let (px1, _) = chart.backend_coord(&(t.timing.arrival, y));
                let width = px1 - px0;
                let text = if width > 110 {
                    format!(
                        "task {}: {}",
                        k + 1,
                        secs_short(t.timing.arrival - t.timing.start)
                    )
                } else if width > 18 {
                    format!("{}", k + 1)
                } else {
                    String::new()
                };
                if !text.is_empty() {
                    let style = label_font
                        .clone()
                        .color(&WHITE)
                        .pos(Pos::new(HPos::Center, VPos::Center));
                    chart.draw_series(std::iter::once(Text::new(
                        text,
                        (0.5 * (t.timing.start + t.timing.arrival), y),
                        style,
                    )))?;
                }
                // What binds a waiting or stretched motion, just above its start.
                if let Some(note) = &t.note {
                    let style = label_font
                        .clone()
                        .color(&BLACK)
                        .pos(Pos::new(HPos::Left, VPos::Bottom));
                    chart.draw_series(std::iter::once(Text::new(
                        note.clone(),
                        (t.timing.start, y + BAR + 0.04),
                        style,
                    )))?;
                }
            }
        }

        // Dependencies: from the arrival waited for to the waiting task's start.
        for a in &self.afters {
            let (Some(from), Some(to)) = (self.task(a.from), self.task(a.to)) else {
                continue;
            };
            let (ya, yb) = (self.row_y(a.from.0), self.row_y(a.to.0));
            let toward = if yb < ya { -1.0 } else { 1.0 };
            let p = (from.timing.arrival, ya + toward * BAR);
            let q = (to.timing.start, yb - toward * BAR);
            if !(finite_point(p) && finite_point(q)) {
                continue;
            }
            chart.draw_series(std::iter::once(PathElement::new(
                vec![p, q],
                AFTER.stroke_width(2),
            )))?;
            let (pa, pb) = (chart.backend_coord(&p), chart.backend_coord(&q));
            chart.draw_series(std::iter::once(
                EmptyElement::at(q) + Polygon::new(arrow_head(pa, pb), AFTER.filled()),
            ))?;
        }

        // Sync groups: a line through the members' rows at their common arrival.
        for g in &self.syncs {
            let ys: Vec<f64> = g.members.iter().map(|m| self.row_y(m.0)).collect();
            let (lo, hi) = ys
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| {
                    (l.min(*y), h.max(*y))
                });
            if !(g.arrival.is_finite() && lo.is_finite()) {
                continue;
            }
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(g.arrival, lo - BAR - 0.1), (g.arrival, hi + BAR + 0.1)],
                SYNC.stroke_width(3),
            )))?;
            chart.draw_series(
                ys.iter()
                    .map(|y| Circle::new((g.arrival, *y), 5, SYNC.filled())),
            )?;
            let style = (FAMILY, LABEL)
                .into_font()
                .color(&SYNC)
                .pos(Pos::new(HPos::Left, VPos::Bottom));
            chart.draw_series(std::iter::once(Text::new(
                format!(" sync “{}”", g.label),
                (g.arrival, hi + BAR + 0.1),
                style,
            )))?;
        }

        // The references, over every row.
        if let Some(lb) = self.lower_bound.filter(|v| v.is_finite()) {
            chart.draw_series(DashedLineSeries::new(
                vec![(lb, y0), (lb, y1)],
                9,
                6,
                LOWER_BOUND.stroke_width(3),
            ))?;
        }
        if self.makespan.is_finite() {
            chart.draw_series(DashedLineSeries::new(
                vec![(self.makespan, y0), (self.makespan, y1)],
                4,
                4,
                MAKESPAN.stroke_width(2),
            ))?;
        }
        Ok(())
    }

    /// The legend: one row of keys between the two panels.
    fn legend_strip<DB: Backend>(&self, area: &Area<DB>) -> Result<(), DrawError> {
        let tasks = || self.rows.iter().flat_map(|r| r.tasks.iter());
        let mut keys: Vec<(Key, String)> = vec![(Key::Bar, "motion, start → arrival".into())];
        if tasks().any(|t| t.min_t_f.is_some()) {
            keys.push((Key::MinTf, "torque-limited minimal t_f".into()));
        }
        if tasks().any(|t| t.hold > 0.0) {
            keys.push((Key::Hold, "hold at the goal".into()));
        }
        if !self.syncs.is_empty() {
            keys.push((Key::Sync, "sync group, common arrival".into()));
        }
        if !self.afters.is_empty() {
            keys.push((Key::After, "after (dependency)".into()));
        }
        if let Some(lb) = self.lower_bound {
            keys.push((Key::LowerBound, format!("lower bound {}", secs3(lb))));
        }
        keys.push((Key::Makespan, format!("makespan {}", secs3(self.makespan))));
        let font = (FAMILY, LABEL).into_font().color(&BLACK);
        let style = font.pos(Pos::new(HPos::Left, VPos::Center));
        let (w, h) = area.dim_in_pixel();
        // Keys left to right from the label area's edge, wrapped onto a second line when
        // the first is full; each as wide as its text.
        let (x_start, x_end) = (LEFT as i32 + 12, w as i32 - 24);
        let mut lines: Vec<Vec<(Key, &str, i32)>> = vec![Vec::new()];
        let mut x = x_start;
        for (key, text) in &keys {
            let width = 34 + (9.0 * text.chars().count() as f64) as i32;
            if x + width > x_end && x > x_start {
                lines.push(Vec::new());
                x = x_start;
            }
            if let Some(line) = lines.last_mut() {
                line.push((*key, text.as_str(), x));
            }
            x += width + 28;
        }
        let pitch = 26;
        let top = h as i32 / 2 - pitch * (lines.len() as i32 - 1) / 2;
        for (k, line) in lines.iter().enumerate() {
            let y = top + pitch * k as i32;
            for (key, text, x) in line {
                key.draw(area, (*x, y))?;
                area.draw_text(text, &style, (x + 34, y))?;
            }
        }
        Ok(())
    }

    /// The smallest clearance over time against the margin, on the rows' time axis.
    fn clearance_panel<DB: Backend>(
        &self,
        area: &Area<DB>,
        (x0, x1): (f64, f64),
    ) -> Result<(), DrawError> {
        let points: &[Point] = self.clearance.as_ref().map_or(&[], |c| c.points.as_slice());
        let own: &[Point] = self
            .self_clearance
            .as_ref()
            .map_or(&[], |c| c.points.as_slice());
        let values = points
            .iter()
            .chain(own)
            .filter(|p| finite_point(**p))
            .map(|p| p.1)
            .chain([self.margin, 0.0]);
        let (y0, y1) = axis_range(values, 0.06);
        // Head room for the legend above the curve.
        let y1 = y1 + 0.3 * (y1 - y0);
        let mut chart = ChartBuilder::on(area)
            .caption(
                if own.is_empty() {
                    "smallest clearance between any two bodies"
                } else {
                    "smallest clearance between any two bodies, and within an arm"
                },
                (FAMILY, CAPTION),
            )
            .margin(12)
            .margin_right(24)
            .x_label_area_size(48)
            .y_label_area_size(LEFT)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        mesh_with(
            &mut chart,
            ("t [s]", "clearance [cm]"),
            &|x| number(*x),
            &|y| format!("{:.0}", y * 100.0),
        )?;
        // Below the margin: the band the schedule must keep out of.
        let top = self.margin.min(y1);
        if top > y0 {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x0, y0), (x1, top)],
                DANGER.mix(0.08).filled(),
            )))?;
        }
        let margin_style = DANGER.stroke_width(2);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, self.margin), (x1, self.margin)],
                10,
                6,
                margin_style,
            ))?
            .label(format!("margin {} cm", number(self.margin * 100.0)))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], margin_style));
        for t in [self.lower_bound, Some(self.makespan)]
            .into_iter()
            .flatten()
        {
            if t.is_finite() {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(t, y0), (t, y1)],
                    MARK.mix(0.5).stroke_width(1),
                )))?;
            }
        }
        // not the margin's red: this curve is kept ≥ 0, not above the margin
        let own_line = PALETTE[5].stroke_width(2);
        let own_curve = self
            .self_clearance
            .as_ref()
            .filter(|c| !c.points.is_empty());
        if let Some(c) = own_curve {
            chart
                .draw_series(
                    segments(&c.points)
                        .into_iter()
                        .filter(|p| p.len() > 1)
                        .map(move |p| PathElement::new(p, own_line)),
                )?
                .label(c.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], own_line));
        }
        let Some(curve) = self.clearance.as_ref().filter(|c| !c.points.is_empty()) else {
            if let Some(c) = own_curve {
                // one arm, no obstacles: only its own links to keep apart
                let margin_label = format!("margin {} cm", number(self.margin * 100.0));
                let occupied = own
                    .iter()
                    .copied()
                    .chain([(x0, self.margin), (x1, self.margin)]);
                return legend::draw(
                    &mut chart,
                    occupied,
                    (x0, x1, y0, y1),
                    &[&margin_label, &c.label],
                );
            }
            let style = (FAMILY, NOTE)
                .into_font()
                .color(&MARK)
                .pos(Pos::new(HPos::Center, VPos::Center));
            chart.draw_series(std::iter::once(Text::new(
                "no pair of bodies to keep apart (one arm, no obstacles)".to_string(),
                (0.5 * (x0 + x1), 0.5 * (y0 + y1)),
                style,
            )))?;
            return Ok(());
        };
        let line = PALETTE[0].stroke_width(2);
        chart
            .draw_series(
                segments(&curve.points)
                    .into_iter()
                    .filter(|p| p.len() > 1)
                    .map(move |p| PathElement::new(p, line)),
            )?
            .label(curve.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], line));
        if let Some(&(t, d)) = curve
            .points
            .iter()
            .filter(|p| finite_point(**p))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        {
            let style = (FAMILY, LABEL)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Bottom));
            chart.draw_series([EmptyElement::at((t, d))
                + Circle::new((0, 0), 6, PALETTE[0].filled())
                + Text::new(
                    format!("smallest {} cm at {}", number(d * 100.0), seconds(t)),
                    (9, -9),
                    style,
                )])?;
        }
        let margin_label = format!("margin {} cm", number(self.margin * 100.0));
        let occupied = curve
            .points
            .iter()
            .copied()
            .chain(own.iter().copied())
            .chain([
                (x0, self.margin),
                (0.5 * (x0 + x1), self.margin),
                (x1, self.margin),
            ]);
        let mut labels: Vec<&str> = vec![&margin_label, &curve.label];
        if let Some(c) = own_curve {
            labels.push(&c.label);
        }
        legend::draw(&mut chart, occupied, (x0, x1, y0, y1), &labels)
    }
}

/// A duration with at most two decimals: `1.25 s`.
fn secs_short(t: f64) -> String {
    seconds(t)
}

/// The corners of an arrow head with its tip at (0, 0), pointing from pixel `from` to
/// pixel `to`.
fn arrow_head(from: (i32, i32), to: (i32, i32)) -> Vec<(i32, i32)> {
    let (dx, dy) = (f64::from(to.0 - from.0), f64::from(to.1 - from.1));
    let len = dx.hypot(dy);
    let (ux, uy) = if len > 0.0 {
        (dx / len, dy / len)
    } else {
        (1.0, 0.0)
    };
    let (l, w) = (13.0, 5.5);
    let corner = |s: f64| {
        (
            (-l * ux - s * w * uy).round() as i32,
            (-l * uy + s * w * ux).round() as i32,
        )
    };
    vec![(0, 0), corner(1.0), corner(-1.0)]
}

/// The keys of the legend strip.
#[derive(Debug, Clone, Copy)]
enum Key {
    Bar,
    MinTf,
    Hold,
    Sync,
    After,
    LowerBound,
    Makespan,
}

impl Key {
    /// Draws the key with its left end at pixel `(x, y)` of `area`.
    fn draw<DB: Backend>(self, area: &Area<DB>, (x, y): (i32, i32)) -> Result<(), DrawError> {
        let colour = PALETTE[0];
        match self {
            Self::Bar => {
                area.draw(&Rectangle::new(
                    [(x, y - 9), (x + 26, y + 9)],
                    colour.mix(0.8).filled(),
                ))?;
            }
            Self::MinTf => {
                area.draw(&Rectangle::new(
                    [(x, y - 9), (x + 26, y + 9)],
                    colour.mix(0.8).filled(),
                ))?;
                area.draw(&PathElement::new(
                    vec![(x + 17, y - 12), (x + 17, y + 12)],
                    BLACK.stroke_width(3),
                ))?;
            }
            Self::Hold => {
                let corners = [(x, y - 5), (x + 26, y + 5)];
                area.draw(&Rectangle::new(corners, colour.mix(0.25).filled()))?;
                area.draw(&Rectangle::new(corners, colour.stroke_width(1)))?;
            }
            Self::Sync => {
                area.draw(&PathElement::new(
                    vec![(x + 13, y - 12), (x + 13, y + 12)],
                    SYNC.stroke_width(3),
                ))?;
                area.draw(&Circle::new((x + 13, y), 5, SYNC.filled()))?;
            }
            Self::After => {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 26, y)],
                    AFTER.stroke_width(2),
                ))?;
                area.draw(&Polygon::new(
                    vec![(x + 28, y), (x + 16, y - 5), (x + 16, y + 5)],
                    AFTER.filled(),
                ))?;
            }
            Self::LowerBound => {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 11, y)],
                    LOWER_BOUND.stroke_width(3),
                ))?;
                area.draw(&PathElement::new(
                    vec![(x + 17, y), (x + 28, y)],
                    LOWER_BOUND.stroke_width(3),
                ))?;
            }
            Self::Makespan => {
                for k in 0..4 {
                    area.draw(&PathElement::new(
                        vec![(x + 8 * k, y), (x + 8 * k + 4, y)],
                        MAKESPAN.stroke_width(2),
                    ))?;
                }
            }
        }
        Ok(())
    }
}
