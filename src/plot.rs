//! The paper's figures for one recorded run, as PNG files.
//!
//! [`figures`] writes
//!
//! - `fig_cell.png`, when the scenario has more than one arm or any obstacle: the whole
//!   cell at equal scale, with the obstacles, every arm at [`CELL_SNAPSHOTS`] instants
//!   spread over the run, the end-effector paths and the goals;
//! - `fig2_tbg.png`: the time-base generator `ξ(t)` and `ξ̇(t)` for `t_f = 1, 3, 5 s`;
//! - per arm, `fig3_<arm>.png`: the arm drawn every 0.5 s of simulated time, its
//!   end-effector path and goals, at equal scale on both axes;
//! - per arm, `fig4_<arm>.png`: the subtask objective `Q(q)` over time;
//! - per arm, `fig5_<arm>.png`: end-effector position, velocity and `Σ q̇ᵢ²` over time.
//!
//! Text is rendered with the DejaVu Sans font embedded in the binary (registered with
//! plotters as family `"sans-serif"`), so no system font is needed. Non-finite values are
//! left out of the plots (lines break there); empty or constant series get a non-empty
//! axis range; an arm without samples gets empty axes with a "no samples" note.

use crate::trace::{ArmTrace, Sample, Trace};
use kairos_control::{Controller, Subtask, Tbg};
use kairos_scenario::{ArmSpec, Obstacle, Scenario};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Pixel size of `fig_cell.png`.
pub const FIG_CELL_SIZE: (u32, u32) = (1200, 700);
/// Pixel size of `fig2_tbg.png`.
pub const FIG2_SIZE: (u32, u32) = (1200, 800);
/// Pixel size of `fig3_<arm>.png`.
pub const FIG3_SIZE: (u32, u32) = (1000, 800);
/// Pixel size of `fig4_<arm>.png`.
pub const FIG4_SIZE: (u32, u32) = (900, 600);
/// Pixel size of `fig5_<arm>.png`.
pub const FIG5_SIZE: (u32, u32) = (1200, 900);

/// Interval between the postures drawn in `fig3_<arm>.png` [s].
pub const POSTURE_INTERVAL: f64 = 0.5;
/// Number of instants, evenly spaced from the first to the last sample, at which
/// `fig_cell.png` draws every arm.
pub const CELL_SNAPSHOTS: usize = 5;
/// Points of the polygon that draws a circular obstacle.
const CIRCLE_POINTS: usize = 64;

/// β of the generator in `fig2_tbg.png` when no arm uses the TBG controller.
const DEFAULT_BETA: f64 = 0.5;
/// Motion durations shown in `fig2_tbg.png` [s].
const FIG2_T_F: [f64; 3] = [1.0, 3.0, 5.0];
/// Time span of `fig2_tbg.png` [s].
const FIG2_SPAN: f64 = 6.0;
/// Samples per curve in `fig2_tbg.png`.
const FIG2_POINTS: usize = 1201;

/// The font family every text uses; the embedded font is registered under this name.
const FAMILY: &str = "sans-serif";
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
const GRID_BOLD: RGBColor = RGBColor(205, 205, 205);
const MARK: RGBColor = RGBColor(120, 120, 120);
const GOAL: RGBColor = RGBColor(214, 39, 40);
const OBSTACLE_FILL: RGBColor = RGBColor(208, 208, 208);
const OBSTACLE_EDGE: RGBColor = RGBColor(140, 140, 140);
const PATH: RGBColor = RGBColor(255, 127, 14);
/// Posture colour at the start and at the end of the run.
const EARLY: (f64, f64, f64) = (175.0, 198.0, 232.0);
const LATE: (f64, f64, f64) = (8.0, 38.0, 110.0);

