//! The cell figure, `fig_cell.png`: the whole cell at equal scale, with the obstacles,
//! every arm at [`CELL_SNAPSHOTS`] instants spread over the run, the end-effector paths,
//! the goals and the bases.

use super::axes::{Point, axis_range, finite_point, segments, world_chart};
use super::error::DrawError;
use super::style::{
    FAMILY, MARK, OBSTACLE_EDGE, OBSTACLE_FILL, PALETTE, TITLE, number, seconds, shade,
};
use super::view;
use super::{Area, ArmTrace, Backend, Figure, Sample, Trace, legend};
use kairos_scenario::{ArmSpec, Obstacle, Scenario};
use plotters::prelude::*;

/// Number of instants, evenly spaced from the first to the last sample, at which
/// `fig_cell.png` draws every arm.
pub const CELL_SNAPSHOTS: usize = 5;
/// Points of the polygon that draws a circular obstacle.
const CIRCLE_POINTS: usize = 64;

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

    /// The joint positions at the sample nearest to `t` with a finite time and posture, if
    /// it lies within `tolerance` of `t`.
    fn snapshot(&self, t: f64, tolerance: f64) -> Option<Vec<Point>> {
        let dof = self.spec.arm.dof();
        let mut best: Option<(f64, &Sample)> = None;
        for s in self.samples() {
            let d = (s.t - t).abs();
            let usable = d <= tolerance && s.state.q.iter().take(dof).all(|v| v.is_finite());
            if usable && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, s));
            }
        }
        best.and_then(|(_, s)| view::joint_points(self.spec, &s.state.q))
    }

    /// The end-effector path.
    fn path(&self) -> Vec<Point> {
        self.samples().iter().map(|s| (s.x.x, s.x.y)).collect()
    }

    /// Goals to mark: the trace's, else the scenario's.
    fn goals(&self) -> Vec<Point> {
        view::goals(self.spec, self.trace)
    }

    /// The base's position \[m\].
    fn base(&self) -> Point {
        let b = self.spec.arm.base();
        (b.x, b.y)
    }
}

/// The data of `fig_cell.png`.
pub(super) struct CellView<'a> {
    name: &'a str,
    obstacles: &'a [Obstacle],
    arms: Vec<CellArm<'a>>,
    /// Snapshot instants \[s\]: [`CELL_SNAPSHOTS`] from the first to the last finite sample
    /// time of any arm, one if they coincide, none without samples.
    times: Vec<f64>,
    /// How far from a snapshot instant a sample may lie to be drawn there \[s\]: half the
    /// spacing of the instants, so that an arm whose recording stops early is not drawn at
    /// later instants.
    tolerance: f64,
}

impl<'a> CellView<'a> {
    /// The trace's arms with their specs (`specs[i]` for `trace.arms[i]`), then the
    /// scenario's arms the trace does not have.
    pub(super) fn new(scenario: &'a Scenario, trace: &'a Trace, specs: &[&'a ArmSpec]) -> Self {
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
fn obstacle_outline(obstacle: &Obstacle) -> Option<Vec<Point>> {
    let points: Vec<Point> = match obstacle {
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

/// One drawn posture: fraction of the run (for its shade) and joint points.
type Snapshot = (f64, Vec<Point>);

impl Figure for CellView<'_> {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError> {
        fig_cell(root, self)
    }
}

/// The cell: obstacles, every arm at the snapshot instants, end-effector paths, goals and
/// bases, at equal scale.
fn fig_cell<DB: Backend>(root: &Area<DB>, cell: &CellView<'_>) -> Result<(), DrawError> {
    let title = if cell.times.is_empty() {
        format!("Cell “{}”: initial postures (no samples)", cell.name)
    } else {
        let list: Vec<String> = cell.times.iter().map(|t| number(*t)).collect();
        format!("Cell “{}”: arms at t = {} s", cell.name, list.join(", "))
    };
    let root = root.titled(&title, (FAMILY, TITLE))?;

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
                view::joint_points(arm.spec, &arm.spec.q0)
                    .map(|p| vec![(1.0, p)])
                    .unwrap_or_default()
            } else {
                shots
            }
        })
        .collect();
    let paths: Vec<Vec<Point>> = cell.arms.iter().map(CellArm::path).collect();
    let goals: Vec<Vec<Point>> = cell.arms.iter().map(CellArm::goals).collect();
    let outlines: Vec<Vec<Point>> = cell.obstacles.iter().filter_map(obstacle_outline).collect();
    let max_radius = cell
        .arms
        .iter()
        .flat_map(|a| a.spec.arm.links().iter().map(|l| l.radius))
        .filter(|r| r.is_finite() && *r > 0.0)
        .fold(0.0, f64::max);

