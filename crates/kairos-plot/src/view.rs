//! One arm's recording joined with its scenario spec, as the per-arm figures read it, and
//! the two look-ups the cell shares with them (joint points, goals).

use super::axes::{Point, axis_range, finite_point};
use super::{ArmTrace, Sample};
use kairos_model::JVec;
use kairos_scenario::ArmSpec;

/// One arm's data as the figures need it.
pub(super) struct ArmView<'a> {
    pub(super) spec: &'a ArmSpec,
    pub(super) trace: &'a ArmTrace,
    /// Control period \[s\], for tolerances.
    pub(super) dt: f64,
    /// Task arrival times \[s\].
    pub(super) arrivals: Vec<f64>,
}

impl<'a> ArmView<'a> {
    pub(super) fn new(spec: &'a ArmSpec, trace: &'a ArmTrace, dt: f64) -> Self {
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

    pub(super) fn samples(&self) -> &[Sample] {
        &self.trace.samples
    }

    pub(super) fn name(&self) -> &str {
        &self.trace.name
    }

    /// `(t, f(sample))` for every sample.
    pub(super) fn series(&self, f: impl Fn(&Sample) -> f64) -> Vec<Point> {
        self.samples().iter().map(|s| (s.t, f(s))).collect()
    }

    /// The time axis: the samples' span (or `[0, 1]` without samples).
    pub(super) fn time_range(&self) -> (f64, f64) {
        axis_range(self.samples().iter().map(|s| s.t), 0.0)
    }

    /// Goals to mark: the trace's, else the scenario's.
    pub(super) fn goals(&self) -> Vec<Point> {
        goals(self.spec, Some(self.trace))
    }

    /// Joint positions `p_0 … p_n` at one sample, or `None` if any is non-finite.
    pub(super) fn points(&self, s: &Sample) -> Option<Vec<Point>> {
        joint_points(self.spec, &s.state.q)
    }
}

/// Joint positions `p_0 … p_n` of `spec`'s arm at posture `q`, or `None` if any is
/// non-finite.
pub(super) fn joint_points(spec: &ArmSpec, q: &JVec) -> Option<Vec<Point>> {
    let kin = spec.arm.kinematics(q);
    let pts: Vec<Point> = kin.points().iter().map(|p| (p.x, p.y)).collect();
    pts.iter().all(|p| finite_point(*p)).then_some(pts)
}

/// The finite goals to mark for an arm: its recording's when it has any, else the
/// scenario's tasks'.
pub(super) fn goals(spec: &ArmSpec, trace: Option<&ArmTrace>) -> Vec<Point> {
    let goals: Vec<Point> = match trace {
        Some(t) if !t.goals.is_empty() => t.goals.iter().map(|g| (g.x, g.y)).collect(),
        _ => spec.tasks.iter().map(|t| (t.goal.x, t.goal.y)).collect(),
    };
    goals.into_iter().filter(|g| finite_point(*g)).collect()
}