/// Why figures could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output directory could not be created.
    #[error("{}: {source}", path.display())]
    Io {
        /// The directory.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The embedded font could not be loaded.
    #[error("the embedded font could not be loaded")]
    Font,
    /// Drawing or encoding one figure failed (this includes failing to write the file).
    #[error("{}: {message}", path.display())]
    Draw {
        /// The figure's file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// An arm of the trace has no counterpart in the scenario.
    #[error("arm `{name}` of the trace is not in scenario `{scenario}`")]
    UnknownArm {
        /// The arm's name in the trace.
        name: String,
        /// The scenario's name.
        scenario: String,
    },
}

/// Writes the paper's figures for one run into `out` (created if missing); returns the
/// files written: `fig_cell.png` (only for a scenario with more than one arm or with
/// obstacles), `fig2_tbg.png`, then `fig3_`, `fig4_` and `fig5_<arm>.png` for each arm of
/// the trace in order.
///
/// Arms of the trace are matched to the scenario's by name, or by position when no name
/// matches. Characters of an arm name other than ASCII letters, digits, `-` and `_` are
/// replaced by `_` in file names.
pub fn figures(scenario: &Scenario, trace: &Trace, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    register_font()?;
    std::fs::create_dir_all(out).map_err(|source| PlotError::Io {
        path: out.to_path_buf(),
        source,
    })?;

    let beta = scenario
        .arms
        .iter()
        .find_map(|a| match &a.controller {
            Controller::Tbg(c) => Some(c.beta),
            Controller::Apf(_) => None,
        })
        .filter(|b| *b > 0.0 && *b < 1.0)
        .unwrap_or(DEFAULT_BETA);

    let specs = trace
        .arms
        .iter()
        .enumerate()
        .map(|(i, arm)| {
            scenario
                .arms
                .iter()
                .find(|s| s.name == arm.name)
                .or_else(|| scenario.arms.get(i))
                .ok_or_else(|| PlotError::UnknownArm {
                    name: arm.name.clone(),
                    scenario: scenario.name.clone(),
                })
        })
        .collect::<Result<Vec<&ArmSpec>, PlotError>>()?;

    let mut written = Vec::new();
    if scenario.arms.len() > 1 || !scenario.obstacles.is_empty() {
        let cell = CellView::new(scenario, trace, &specs);
        let path = out.join("fig_cell.png");
        render(&path, FIG_CELL_SIZE, |root| fig_cell(root, &cell))?;
        written.push(path);
    }

    let path = out.join("fig2_tbg.png");
    render(&path, FIG2_SIZE, |root| fig2(root, beta))?;
    written.push(path);

    for (arm, spec) in trace.arms.iter().zip(specs) {
        let view = ArmView::new(spec, arm, trace.dt);
        let stem = file_stem(&arm.name);

        let path = out.join(format!("fig3_{stem}.png"));
        render(&path, FIG3_SIZE, |root| fig3(root, &view))?;
        written.push(path);

        let path = out.join(format!("fig4_{stem}.png"));
        render(&path, FIG4_SIZE, |root| fig4(root, &view))?;
        written.push(path);

        let path = out.join(format!("fig5_{stem}.png"));
        render(&path, FIG5_SIZE, |root| fig5(root, &view))?;
        written.push(path);
    }
    Ok(written)
}

/// Registers the embedded font once per process.
fn register_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, FONT).is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// A file-name-safe form of an arm name.
fn file_stem(name: &str) -> String {
    let stem: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if stem.is_empty() {
        "arm".to_string()
    } else {
        stem
    }
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
/// Drawing errors of one figure, as text.
type Drawn = Result<(), String>;

fn msg<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Draws one figure on a white canvas and writes it to `path`.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Drawn,
) -> Result<(), PlotError> {
    let fail = |message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(msg).map_err(fail)?;
    draw(&root).map_err(fail)?;
    root.present().map_err(msg).map_err(fail)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Data helpers
// ---------------------------------------------------------------------------------------

/// An axis range `[lo, hi]` with `lo < hi`, both finite, covering the finite `values`
/// with a margin of `pad` times the span on each side. Empty input gives `[0, 1]`; a
/// constant (or numerically constant) series gets a range around its value.
fn axis_range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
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
fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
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

fn finite_point(p: (f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

/// Colour of a posture at fraction `f ∈ [0, 1]` of the run.
fn time_colour(f: f64) -> RGBColor {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let mix = |a: f64, b: f64| (a + (b - a) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(
        mix(EARLY.0, LATE.0),
        mix(EARLY.1, LATE.1),
        mix(EARLY.2, LATE.2),
    )
}

/// Formats a time for labels: `1.5 s`, `2 s`.
fn seconds(t: f64) -> String {
    format!("{} s", number(t))
}

/// A value with at most two decimals and no trailing zeros: `1.5`, `2`, never `-0`.
fn number(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// Widens the narrower axis of `ranges` (`x0, x1, y0, y1`) about its centre so that a
/// metre spans as many pixels on both axes of a plotting area of `size` pixels.
/// Axis ranges `(x0, x1, y0, y1)` [m].
type Ranges = (f64, f64, f64, f64);

/// A chart of the world plane in metres.
type WorldChart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A chart in world metres at equal scale on both axes (the narrower range widened to the
/// plotting area's aspect), with its mesh drawn; returns the chart and its final ranges.
fn world_chart<'a, 'b>(
    root: &'a Area<'b>,
    ranges: (f64, f64, f64, f64),
) -> Result<(WorldChart<'a, 'b>, Ranges), String> {
    let build = |(x0, x1, y0, y1): (f64, f64, f64, f64)| {
        ChartBuilder::on(root)
            .margin(15)
            .margin_right(25)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
    };
    let size = build(ranges).map_err(msg)?.plotting_area().dim_in_pixel();
    let r = equal_scale(ranges, size);
    let (x0, x1, y0, y1) = r;
    let mut chart = build(r).map_err(msg)?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .x_label_formatter(&|v| tick_label(*v, x1 - x0))
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .max_light_lines(4)
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .light_line_style(GRID_LIGHT)
        .bold_line_style(GRID_BOLD)
        .draw()
        .map_err(msg)?;
    Ok((chart, r))
}

fn equal_scale(ranges: (f64, f64, f64, f64), size: (u32, u32)) -> (f64, f64, f64, f64) {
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

/// Points along a polyline, `per_segment` per segment, for legend placement.
fn densify(points: &[(f64, f64)], per_segment: usize) -> Vec<(f64, f64)> {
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
fn legend_position(
    points: impl Iterator<Item = (f64, f64)>,
    ranges: (f64, f64, f64, f64),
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

/// One arm's data as the figures need it.
struct ArmView<'a> {
    spec: &'a ArmSpec,
    trace: &'a ArmTrace,
    /// Control period [s], for tolerances.
    dt: f64,
    /// Task arrival times [s].
    arrivals: Vec<f64>,
}

impl<'a> ArmView<'a> {
    fn new(spec: &'a ArmSpec, trace: &'a ArmTrace, dt: f64) -> Self {
        let arrivals = spec
            .timed_tasks()
            .unwrap_or_default()
            .iter()
            .map(|t| t.arrival())
            .filter(|t| t.is_finite())
            .collect();
        Self {
            spec,
            trace,
            dt,
            arrivals,
        }
    }

    fn samples(&self) -> &[Sample] {
        &self.trace.samples
    }

    fn name(&self) -> &str {
        &self.trace.name
    }

    /// `(t, f(sample))` for every sample.
    fn series(&self, f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
        self.samples().iter().map(|s| (s.t, f(s))).collect()
    }

    /// The time axis: the samples' span (or `[0, 1]` without samples).
    fn time_range(&self) -> (f64, f64) {
        axis_range(self.samples().iter().map(|s| s.t), 0.0)
    }

    /// Goals to mark: the trace's, else the scenario's.
    fn goals(&self) -> Vec<(f64, f64)> {
        let goals: Vec<(f64, f64)> = if self.trace.goals.is_empty() {
            self.spec
                .tasks
                .iter()
                .map(|t| (t.goal.x, t.goal.y))
                .collect()
        } else {
            self.trace.goals.iter().map(|g| (g.x, g.y)).collect()
        };
        goals.into_iter().filter(|g| finite_point(*g)).collect()
    }

    /// The samples whose postures are drawn: one every [`POSTURE_INTERVAL`] from the first,
    /// and the last one.
    fn posture_samples(&self) -> Vec<&'a Sample> {
        let tol = if self.dt.is_finite() && self.dt > 0.0 {
            0.5 * self.dt
        } else {
            1e-9
        };
        let samples = &self.trace.samples;
        let mut picked: Vec<&Sample> = Vec::new();
        let Some(t0) = samples.iter().map(|s| s.t).find(|t| t.is_finite()) else {
            return picked;
        };
        let mut next = t0;
        for s in samples.iter().filter(|s| s.t.is_finite()) {
            if s.t + tol >= next {
                picked.push(s);
                let k = ((s.t + tol - t0) / POSTURE_INTERVAL).floor() + 1.0;
                next = t0 + k * POSTURE_INTERVAL;
            }
        }
        if let (Some(last), Some(drawn)) = (
            samples.iter().rev().find(|s| s.t.is_finite()),
            picked.last(),
        ) && last.t - drawn.t >= 0.5 * POSTURE_INTERVAL
        {
            picked.push(last);
        }
        picked
    }

    /// Joint positions `p_0 … p_n` at one sample, or `None` if any is non-finite.
    fn points(&self, s: &Sample) -> Option<Vec<(f64, f64)>> {
        let kin = self.spec.arm.kinematics(&s.state.q);
        let pts: Vec<(f64, f64)> = kin.points().iter().map(|p| (p.x, p.y)).collect();
        pts.iter().all(|p| finite_point(*p)).then_some(pts)
    }

    fn subtask_label(&self) -> &'static str {
        match self.spec.subtask {
            Subtask::None => "Q = 0 (no subtask)",
            Subtask::JointTarget { .. } => "Q = ½ Σ wᵢ (qᵢ* − qᵢ)²  [rad²]",
            Subtask::Manipulability => "Q = √det(J J^T)  [m²]",
            Subtask::JointLimits(_) => "Q (joint-limit objective)",
            Subtask::Clearance(_) => "Q (obstacle potential)",
        }
    }

    fn subtask_name(&self) -> &'static str {
        match self.spec.subtask {
            Subtask::None => "none",
            Subtask::JointTarget { .. } => "joint target, minimised",
            Subtask::Manipulability => "manipulability, maximised",
            Subtask::JointLimits(_) => "joint limits, minimised",
            Subtask::Clearance(_) => "obstacle clearance, minimised",
        }
    }
}

// ---------------------------------------------------------------------------------------
// Time plots
// ---------------------------------------------------------------------------------------

/// One curve of a time plot.
struct Curve {
    label: String,
    colour: RGBColor,
    points: Vec<(f64, f64)>,
}

impl Curve {
    fn new(label: impl Into<String>, colour: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            colour,
            points,
        }
    }
}

/// A panel with time on the x axis.
struct TimePanel<'a> {
    caption: &'a str,
    x_desc: &'a str,
    y_desc: &'a str,
    /// Time axis; `None` fits the curves.
    x_range: Option<(f64, f64)>,
    /// Value axis; `None` fits the curves.
    y_range: Option<(f64, f64)>,
    curves: Vec<Curve>,
    /// Vertical marks `(t, colour, label)`; the first mark of each non-empty label goes to
    /// the legend.
    marks: Vec<(f64, RGBColor, String)>,
    /// Text shown in the middle of the panel (e.g. "no samples").
    note: Option<&'a str>,
}

fn time_panel(area: &Area<'_>, panel: TimePanel<'_>) -> Drawn {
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
        builder.caption(panel.caption, (FAMILY, 20));
    }
    let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(msg)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_desc)
        .y_desc(panel.y_desc)
        .x_label_formatter(&|v| tick_label(*v, x1 - x0))
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .max_light_lines(4)
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .light_line_style(GRID_LIGHT)
        .bold_line_style(GRID_BOLD)
        .draw()
        .map_err(msg)?;

    let mut legend = false;
    let mut labelled: Vec<String> = Vec::new();
    for (t, colour, label) in &panel.marks {
        if !(t.is_finite() && *t >= x0 && *t <= x1) {
            continue;
        }
        let style = ShapeStyle::from(colour).stroke_width(1);
        let anno = chart
            .draw_series(DashedLineSeries::new(vec![(*t, y0), (*t, y1)], 7, 5, style))
            .map_err(msg)?;
        if !label.is_empty() && !labelled.contains(label) {
            labelled.push(label.clone());
            legend = true;
            anno.label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
        }
    }

    for curve in &panel.curves {
        let style = ShapeStyle::from(&curve.colour).stroke_width(2);
        let parts = segments(&curve.points);
        let lone: Vec<(f64, f64)> = parts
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
            )
            .map_err(msg)?
            .label(curve.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
        legend = true;
        chart
            .draw_series(lone.into_iter().map(|p| Circle::new(p, 3, style.filled())))
            .map_err(msg)?;
    }

    if let Some(note) = panel.note {
        chart
            .draw_series(std::iter::once(Text::new(
                note.to_string(),
                (0.5 * (x0 + x1), 0.5 * (y0 + y1)),
                (FAMILY, 22).into_font().color(&MARK),
            )))
            .map_err(msg)?;
    }

    if legend {
        let mut labels: Vec<&str> = labelled.iter().map(String::as_str).collect();
        labels.extend(panel.curves.iter().map(|c| c.label.as_str()));
        let points = panel.curves.iter().flat_map(|c| c.points.iter().copied());
        let position = legend_position(
            points,
            (x0, x1, y0, y1),
            chart.plotting_area().dim_in_pixel(),
            &labels,
        );
        chart
            .configure_series_labels()
            .position(position)
            .background_style(WHITE.mix(0.85))
            .border_style(GRID_BOLD)
            .label_font((FAMILY, 15))
            .draw()
            .map_err(msg)?;
    }
    Ok(())
}

/// Arrival marks of an arm's tasks.
fn arrival_marks(view: &ArmView<'_>) -> Vec<(f64, RGBColor, String)> {
    view.arrivals
        .iter()
        .map(|t| (*t, MARK, "task arrival".to_string()))
        .collect()
}

fn no_samples(view: &ArmView<'_>) -> Option<&'static str> {
    view.samples().is_empty().then_some("no samples")
}

// ---------------------------------------------------------------------------------------
// The figures
// ---------------------------------------------------------------------------------------

/// One arm of `fig_cell.png`.
struct CellArm<'a> {
    spec: &'a ArmSpec,
    /// The arm's recording; `None` for an arm of the scenario missing from the trace.
    trace: Option<&'a ArmTrace>,
    colour: RGBColor,
}

impl CellArm<'_> {
    fn samples(&self) -> &[Sample] {
        self.trace.map_or(&[], |t| t.samples.as_slice())
    }

    /// Joint positions `p_0 … p_n` at posture `q`, or `None` if any is non-finite.
    fn points(&self, q: &kairos_model::JVec) -> Option<Vec<(f64, f64)>> {
        let kin = self.spec.arm.kinematics(q);
        let pts: Vec<(f64, f64)> = kin.points().iter().map(|p| (p.x, p.y)).collect();
        pts.iter().all(|p| finite_point(*p)).then_some(pts)
    }

    /// The joint positions at the sample nearest to `t` with a finite time and posture, if
    /// it lies within `tolerance` of `t`.
    fn snapshot(&self, t: f64, tolerance: f64) -> Option<Vec<(f64, f64)>> {
        let dof = self.spec.arm.dof();
        let mut best: Option<(f64, &Sample)> = None;
        for s in self.samples() {
            let d = (s.t - t).abs();
            let usable = d <= tolerance && s.state.q.iter().take(dof).all(|v| v.is_finite());
            if usable && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, s));
            }
        }
        best.and_then(|(_, s)| self.points(&s.state.q))
    }

    /// The end-effector path.
    fn path(&self) -> Vec<(f64, f64)> {
        self.samples().iter().map(|s| (s.x.x, s.x.y)).collect()
    }

    /// Goals to mark: the trace's, else the scenario's.
    fn goals(&self) -> Vec<(f64, f64)> {
        let goals: Vec<(f64, f64)> = match self.trace {
            Some(t) if !t.goals.is_empty() => t.goals.iter().map(|g| (g.x, g.y)).collect(),
            _ => self
                .spec
                .tasks
                .iter()
                .map(|t| (t.goal.x, t.goal.y))
                .collect(),
        };
        goals.into_iter().filter(|g| finite_point(*g)).collect()
    }

    fn base(&self) -> (f64, f64) {
        let b = self.spec.arm.base();
        (b.x, b.y)
    }
}

