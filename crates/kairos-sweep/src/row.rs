//! One variant run in-process, and its result row: status, reason, the scalar metrics and
//! the summary (without the multi-process `runtime` figures and the optimiser's wall time,
//! the only ones that vary).

use crate::file::{Sweep, Variant};
use crate::output::OutputError;
use kairos_log::LogOptions;
use kairos_scenario::Scenario;
use kairos_sim::runlog::{RunInfo, StartError};
use kairos_sim::{Parts, RunError, RunSpec, Summary};
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicUsize;

/// How a variant ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// It ran to the end.
    Ok,
    /// The scenario's validation refused the combination (e.g. the convergence condition).
    Refused,
    /// No timing exists (the scheduler's answer).
    Infeasible,
    /// The run failed (a singularity, a plant error).
    Failed,
}

impl Status {
    /// Its name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Refused => "refused",
            Self::Infeasible => "infeasible",
            Self::Failed => "failed",
        }
    }
}

/// The scalar metrics of a run (absent for a variant that did not run, or where the
/// cell has nothing to measure).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Largest arrival error over every task \[m\].
    pub arrival_error: Option<f64>,
    /// Largest spread, over the sync groups, of the times their tasks settle within 1 mm \[s\].
    pub sync_error: Option<f64>,
    /// Makespan over its collision-free lower bound.
    pub makespan_ratio: Option<f64>,
    /// Smallest measured clearance between two bodies (arm–arm, arm–obstacle) \[m\]: what
    /// the margin is for.
    pub min_clearance: Option<f64>,
    /// Ticks in contact, summed over the pairs.
    pub contacts: Option<u64>,
    /// Largest |τ_i| / τmax_i over the arms with limits.
    pub peak_torque_ratio: Option<f64>,
    /// The subtask objective `Q` at each arm's last arrival, smallest over the arms (the
    /// manipulability the motion ends in, for the manipulability subtask).
    #[serde(default)]
    pub subtask_end: Option<f64>,
    /// Tasks whose arrival error is over their arrival tolerance (a run that misses its
    /// goal is a row like any other: the sweep goes on).
    #[serde(default)]
    pub goal_misses: Option<u64>,
    /// Largest spread, over the sync groups, of the ticks at which their tasks arrive (the
    /// first tick at or after `start + t_f`, where the arrival error is measured) \[ticks\].
    #[serde(default)]
    pub sync_ticks: Option<u64>,
    /// Joints whose largest |τ| exceeded their limit, over the arms with limits.
    #[serde(default)]
    pub torque_violations: Option<u64>,
    /// Non-finite numbers among the figures the run reports (final states, torques, every
    /// task's and pair's figures, the schedule's); a state that turns non-finite mid-run
    /// fails the run instead (the plant refuses it).
    #[serde(default)]
    pub non_finite: Option<u64>,
    /// Limits broken during the run (the summary's `violations`: per arm and joint a torque
    /// above `tau_max` or an angle outside `joint_limits`, per arm its links overlapping);
    /// any makes `kairos run` exit 5.
    #[serde(default)]
    pub violations: Option<u64>,
    /// Smallest measured clearance between the links of one arm, over the arms whose links
    /// collide \[m\] (kept ≥ 0, not the margin).
    #[serde(default)]
    pub min_self_clearance: Option<f64>,
}

/// The metrics' names, in table order.
pub const METRICS: [&str; 13] = [
    "arrival_error",
    "sync_error",
    "makespan_ratio",
    "min_clearance",
    "contacts",
    "peak_torque_ratio",
    "subtask_end",
    "goal_misses",
    "sync_ticks",
    "torque_violations",
    "non_finite",
    "violations",
    "min_self_clearance",
];

impl Metrics {
    /// The metric values in [`METRICS`] order.
    pub fn values(&self) -> [Option<f64>; METRICS.len()] {
        [
            self.arrival_error,
            self.sync_error,
            self.makespan_ratio,
            self.min_clearance,
            self.contacts.map(|c| c as f64),
            self.peak_torque_ratio,
            self.subtask_end,
            self.goal_misses.map(|c| c as f64),
            self.sync_ticks.map(|c| c as f64),
            self.torque_violations.map(|c| c as f64),
            self.non_finite.map(|c| c as f64),
            self.violations.map(|c| c as f64),
            self.min_self_clearance,
        ]
    }

