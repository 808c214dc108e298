//! Fig. 3: one arm drawn every [`POSTURE_INTERVAL`] of simulated time, its end-effector
//! path, its base and goals, at equal scale on both axes.

use super::axes::{Point, axis_range, finite_point, segments, world_chart};
use super::error::DrawError;
use super::style::{FAMILY, GOAL, MARK, NOTE, PATH, TITLE, seconds, time_colour};
use super::view::ArmView;
use super::{Area, Backend, Figure, Sample, legend};
use plotters::prelude::*;

/// Interval between the postures drawn in `fig3_<arm>.png` \[s\].
pub const POSTURE_INTERVAL: f64 = 0.5;

/// Fig. 3 of one arm.
pub(super) struct Fig3<'a>(pub(super) &'a ArmView<'a>);

impl Figure for Fig3<'_> {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError> {
        fig3(root, self.0)
    }
}

/// Fig. 3: the arm every 0.5 s, the end-effector path and the goals, at equal scale.
fn fig3<DB: Backend>(root: &Area<DB>, view: &ArmView<'_>) -> Result<(), DrawError> {
    let root = root.titled(
        &format!(
            "Arm “{}”: posture every {}, end-effector path",
            view.name(),
            seconds(POSTURE_INTERVAL)
        ),
        (FAMILY, TITLE),
    )?;

    let postures: Vec<(f64, Vec<Point>)> = posture_samples(view)
        .into_iter()
        .filter_map(|s| view.points(s).map(|p| (s.t, p)))
        .collect();
    let path: Vec<Point> = view.samples().iter().map(|s| (s.x.x, s.x.y)).collect();
    let goals = view.goals();
    let base = view.spec.arm.base();
    let base = (base.x, base.y);

    let all: Vec<Point> = postures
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
        let anno = chart.draw_series(std::iter::once(PathElement::new(points.clone(), line)))?;
        if k == 0 || k + 1 == postures.len() {
            anno.label(format!("posture at t = {}", seconds(*t)))
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (22, 0)], line)
                        + Circle::new((11, 0), 4, line.filled())
                });
        }
        chart.draw_series(
            points
                .iter()
                .map(|p| Circle::new(*p, 4, ShapeStyle::from(&colour).filled())),
        )?;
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
        )?
        .label("end-effector path")
        .legend(move |c| legend::line_key(c, path_style));
    if let Some(start) = path.iter().copied().find(|p| finite_point(*p)) {
        chart
            .draw_series(std::iter::once(Circle::new(start, 6, path_style)))?
            .label("end-effector start")
            .legend(move |(x, y)| Circle::new((x + 11, y), 5, path_style));
    }

    legend::draw_bases(&mut chart, [base])?
        .label("base")
        .legend(legend::base_key);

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
        }))?
        .label("goal")
        .legend(move |c| legend::goal_key(c, goal_style));

    if view.samples().is_empty() {
        chart.draw_series(std::iter::once(Text::new(
            "no samples".to_string(),
            (0.5 * (x0 + x1), 0.5 * (y0 + y1)),
            (FAMILY, NOTE).into_font().color(&MARK),
        )))?;
    }

    // The widest time label stands in for the actual ones.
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
        .flat_map(|(_, p)| legend::densify(p, 12))
        .chain(path.iter().copied())
        .chain(goals.iter().copied())
        .chain(std::iter::once(base));
    legend::draw(&mut chart, occupied, (x0, x1, y0, y1), &labels)
}

/// The samples whose postures are drawn: one every [`POSTURE_INTERVAL`] from the first,
/// and the last one.
fn posture_samples<'a>(view: &ArmView<'a>) -> Vec<&'a Sample> {
    let tol = if view.dt.is_finite() && view.dt > 0.0 {
        0.5 * view.dt
    } else {
        1e-9
    };
    let samples = &view.trace.samples;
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