/// The data of `fig_cell.png`.
struct CellView<'a> {
    name: &'a str,
    obstacles: &'a [Obstacle],
    arms: Vec<CellArm<'a>>,
    /// Snapshot instants [s]: [`CELL_SNAPSHOTS`] from the first to the last finite sample
    /// time of any arm, one if they coincide, none without samples.
    times: Vec<f64>,
    /// How far from a snapshot instant a sample may lie to be drawn there [s]: half the
    /// spacing of the instants, so that an arm whose recording stops early is not drawn at
    /// later instants.
    tolerance: f64,
}

impl<'a> CellView<'a> {
    /// The trace's arms with their specs (`specs[i]` for `trace.arms[i]`), then the
    /// scenario's arms the trace does not have.
    fn new(scenario: &'a Scenario, trace: &'a Trace, specs: &[&'a ArmSpec]) -> Self {
        let mut arms: Vec<CellArm<'a>> = trace
            .arms
            .iter()
            .zip(specs)
            .map(|(t, spec)| CellArm {
                spec,
                trace: Some(t),
                colour: BLACK,
            })
            .collect();
        for spec in &scenario.arms {
            if !arms.iter().any(|a| std::ptr::eq(a.spec, spec)) {
                arms.push(CellArm {
                    spec,
                    trace: None,
                    colour: BLACK,
                });
            }
        }
        for (k, arm) in arms.iter_mut().enumerate() {
            arm.colour = PALETTE[k % PALETTE.len()];
        }

        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in arms.iter().flat_map(|a| a.samples()) {
            if s.t.is_finite() {
                lo = lo.min(s.t);
                hi = hi.max(s.t);
            }
        }
        let times = if lo > hi {
            Vec::new()
        } else if hi - lo <= 1e-9 * hi.abs().max(1.0) || CELL_SNAPSHOTS < 2 {
            vec![hi]
        } else {
            let last = (CELL_SNAPSHOTS - 1) as f64;
            (0..CELL_SNAPSHOTS)
                .map(|k| lo + (hi - lo) * (k as f64 / last))
                .collect()
        };
        let tolerance = if times.len() > 1 {
            let half = 0.5 * (hi - lo) / (times.len() - 1) as f64;
            // Up to one control period more, for rounding of sample times.
            let dt = if trace.dt.is_finite() && trace.dt > 0.0 {
                trace.dt
            } else {
                0.0
            };
            half + dt
        } else {
            f64::MAX
        };
        Self {
            name: &scenario.name,
            obstacles: &scenario.obstacles,
            arms,
            times,
            tolerance,
        }
    }
}

/// The outline of an obstacle as a polygon; `None` if a value is non-finite.
fn obstacle_outline(obstacle: &Obstacle) -> Option<Vec<(f64, f64)>> {
    let points: Vec<(f64, f64)> = match obstacle {
        Obstacle::Circle { center, radius } => (0..CIRCLE_POINTS)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / CIRCLE_POINTS as f64;
                (center.x + radius * a.cos(), center.y + radius * a.sin())
            })
            .collect(),
        Obstacle::Box {
            center,
            half_extents,
            angle,
        } => {
            let (sin, cos) = angle.sin_cos();
            [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
                .iter()
                .map(|(sx, sy)| {
                    let (u, v) = (sx * half_extents.x, sy * half_extents.y);
                    (center.x + cos * u - sin * v, center.y + sin * u + cos * v)
                })
                .collect()
        }
    };
    points.iter().all(|p| finite_point(*p)).then_some(points)
}