    fn of(scenario: &Scenario, s: &Summary) -> Self {
        let max = |it: &mut dyn Iterator<Item = f64>| {
            it.fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
        };
        let arrival_error = max(&mut s
            .arms
            .iter()
            .flat_map(|a| a.tasks.iter().map(|t| t.arrival_error)));
        let mut groups: std::collections::BTreeMap<&str, Vec<Option<f64>>> = Default::default();
        let mut ticks: std::collections::BTreeMap<&str, Vec<u64>> = Default::default();
        for (spec, arm) in scenario.arms.iter().zip(&s.arms) {
            for (t, ts) in spec.tasks.iter().zip(&arm.tasks) {
                if let Some(label) = &t.sync {
                    groups.entry(label).or_default().push(ts.time_within_1mm);
                    ticks
                        .entry(label)
                        .or_default()
                        .push(arrival_tick(ts.timing.arrival, s.dt));
                }
            }
        }
        let sync_ticks = ticks
            .values()
            .map(|g| g.iter().max().unwrap_or(&0) - g.iter().min().unwrap_or(&0))
            .max();
        let sync_error = groups
            .values()
            .map(|g| {
                let times: Option<Vec<f64>> = g.iter().copied().collect();
                times.map_or(f64::INFINITY, |t| {
                    let lo = t.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    hi - lo
                })
            })
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
        let min_of = |own: bool| {
            s.clearance
                .iter()
                .filter(|p| p.own == own)
                .map(|p| p.min)
                .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x))))
        };
        let (min_clearance, min_self_clearance) = (min_of(false), min_of(true));
        let contacts =
            (!s.clearance.is_empty()).then(|| s.clearance.iter().map(|p| p.contacts).sum());
        let peak_torque_ratio = max(&mut scenario.arms.iter().zip(&s.arms).flat_map(
            |(spec, arm)| {
                let lim: Vec<f64> = spec
                    .tau_max
                    .as_ref()
                    .map(|l| l.iter().copied().collect())
                    .unwrap_or_default();
                arm.max_torque
                    .iter()
                    .zip(lim)
                    .map(|(t, l)| t / l)
                    .collect::<Vec<_>>()
            },
        ));
        Self {
            arrival_error,
            sync_error,
            makespan_ratio: s
                .schedule
                .as_ref()
                .map(|sch| sch.figures.makespan / sch.figures.lower_bound),
            min_clearance,
            contacts,
            peak_torque_ratio,
            subtask_end: s
                .arms
                .iter()
                .filter_map(|a| a.tasks.last().map(|t| t.subtask_end))
                .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x)))),
            goal_misses: Some(s.misses().len() as u64),
            sync_ticks,
            torque_violations: scenario.arms.iter().any(|a| a.tau_max.is_some()).then(|| {
                scenario
                    .arms
                    .iter()
                    .zip(&s.arms)
                    .filter_map(|(spec, arm)| Some((spec.tau_max.as_ref()?, arm)))
                    .flat_map(|(lim, arm)| arm.max_torque.iter().zip(lim.iter()))
                    .filter(|(t, l)| t > l)
                    .count() as u64
            }),
            non_finite: Some(non_finite(s)),
            violations: Some(s.violations.len() as u64),
            min_self_clearance,
        }
    }
}

/// The tick at which the run measures an arrival at `arrival` \[s\]: the first tick `k` with
/// `k·dt ≥ arrival` (within the monitor's `1e-9·dt` tolerance), as `ArmMonitor` does.
fn arrival_tick(arrival: f64, dt: f64) -> u64 {
    let at = arrival - 1e-9 * dt;
    let mut k = (at / dt).ceil().max(0.0) as u64;
    while k > 0 && (k - 1) as f64 * dt >= at {
        k -= 1;
    }
    while (k as f64) * dt < at {
        k += 1;
    }
    k
}

/// How many of the numbers a summary reports are not finite (`time_within_1mm` may be
/// absent — a task that never settled — which is no number at all).
fn non_finite(s: &Summary) -> u64 {
    let mut values: Vec<f64> = Vec::new();
    if let Some(sch) = &s.schedule {
        values.extend([
            sch.figures.makespan,
            sch.figures.lower_bound,
            sch.figures.sequential_makespan,
            sch.figures.predicted_min_clearance,
        ]);
    }
    for p in &s.clearance {
        values.extend([p.min, p.time]);
    }
    for a in &s.arms {
        values.extend(a.final_q.iter().chain(&a.final_x).chain(&a.max_torque));
        for t in &a.tasks {
            values.extend([
                t.timing.start,
                t.timing.t_f,
                t.timing.arrival,
                t.arrival_error,
                t.peak_speed,
                t.peak_speed_time,
                t.max_joint_speed_after,
                t.subtask_start,
                t.subtask_end,
            ]);
            values.extend(t.time_within_1mm);
        }
    }
    values.iter().filter(|v| !v.is_finite()).count() as u64
}

/// One line of `results.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The variant's index.
    pub index: u64,
    /// The base scenario, when the sweep has several.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// The axes' values, by path.
    pub params: serde_json::Map<String, serde_json::Value>,
    /// Which repeat.
    pub repeat: u64,
    /// The variant's seed.
    pub seed: u64,
    /// How it ended.
    pub status: Status,
    /// Why it did not run (or failed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The scalar metrics.
    pub metrics: Metrics,
    /// The run's summary without `runtime`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary: Option<serde_json::Value>,
}