    let all: Vec<Point> = postures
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
    chart.draw_series(
        outlines
            .iter()
            .map(|p| Polygon::new(p.clone(), OBSTACLE_FILL.filled())),
    )?;
    chart.draw_series(outlines.iter().map(|p| {
        let mut closed = p.clone();
        closed.extend(p.first().copied());
        PathElement::new(closed, edge)
    }))?;

    // End-effector paths, thin, under the postures.
    for (arm, path) in cell.arms.iter().zip(&paths) {
        let style = ShapeStyle::from(&arm.colour.mix(0.8)).stroke_width(1);
        chart.draw_series(
            segments(path)
                .into_iter()
                .filter(|p| p.len() > 1)
                .map(|p| PathElement::new(p, style)),
        )?;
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
            chart.draw_series(links.iter().map(|(a, b, w)| {
                PathElement::new(vec![*a, *b], ShapeStyle::from(&colour).stroke_width(*w))
            }))?;
            chart.draw_series(links.iter().flat_map(|(a, b, w)| {
                let r = (w / 2).max(1);
                [Circle::new(*a, r, fill), Circle::new(*b, r, fill)]
            }))?;
            let dot = widths.iter().copied().min().unwrap_or(3).div_ceil(5).max(1);
            chart.draw_series(
                points
                    .iter()
                    .skip(1)
                    .map(|p| Circle::new(*p, dot, WHITE.filled())),
            )?;
        }
    }

    // Goals, numbered per arm when it has several.
    for (arm, goals) in cell.arms.iter().zip(&goals) {
        let style = ShapeStyle::from(&arm.colour).stroke_width(3);
        let font = (FAMILY, 14).into_font().color(&arm.colour);
        let several = goals.len() > 1;
        chart.draw_series(goals.iter().enumerate().map(|(k, g)| {
            let text = if several {
                format!("{}", k + 1)
            } else {
                String::new()
            };
            EmptyElement::at(*g)
                + Cross::new((0, 0), 8, style)
                + Text::new(text, (8, -20), font.clone())
        }))?;
    }

    // Bases on top.
    legend::draw_bases(&mut chart, cell.arms.iter().map(CellArm::base))?;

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
        legend::entry(&mut chart, &label, move |c| legend::line_key(c, line))?;
        labels.push(label);
    }
    if let (Some(first), Some(last), true) =
        (cell.times.first(), cell.times.last(), cell.times.len() > 1)
    {
        let label = format!("pale → full: t = {} → {}", number(*first), seconds(*last));
        legend::entry(&mut chart, &label, |(x, y)| {
            let step = |k: i32| {
                let c = shade(RGBColor(70, 70, 70), f64::from(k) / 3.0);
                Rectangle::new([(6 * k, -5), (6 * k + 5, 5)], c.filled())
            };
            EmptyElement::at((x, y)) + step(0) + step(1) + step(2) + step(3)
        })?;
        labels.push(label);
    }
    let thin = ShapeStyle::from(&MARK).stroke_width(1);
    legend::entry(&mut chart, "end-effector path", move |c| {
        legend::line_key(c, thin)
    })?;
    let cross = ShapeStyle::from(&MARK).stroke_width(3);
    let goal_label = if goals.iter().any(|g| g.len() > 1) {
        "goal (task number)"
    } else {
        "goal"
    };
    legend::entry(&mut chart, goal_label, move |c| legend::goal_key(c, cross))?;
    legend::entry(&mut chart, "base", legend::base_key)?;
    labels.extend(["end-effector path", goal_label, "base"].map(String::from));
    if !outlines.is_empty() {
        legend::entry(&mut chart, "obstacle", |(x, y)| {
            Rectangle::new([(x + 2, y - 6), (x + 20, y + 6)], OBSTACLE_FILL.filled())
        })?;
        labels.push("obstacle".to_string());
    }

    let occupied = postures
        .iter()
        .flatten()
        .flat_map(|(_, p)| legend::densify(p, 12))
        .chain(paths.iter().flatten().copied())
        .chain(goals.iter().flatten().copied())
        .chain(outlines.iter().flat_map(|p| legend::densify(p, 2)))
        .chain(cell.arms.iter().map(CellArm::base));
    let label_refs: Vec<&str> = labels.iter().map(String::as_str).collect();
    legend::draw(&mut chart, occupied, (x0, x1, y0, y1), &label_refs)
}