/// An arm's colour at fraction `f ∈ [0, 1]` of the run: pale at the start, full at the end
/// (opaque, so later postures cover earlier ones cleanly).
fn shade(colour: RGBColor, f: f64) -> RGBColor {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let amount = 0.22 + 0.78 * f;
    let mix = |c: u8| {
        (255.0 + (f64::from(c) - 255.0) * amount)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    RGBColor(mix(colour.0), mix(colour.1), mix(colour.2))
}

type Point = (f64, f64);
/// One drawn posture: fraction of the run (for its shade) and joint points.
type Snapshot = (f64, Vec<Point>);

/// The cell: obstacles, every arm at the snapshot instants, end-effector paths, goals and
/// bases, at equal scale.
fn fig_cell(root: &Area<'_>, cell: &CellView<'_>) -> Drawn {
    let title = if cell.times.is_empty() {
        format!("Cell “{}”: initial postures (no samples)", cell.name)
    } else {
        let list: Vec<String> = cell.times.iter().map(|t| number(*t)).collect();
        format!("Cell “{}”: arms at t = {} s", cell.name, list.join(", "))
    };
    let root = root.titled(&title, (FAMILY, 24)).map_err(msg)?;

    // Postures per arm: (fraction of the run, joint points). An arm without a usable
    // sample is drawn at its initial posture.
    let last = cell.times.len().saturating_sub(1).max(1) as f64;
    let postures: Vec<Vec<Snapshot>> = cell
        .arms
        .iter()
        .map(|arm| {
            let shots: Vec<Snapshot> = cell
                .times
                .iter()
                .enumerate()
                .filter_map(|(k, t)| {
                    let f = if cell.times.len() > 1 {
                        k as f64 / last
                    } else {
                        1.0
                    };
                    arm.snapshot(*t, cell.tolerance).map(|p| (f, p))
                })
                .collect();
            if shots.is_empty() {
                arm.points(&arm.spec.q0)
                    .map(|p| vec![(1.0, p)])
                    .unwrap_or_default()
            } else {
                shots
            }
        })
        .collect();
    let paths: Vec<Vec<(f64, f64)>> = cell.arms.iter().map(CellArm::path).collect();
    let goals: Vec<Vec<(f64, f64)>> = cell.arms.iter().map(CellArm::goals).collect();
    let outlines: Vec<Vec<(f64, f64)>> =
        cell.obstacles.iter().filter_map(obstacle_outline).collect();
    let max_radius = cell
        .arms
        .iter()
        .flat_map(|a| a.spec.arm.links().iter().map(|l| l.radius))
        .filter(|r| r.is_finite() && *r > 0.0)
        .fold(0.0, f64::max);

    let all: Vec<(f64, f64)> = postures
        .iter()
        .flatten()
        .flat_map(|(_, p)| p.iter().copied())
        .chain(paths.iter().flatten().copied())
        .chain(goals.iter().flatten().copied())
        .chain(outlines.iter().flatten().copied())
        .chain(cell.arms.iter().map(CellArm::base))
        .filter(|p| finite_point(*p))
        .collect();
    let (mut x0, mut x1) = axis_range(all.iter().map(|p| p.0), 0.04);
    let (mut y0, mut y1) = axis_range(all.iter().map(|p| p.1), 0.06);
    let pad = max_radius.min(0.1 * (x1 - x0).max(y1 - y0));
    (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);

    let (mut chart, (x0, x1, y0, y1)) = world_chart(&root, (x0, x1, y0, y1))?;

    // Pixels per metre, for the links' capsule diameters.
    let (w_px, _) = chart.plotting_area().dim_in_pixel();
    let px_per_m = f64::from(w_px) / (x1 - x0);
    let width = |radius: f64| {
        let w = 2.0 * radius * px_per_m;
        if w.is_finite() && w > 0.0 {
            w.round().clamp(2.0, 60.0) as u32
        } else {
            3
        }
    };

    // Obstacles.
    let edge = ShapeStyle::from(&OBSTACLE_EDGE).stroke_width(2);
    chart
        .draw_series(
            outlines
                .iter()
                .map(|p| Polygon::new(p.clone(), OBSTACLE_FILL.filled())),
        )
        .map_err(msg)?;
    chart
        .draw_series(outlines.iter().map(|p| {
            let mut closed = p.clone();
            closed.extend(p.first().copied());
            PathElement::new(closed, edge)
        }))
        .map_err(msg)?;

    // End-effector paths, thin, under the postures.
    for (arm, path) in cell.arms.iter().zip(&paths) {
        let style = ShapeStyle::from(&arm.colour.mix(0.8)).stroke_width(1);
        chart
            .draw_series(
                segments(path)
                    .into_iter()
                    .filter(|p| p.len() > 1)
                    .map(|p| PathElement::new(p, style)),
            )
            .map_err(msg)?;
    }

    // Postures: snapshot by snapshot, so later ones lie on top of every arm's earlier ones.
    // Each link is a capsule: a segment as wide as the link's diameter, rounded at both
    // ends; small white dots mark the joints.
    let widths: Vec<Vec<u32>> = cell
        .arms
        .iter()
        .map(|a| a.spec.arm.links().iter().map(|l| width(l.radius)).collect())
        .collect();
    let shots = postures.iter().map(Vec::len).max().unwrap_or(0);
    for k in 0..shots {
        for ((arm, shots), widths) in cell.arms.iter().zip(&postures).zip(&widths) {
            let Some((f, points)) = shots.get(k) else {
                continue;
            };
            let colour = shade(arm.colour, *f);
            let fill = ShapeStyle::from(&colour).filled();
            let links: Vec<(Point, Point, u32)> = points
                .windows(2)
                .zip(widths)
                .map(|(pair, w)| (pair[0], pair[1], *w))
                .collect();
            chart
                .draw_series(links.iter().map(|(a, b, w)| {
                    PathElement::new(vec![*a, *b], ShapeStyle::from(&colour).stroke_width(*w))
                }))
                .map_err(msg)?;
            chart
                .draw_series(links.iter().flat_map(|(a, b, w)| {
                    let r = (w / 2).max(1);
                    [Circle::new(*a, r, fill), Circle::new(*b, r, fill)]
                }))
                .map_err(msg)?;
            let dot = widths.iter().copied().min().unwrap_or(3).div_ceil(5).max(1);
            chart
                .draw_series(
                    points
                        .iter()
                        .skip(1)
                        .map(|p| Circle::new(*p, dot, WHITE.filled())),
                )
                .map_err(msg)?;
        }
    }

    // Goals, numbered per arm when it has several.
    for (arm, goals) in cell.arms.iter().zip(&goals) {
        let style = ShapeStyle::from(&arm.colour).stroke_width(3);
        let font = (FAMILY, 14).into_font().color(&arm.colour);
        let several = goals.len() > 1;
        chart
            .draw_series(goals.iter().enumerate().map(|(k, g)| {
                let text = if several {
                    format!("{}", k + 1)
                } else {
                    String::new()
                };
                EmptyElement::at(*g)
                    + Cross::new((0, 0), 8, style)
                    + Text::new(text, (8, -20), font.clone())
            }))
            .map_err(msg)?;
    }

    // Bases on top.
    chart
        .draw_series(cell.arms.iter().map(|a| {
            EmptyElement::at(a.base())
                + Rectangle::new([(-7, -7), (7, 7)], ShapeStyle::from(&BLACK).filled())
        }))
        .map_err(msg)?;

    // Legend: one entry per arm, then the markers.
    let mut labels: Vec<String> = Vec::new();
    for (arm, shots) in cell.arms.iter().zip(&postures) {
        let label = if arm.samples().is_empty() || cell.times.is_empty() {
            format!("{} (initial posture)", arm.spec.name)
        } else if shots.is_empty() {
            format!("{} (no finite posture)", arm.spec.name)
        } else {
            arm.spec.name.clone()
        };
        let line = ShapeStyle::from(&arm.colour).stroke_width(6);
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(msg)?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], line));
        labels.push(label);
    }
    if let (Some(first), Some(last), true) =
        (cell.times.first(), cell.times.last(), cell.times.len() > 1)
    {
        let label = format!("pale → full: t = {} → {}", number(*first), seconds(*last));
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(msg)?
            .label(label.as_str())
            .legend(|(x, y)| {
                let step = |k: i32| {
                    let c = shade(RGBColor(70, 70, 70), f64::from(k) / 3.0);
                    Rectangle::new([(6 * k, -5), (6 * k + 5, 5)], c.filled())
                };
                EmptyElement::at((x, y)) + step(0) + step(1) + step(2) + step(3)
            });
        labels.push(label);
    }
    let thin = ShapeStyle::from(&MARK).stroke_width(1);
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
        .map_err(msg)?
        .label("end-effector path")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], thin));
    let cross = ShapeStyle::from(&MARK).stroke_width(3);
    let goal_label = if goals.iter().any(|g| g.len() > 1) {
        "goal (task number)"
    } else {
        "goal"
    };
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
        .map_err(msg)?
        .label(goal_label)
        .legend(move |(x, y)| Cross::new((x + 11, y), 7, cross));
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
        .map_err(msg)?
        .label("base")
        .legend(|(x, y)| Rectangle::new([(x + 5, y - 6), (x + 17, y + 6)], BLACK.filled()));
    labels.extend(["end-effector path", goal_label, "base"].map(String::from));
    if !outlines.is_empty() {
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(msg)?
            .label("obstacle")
            .legend(|(x, y)| {
                Rectangle::new([(x + 2, y - 6), (x + 20, y + 6)], OBSTACLE_FILL.filled())
            });
        labels.push("obstacle".to_string());
    }

    let occupied = postures
        .iter()
        .flatten()
        .flat_map(|(_, p)| densify(p, 12))
        .chain(paths.iter().flatten().copied())
        .chain(goals.iter().flatten().copied())
        .chain(outlines.iter().flat_map(|p| densify(p, 2)))
        .chain(cell.arms.iter().map(CellArm::base));
    let label_refs: Vec<&str> = labels.iter().map(String::as_str).collect();
    let position = legend_position(
        occupied,
        (x0, x1, y0, y1),
        chart.plotting_area().dim_in_pixel(),
        &label_refs,
    );
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(GRID_BOLD)
        .label_font((FAMILY, 15))
        .draw()
        .map_err(msg)?;
    Ok(())
}