/// Runs a variant, logging it to `log` if given (an MCAP run log, as `kairos run` writes);
/// `Ok(None)` when `stop` interrupted it (it is not done). A log that cannot be written is
/// the environment's failure, not the variant's result: an error, never a row.
///
/// # Errors
/// [`OutputError::Log`] when the run log cannot be created or finished for an I/O reason;
/// everything else the variant meets is its row.
pub fn run(
    sweep: &Sweep,
    v: &Variant<'_>,
    stop: &AtomicUsize,
    log: Option<&std::path::Path>,
) -> Result<Option<Row>, OutputError> {
    let mut row = Row {
        index: v.index,
        base: (sweep.bases.len() > 1).then(|| v.base.label.clone()),
        params: sweep
            .axes
            .iter()
            .zip(&v.values)
            .map(|(a, val)| {
                (
                    a.path.clone(),
                    serde_json::to_value(val).unwrap_or(serde_json::Value::Null),
                )
            })
            .collect(),
        repeat: v.repeat,
        seed: v.seed,
        status: Status::Ok,
        reason: None,
        metrics: Metrics::default(),
        summary: None,
    };
    let mut fail = |status, reason: String| {
        row.status = status;
        row.reason = Some(reason);
        Ok(Some(row.clone()))
    };
    let text = match sweep.text(v) {
        Ok(t) => t,
        Err(e) => return fail(Status::Refused, e.to_string()),
    };
    // Positions in the variant's generated text mean nothing to the user: field and reason.
    let scenario = match Scenario::parse(&v.base.path, text) {
        Ok(s) => s,
        Err(e) => return fail(Status::Refused, format!("{}: {}", e.field, e.reason)),
    };
    let resolved = match kairos_sim::resolve(&scenario) {
        Ok(r) => r,
        Err(e) => return fail(Status::Infeasible, format!("{}: {}", e.field, e.reason)),
    };
    let spec = RunSpec::new(&scenario, &resolved);
    let mut plant = match spec.plant() {
        Ok(p) => p,
        Err(e @ RunError::Coupling(_)) => return fail(Status::Refused, e.to_string()),
        Err(e) => return fail(Status::Failed, e.to_string()),
    };
    let mut observer = match log {
        None => None,
        Some(path) => {
            // A variant run again (`--resume`) replaces its earlier, unfinished log (a
            // regular file: anything else put there is left, and refused by the log)
            for p in [path.to_path_buf(), kairos_files::partial_path(path)] {
                if std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file()) {
                    let _ = std::fs::remove_file(&p);
                }
            }
            let info = RunInfo {
                mode: kairos_sim::runlog::RunMode::InProcess,
                plant: scenario.plant,
                wait: "none".into(),
                wait_reason: None,
            };
            match spec.log(path, &LogOptions::default(), &info) {
                Ok(o) => Some(o),
                // the disk, not the variant: the sweep stops (--resume runs it again)
                Err(StartError::Create(e)) if e.is_io() => {
                    return Err(OutputError::Log(e.to_string()));
                }
                Err(e) => return fail(Status::Failed, format!("log: {e}")),
            }
        }
    };
    let parts = Parts {
        plant: Some(&mut *plant),
        observer: observer
            .as_mut()
            .map(|o| o as &mut dyn kairos_sim::Observer),
        stop: Some(stop),
        ..Parts::default()
    };
    let ended = match spec.execute(parts) {
        Ok(e) => e,
        Err(e) => return fail(Status::Failed, e.to_string()),
    };
    let mut summary = ended.summary;
    if let Some(o) = observer
        && let Err(e) = o.finish(&summary, ended.stopped.as_ref())
    {
        // the disk stops the sweep; a record the log refused (a diverged variant's NaN)
        // is the variant's result
        if e.is_io() {
            return Err(OutputError::Log(e.to_string()));
        }
        return fail(Status::Failed, format!("log: {e}"));
    }
    if ended.stopped.is_some() {
        return Ok(None);
    }
    summary.runtime = None;
    // The optimiser's wall time is not a result: the tables stay deterministic.
    if let Some(o) = summary.schedule.as_mut().and_then(|s| s.optimize.as_mut()) {
        o.seconds = 0.0;
    }
    row.metrics = Metrics::of(&scenario, &summary);
    row.summary = serde_json::to_value(&summary).ok();
    Ok(Some(row))
}

#[cfg(test)]
mod tests {
    use super::arrival_tick;

    #[test]
    fn an_arrival_is_measured_at_the_first_tick_at_or_after_it() {
        assert_eq!(arrival_tick(1.413, 1e-3), 1413);
        assert_eq!(arrival_tick(0.0035, 1e-3), 4);
        // Round-off above a tick boundary stays on that tick, as in the monitor.
        assert_eq!(arrival_tick(0.1 + 0.2, 1e-3), 300);
        assert_eq!(arrival_tick(0.0, 1e-3), 0);
    }
}
