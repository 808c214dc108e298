//! The running plan of a cell: per arm its timed, possibly warped, tasks, and the arms held
//! for a time not known.

use crate::Path;
use crate::problem::{Problem, Schedule};
use crate::timeline::{Motion, Timeline};
use kairos_control::warp::TimeMap;
use kairos_control::{Retime, TimedTask};
use kairos_model::JVec;
use kairos_model::TaskTiming;
use std::sync::Arc;

/// One task of the running plan: what the controllers execute.
#[derive(Debug, Clone)]
pub struct PlanTask {
    /// Planned start and duration \[s\] (of its current motion), and the actual arrival
    /// (where its time map ends).
    pub timing: TaskTiming,
    /// Actual time → planned time.
    pub map: TimeMap,
    /// Its path in normalised time.
    pub path: Arc<Path>,
}

/// The running plan of a cell: per arm its tasks.
#[derive(Debug, Clone)]
pub struct Plan {
    q0: Vec<JVec>,
    /// Per arm (scenario order), per task.
    pub arms: Vec<Vec<PlanTask>>,
    /// Per arm: held for a time not known, standing at this posture (see [`Plan::stand`]).
    standing: Vec<Option<JVec>>,
}

impl Plan {
    /// The plan a schedule starts with (`timing`: per arm its timed tasks).
    pub fn new(problem: &Problem, timing: &[Vec<TimedTask>], schedule: &Schedule) -> Self {
        let arms: Vec<Vec<PlanTask>> = timing
            .iter()
            .zip(&schedule.timelines)
            .map(|(tasks, line)| {
                tasks
                    .iter()
                    .zip(line.motions())
                    .map(|(t, m)| PlanTask {
                        timing: t.timing(),
                        map: TimeMap::identity(),
                        path: m.path.clone(),
                    })
                    .collect()
            })
            .collect();
        Self {
            q0: problem.arms.iter().map(|a| a.q0).collect(),
            standing: vec![None; arms.len()],
            arms,
        }
    }

    /// Arm `arm` is held for a time not known, standing at `q` (`None`: it moves again).
    /// Every re-timing while it stands certifies the other arms against it standing there
    /// for good, whatever its cause.
    pub fn stand(&mut self, arm: usize, q: Option<JVec>) {
        if let Some(s) = self.standing.get_mut(arm) {
            *s = q;
        }
    }

    /// Applies one arm's re-timing as its controller does (`ArmController::retime`), with
    /// the new paths of restarted tasks.
    pub fn apply(&mut self, arm: usize, change: &Retime, path: Option<&Arc<Path>>) {
        let Some(p) = self
            .arms
            .get_mut(arm)
            .and_then(|a| a.get_mut(change.task()))
        else {
            return;
        };
        match *change {
            Retime::Warp { .. } | Retime::Stop { .. } | Retime::Go { .. } => {
                if let Ok(Some(arrival)) =
                    change.apply_to(&mut p.map, p.timing.start + p.timing.t_f)
                {
                    p.timing.arrival = arrival;
                }
            }
            Retime::Restart { start, t_f, .. } | Retime::Resume { start, t_f, .. } => {
                p.timing.start = start;
                p.timing.t_f = t_f;
                p.map = TimeMap::identity();
                p.timing.arrival = start + t_f;
                if let Some(path) = path {
                    p.path = path.clone();
                }
            }
        }
    }

    /// Arm `arm`'s timeline: its timed, possibly warped, motions.
    pub fn timeline(&self, arm: usize) -> Timeline {
        let mut line = Timeline::new(self.q0[arm]);
        for p in &self.arms[arm] {
            let mut m = Motion::new(p.timing.start, p.timing.t_f, p.path.clone());
            if !p.map.is_identity() {
                m.warp = Some(Arc::new((p.map.clone(), p.timing.arrival)));
            }
            line.push(m);
        }
        line
    }

    /// Where arm `arm` stands, if it is held for a time not known ([`Plan::stand`]).
    pub(super) fn stands(&self, arm: usize) -> Option<JVec> {
        self.standing.get(arm).copied().flatten()
    }
}