/// Fig. 2: the time-base generator for three durations.
fn fig2(root: &Area<'_>, beta: f64) -> Drawn {
    let root = root
        .titled(
            &format!("Time-base generator ξ(t), β = {beta}"),
            (FAMILY, 26),
        )
        .map_err(msg)?;
    let panels = root.split_evenly((2, 1));
    let (Some(top), Some(bottom)) = (panels.first(), panels.get(1)) else {
        return Err("cannot split the figure".to_string());
    };

    let mut xi = Vec::new();
    let mut xi_dot = Vec::new();
    let mut marks = Vec::new();
    for (k, t_f) in FIG2_T_F.iter().enumerate() {
        let Ok(tbg) = Tbg::new(beta, *t_f) else {
            continue;
        };
        let colour = PALETTE[k % PALETTE.len()];
        let ts = (0..FIG2_POINTS).map(|i| FIG2_SPAN * i as f64 / (FIG2_POINTS - 1) as f64);
        let points: Vec<_> = ts.map(|t| (t, tbg.eval(t))).collect();
        let label = format!("t_f = {}", seconds(*t_f));
        xi.push(Curve::new(
            label.clone(),
            colour,
            points.iter().map(|(t, p)| (*t, p.xi)).collect(),
        ));
        xi_dot.push(Curve::new(
            label,
            colour,
            points.iter().map(|(t, p)| (*t, p.xi_dot)).collect(),
        ));
        marks.push((*t_f, colour, String::new()));
    }
    // The marks at t_f share their curve's colour and stay out of the legend.
    time_panel(
        top,
        TimePanel {
            caption: "ξ(t): 1 at t = 0, 0 from t_f on",
            x_desc: "t [s]",
            y_desc: "ξ [-]",
            x_range: Some((0.0, FIG2_SPAN)),
            y_range: Some((-0.05, 1.05)),
            curves: xi,
            marks: marks.clone(),
            note: None,
        },
    )?;
    time_panel(
        bottom,
        TimePanel {
            caption: "dξ/dt = −γ (ξ (1 − ξ))^β",
            x_desc: "t [s]",
            y_desc: "dξ/dt [1/s]",
            x_range: Some((0.0, FIG2_SPAN)),
            y_range: None,
            curves: xi_dot,
            marks,
            note: None,
        },
    )
}

