//! Helpers shared by the run pipeline's integration tests.
#![allow(dead_code)]

use kairos_scenario::{Coupling, Scenario, ScenarioError};
use kairos_schedule::Schedule;
use kairos_sim::metrics::Summary;
use kairos_sim::trace::Trace;
use kairos_sim::{Resolved, Timing};
use std::path::Path;

/// Loads a scenario shipped in `scenarios/`.
pub fn scenario(rel: &str) -> Scenario {
    Scenario::load(&kairos_test_support::scenario_path(rel)).unwrap_or_else(|e| panic!("{e}"))
}

/// Parses scenario text labelled `path`.
pub fn parse(path: &Path, text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse(path, text.to_owned())
}

/// The workspace root.
pub fn root() -> std::path::PathBuf {
    kairos_test_support::root()
}

/// Runs a scenario with a coupling and its file's timing; returns its summary and trace.
pub fn run(mut s: Scenario, coupling: Coupling) -> (Summary, Trace) {
    s.coupling = coupling;
    run_as_written(&s)
}

/// Schedules a TBG cell: its timing and schedule (panics if infeasible).
pub fn scheduled(s: &Scenario) -> (Timing, Schedule) {
    match kairos_sim::resolve(s) {
        Ok(Resolved {
            timing,
            schedule: Some(schedule),
        }) => (timing, schedule),
        Ok(_) => panic!("{}: not a TBG cell", s.name),
        Err(e) => panic!("{e}"),
    }
}

/// Runs a scenario in-process with `timing`; returns its summary and trace.
pub fn run_timed(s: &Scenario, timing: &Timing) -> (Summary, Trace) {
    kairos_sim::run_recorded(s, timing).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs a scenario in-process with its file's timing; returns its summary and trace.
pub fn run_as_written(s: &Scenario) -> (Summary, Trace) {
    let timing = Timing::as_written(s).unwrap_or_else(|e| panic!("{e}"));
    kairos_sim::run_recorded(s, &timing).unwrap_or_else(|e| panic!("{e}"))
}

/// Cubic Hermite interpolation of a trace's joint angles at time `t` (from its samples'
/// angles and rates, `dt` apart): O(dt⁴), so two runs compare at any time, not only at ticks.
pub fn q_at(trace: &kairos_sim::trace::ArmTrace, dt: f64, t: f64) -> kairos_model::JVec {
    let x = t / dt;
    let k = (x.floor() as usize).min(trace.samples.len() - 2);
    let s = x - k as f64;
    let (a, b) = (&trace.samples[k].state, &trace.samples[k + 1].state);
    let (s2, s3) = (s * s, s * s * s);
    a.q * (2.0 * s3 - 3.0 * s2 + 1.0)
        + a.qd * ((s3 - 2.0 * s2 + s) * dt)
        + b.q * (-2.0 * s3 + 3.0 * s2)
        + b.qd * ((s3 - s2) * dt)
}

/// The distance of `q` from the curve `plain` near its planned time `phi`: the smallest
/// joint-space distance to the interpolated curve within ±`span` s of it (golden section
/// on the distance, which is unimodal that close).
pub fn to_curve(
    plain: &kairos_sim::trace::ArmTrace,
    dt: f64,
    q: &kairos_model::JVec,
    phi: f64,
    span: f64,
) -> f64 {
    let d = |t: f64| (q - q_at(plain, dt, t)).norm();
    let (mut a, mut b) = ((phi - span).max(0.0), phi + span);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut e) = (b - g * (b - a), a + g * (b - a));
    for _ in 0..80 {
        if d(c) < d(e) {
            b = e;
        } else {
            a = c;
        }
        (c, e) = (b - g * (b - a), a + g * (b - a));
    }
    d(0.5 * (a + b))
}