/// Fig. 3: the arm every 0.5 s, the end-effector path and the goals, at equal scale.
fn fig3(root: &Area<'_>, view: &ArmView<'_>) -> Drawn {
    let root = root
        .titled(
            &format!(
                "Arm “{}”: posture every {}, end-effector path",
                view.name(),
                seconds(POSTURE_INTERVAL)
            ),
            (FAMILY, 24),
        )
        .map_err(msg)?;

    let postures: Vec<(f64, Vec<(f64, f64)>)> = view
        .posture_samples()
        .into_iter()
        .filter_map(|s| view.points(s).map(|p| (s.t, p)))
        .collect();
    let path: Vec<(f64, f64)> = view.samples().iter().map(|s| (s.x.x, s.x.y)).collect();
    let goals = view.goals();
    let base = view.spec.arm.base();
    let base = (base.x, base.y);

    let all: Vec<(f64, f64)> = postures
        .iter()
        .flat_map(|(_, p)| p.iter().copied())
        .chain(path.iter().copied())
        .chain(goals.iter().copied())
        .chain(std::iter::once(base))
        .filter(|p| finite_point(*p))
        .collect();
    let (x0, x1) = axis_range(all.iter().map(|p| p.0), 0.08);
    let (y0, y1) = axis_range(all.iter().map(|p| p.1), 0.08);

    let (mut chart, (x0, x1, y0, y1)) = world_chart(&root, (x0, x1, y0, y1))?;

    // Postures, oldest (light) first so later ones are drawn on top.
    let (t_first, t_last) = match (postures.first(), postures.last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => (0.0, 0.0),
    };
    let frac = |t: f64| {
        if t_last > t_first {
            (t - t_first) / (t_last - t_first)
        } else {
            1.0
        }
    };
    for (k, (t, points)) in postures.iter().enumerate() {
        let colour = time_colour(frac(*t));
        let line = ShapeStyle::from(&colour).stroke_width(3);
        let anno = chart
            .draw_series(std::iter::once(PathElement::new(points.clone(), line)))
            .map_err(msg)?;
        if k == 0 || k + 1 == postures.len() {
            anno.label(format!("posture at t = {}", seconds(*t)))
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (22, 0)], line)
                        + Circle::new((11, 0), 4, line.filled())
                });
        }
        chart
            .draw_series(
                points
                    .iter()
                    .map(|p| Circle::new(*p, 4, ShapeStyle::from(&colour).filled())),
            )
            .map_err(msg)?;
    }

    // End-effector path.
    let path_style = ShapeStyle::from(&PATH).stroke_width(2);
    let parts = segments(&path);
    chart
        .draw_series(
            parts
                .iter()
                .filter(|p| p.len() > 1)
                .map(|p| PathElement::new(p.clone(), path_style)),
        )
        .map_err(msg)?
        .label("end-effector path")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], path_style));
    if let Some(start) = path.iter().copied().find(|p| finite_point(*p)) {
        chart
            .draw_series(std::iter::once(Circle::new(
                start,
                6,
                ShapeStyle::from(&PATH).stroke_width(2),
            )))
            .map_err(msg)?
            .label("end-effector start")
            .legend(move |(x, y)| {
                Circle::new((x + 11, y), 5, ShapeStyle::from(&PATH).stroke_width(2))
            });
    }

    // Base.
    chart
        .draw_series(std::iter::once(
            EmptyElement::at(base)
                + Rectangle::new([(-7, -7), (7, 7)], ShapeStyle::from(&BLACK).filled()),
        ))
        .map_err(msg)?
        .label("base")
        .legend(|(x, y)| Rectangle::new([(x + 5, y - 6), (x + 17, y + 6)], BLACK.filled()));

    // Goals.
    let goal_style = ShapeStyle::from(&GOAL).stroke_width(3);
    let label_font = (FAMILY, 16).into_font().color(&GOAL);
    let several = goals.len() > 1;
    chart
        .draw_series(goals.iter().enumerate().map(|(k, g)| {
            let text = if several {
                format!("goal {}", k + 1)
            } else {
                "goal".to_string()
            };
            EmptyElement::at(*g)
                + Cross::new((0, 0), 9, goal_style)
                + Circle::new((0, 0), 12, ShapeStyle::from(&GOAL).stroke_width(2))
                + Text::new(text, (14, -24), label_font.clone())
        }))
        .map_err(msg)?
        .label("goal")
        .legend(move |(x, y)| Cross::new((x + 11, y), 7, goal_style));

    if view.samples().is_empty() {
        chart
            .draw_series(std::iter::once(Text::new(
                "no samples".to_string(),
                (0.5 * (x0 + x1), 0.5 * (y0 + y1)),
                (FAMILY, 22).into_font().color(&MARK),
            )))
            .map_err(msg)?;
    }

    let mut labels = vec![
        "posture at t = 00.00 s",
        "end-effector path",
        "end-effector start",
        "base",
        "goal",
    ];
    if postures.len() > 1 {
        labels.push("posture at t = 00.00 s");
    }
    let occupied = postures
        .iter()
        .flat_map(|(_, p)| densify(p, 12))
        .chain(path.iter().copied())
        .chain(goals.iter().copied())
        .chain(std::iter::once(base));
    let position = legend_position(
        occupied,
        (x0, x1, y0, y1),
        chart.plotting_area().dim_in_pixel(),
        &labels,
    );
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(GRID_BOLD)
        .label_font((FAMILY, 15))
        .draw()
        .map_err(msg)?;
    Ok(())
}

/// Fig. 4: the subtask objective over time.
fn fig4(root: &Area<'_>, view: &ArmView<'_>) -> Drawn {
    let root = root
        .titled(
            &format!(
                "Arm “{}”: subtask objective ({})",
                view.name(),
                view.subtask_name()
            ),
            (FAMILY, 24),
        )
        .map_err(msg)?;
    time_panel(
        &root,
        TimePanel {
            caption: "",
            x_desc: "t [s]",
            y_desc: view.subtask_label(),
            x_range: Some(view.time_range()),
            y_range: None,
            curves: vec![Curve::new(
                "Q(q)",
                PALETTE[0],
                view.series(|s| s.command.subtask),
            )],
            marks: arrival_marks(view),
            note: no_samples(view),
        },
    )
}

/// Fig. 5: end-effector position and velocity, and the joint-speed measure, over time.
fn fig5(root: &Area<'_>, view: &ArmView<'_>) -> Drawn {
    let root = root
        .titled(
            &format!("Arm “{}”: end-effector and joint motion", view.name()),
            (FAMILY, 24),
        )
        .map_err(msg)?;
    let panels = root.split_evenly((3, 1));
    let (Some(a), Some(b), Some(c)) = (panels.first(), panels.get(1), panels.get(2)) else {
        return Err("cannot split the figure".to_string());
    };
    let t_range = Some(view.time_range());
    let dof = view.trace.dof.min(kairos_model::MAX_JOINTS);

    time_panel(
        a,
        TimePanel {
            caption: "(a) end-effector position",
            x_desc: "t [s]",
            y_desc: "position [m]",
            x_range: t_range,
            y_range: None,
            curves: vec![
                Curve::new("x", PALETTE[0], view.series(|s| s.x.x)),
                Curve::new("y", PALETTE[1], view.series(|s| s.x.y)),
            ],
            marks: arrival_marks(view),
            note: no_samples(view),
        },
    )?;
    time_panel(
        b,
        TimePanel {
            caption: "(b) end-effector velocity",
            x_desc: "t [s]",
            y_desc: "velocity [m/s]",
            x_range: t_range,
            y_range: None,
            curves: vec![
                Curve::new("vx", PALETTE[0], view.series(|s| s.v.x)),
                Curve::new("vy", PALETTE[1], view.series(|s| s.v.y)),
                Curve::new("|v|", BLACK, view.series(|s| s.v.x.hypot(s.v.y))),
            ],
            marks: arrival_marks(view),
            note: no_samples(view),
        },
    )?;
    time_panel(
        c,
        TimePanel {
            caption: "(c) sum of squared joint velocities",
            x_desc: "t [s]",
            y_desc: "Σ (dqᵢ/dt)²  [rad²/s²]",
            x_range: t_range,
            y_range: None,
            curves: vec![Curve::new(
                "Σ (dqᵢ/dt)²",
                PALETTE[2],
                view.series(|s| s.state.qd.iter().take(dof).map(|v| v * v).sum()),
            )],
            marks: arrival_marks(view),
            note: no_samples(view),
        },
    )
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
    fn stems_are_file_safe() {
        assert_eq!(file_stem("left arm/2"), "left_arm_2");
        assert_eq!(file_stem(""), "arm");
    }
}
