//! Step 5 — online re-timing of a running schedule.
//!
//! A disturbance (a task that may start only later, an arm stopped for a while) makes some
//! tasks later. [`retime`] propagates that through the cell's constraints — an arm's tasks
//! in order with their holds, `after`, sync groups — and changes only what must change:
//!
//! - a task not yet started moves its start (its `t_f` and path unchanged);
//! - a task under way whose sync group now arrives later is **warped**
//!   (`kairos_control::warp`): the same path, walked at a new rate so it arrives with its
//!   group — so its clearance check needs no new path, only the new time map;
//! - the rest of an interrupted motion is a new motion on a new path from where the arm
//!   stopped (computed by the caller, which knows the posture).
//!
//! The result is certified like a schedule: every pair of arms by the timed clearance
//! check of step 3 from now on, every warped motion's torque along its path (the warp adds
//! `φ'²` to the inertial part and `(φ''/φ') M q̇` to the torque), every new path against the
//! obstacles. Where the check fails, the disturbance's own delay grows in
//! [`RETRY_STEP`] steps (everything it affects moves with it) until it passes or
//! [`RETRY_LIMIT`] is spent. A deadline that can no longer be met, a sync member that can
//! no longer be slowed (arrived, or too close to its arrival) and a timing that could not
//! be certified are [`Note`]s: reported, never silent.
//!
//! The rooms: `plan` the running plan ([`Plan`], [`PlanTask`]); `propagate` the new
//! starts and arrivals through the constraints; `warp` a motion's blend window and its
//! torque; `certify` the re-timed plan's checks. Here: the disturbances ([`Cause`]), the
//! result ([`Outcome`], [`Note`]) and the retry loop ([`retime`]).

mod certify;
mod plan;
mod propagate;
mod warp;

pub use plan::{Plan, PlanTask};

use crate::Path;
use crate::problem::Problem;
use certify::{Retry, certify};
use kairos_control::Retime;
use kairos_model::JVec;
use propagate::propagate;
use std::sync::Arc;

/// Extra delay per retry when a re-timing fails its clearance check \[s\].
pub const RETRY_STEP: f64 = 0.05;
/// Most extra delay tried \[s\].
pub const RETRY_LIMIT: f64 = 3.0;

/// What happened, for the re-timer to act on.
#[derive(Debug, Clone)]
pub enum Cause {
    /// Task `task` of `arm` may start only at `earliest` (a late precondition).
    LateStart {
        /// Arm.
        arm: usize,
        /// Task.
        task: usize,
        /// Earliest start now \[s\].
        earliest: f64,
    },
    /// `arm` is stopped until `resume`; its motion under way (if any) restarts then. Its
    /// new path is not known yet (it depends on where the arm stops), so its partners are
    /// re-timed on the planned remaining duration and the resume re-times again.
    Pause {
        /// Arm.
        arm: usize,
        /// End of the stop \[s\] (for a stop of unknown length, the end assumed now). A stop
        /// of unknown length is one whose arm the plan has standing ([`Plan::stand`]): the
        /// other arms are certified against it standing there for good. A stop of known
        /// length leaves its arm out until its resume, certified then on its new path.
        resume: f64,
    },
    /// `arm`'s task `task` restarts now on `path` (from where the arm stopped), no shorter
    /// than `min_t_f`.
    Resume {
        /// Arm.
        arm: usize,
        /// Task.
        task: usize,
        /// The new path.
        path: Arc<Path>,
        /// Its torque- and cap-limited minimal duration \[s\].
        min_t_f: f64,
        /// Joint rates left at the restart (the controller cancels them as they decay).
        residual: JVec,
        /// Their decay rate [1/s].
        rate: f64,
    },
    /// `arm`'s task `task` stands on an open stop, assumed to rise by `change` (a
    /// [`Retime::Go`]): the others are re-timed around the arrival that gives, the change
    /// itself is not made (the arm is held for a time not known).
    Assume {
        /// Arm.
        arm: usize,
        /// Task.
        task: usize,
        /// The assumed change.
        change: Retime,
    },
    /// `arm`'s task `task`, under way, stops on its path: `change` is its
    /// [`Retime::Stop`] ([`crate::stop::plan_stop`]) or the [`Retime::Go`] that ends an open
    /// one; the others are re-timed around the motion's new arrival. A retry stands it longer.
    Stop {
        /// Arm.
        arm: usize,
        /// Task.
        task: usize,
        /// The stop.
        change: Retime,
    },
}

/// What a re-timing could not keep.
#[derive(Debug, Clone, PartialEq)]
pub enum NoteKind {
    /// A deadline is missed.
    Deadline,
    /// A sync group cannot arrive together.
    Sync,
    /// The new timing could not be certified (clearance or torque).
    Uncertified,
}

/// A reported shortfall of a re-timing.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// What kind.
    pub kind: NoteKind,
    /// Arm.
    pub arm: usize,
    /// Task.
    pub task: usize,
    /// Why, in words.
    pub reason: String,
}

/// A re-timing: the changes per arm (apply in order), the paths of restarted tasks, notes.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// `(arm, change)`, in arm then task order.
    pub changes: Vec<(usize, Retime)>,
    /// `(arm, task, path)` of restarted tasks on a new path.
    pub paths: Vec<(usize, usize, Arc<Path>)>,
    /// Shortfalls.
    pub notes: Vec<Note>,
    /// Delay added beyond the disturbance's own to pass the checks \[s\].
    pub extra: f64,
}

impl Outcome {
    /// Applies every change to `plan`, in order, a restarted task on its new path: the plan
    /// as it runs after this re-timing (what the certification checks, and what the
    /// re-timer keeps for the next disturbance).
    pub fn apply_to(&self, plan: &mut Plan) {
        for (arm, change) in &self.changes {
            let path = self
                .paths
                .iter()
                .find(|(a, k, _)| a == arm && *k == change.task())
                .map(|(_, _, p)| p);
            plan.apply(*arm, change, path);
        }
    }
}

/// Re-times `plan` at `now` (a tick time) for `cause`.
pub fn retime(problem: &Problem, plan: &Plan, now: f64, cause: &Cause) -> Outcome {
    let mut extra = 0.0;
    loop {
        // a stop is the stopped arm's own timing: the others are propagated around it
        let stop = match cause {
            Cause::Stop { arm, change, .. } | Cause::Assume { arm, change, .. } => {
                let change = match *change {
                    Retime::Go { task, at } => Retime::Go {
                        task,
                        at: at + extra,
                    },
                    other => other.resuming_later(extra),
                };
                let mut base = plan.clone();
                base.apply(*arm, &change, None);
                Some((*arm, change, base, matches!(cause, Cause::Stop { .. })))
            }
            _ => None,
        };
        let basis = stop.as_ref().map_or(plan, |s| &s.2);
        let mut out = propagate(problem, basis, now, cause, extra);
        if let Some((arm, change, _, true)) = stop {
            let at = out
                .changes
                .iter()
                .position(|c| c.0 >= arm)
                .unwrap_or(out.changes.len());
            out.changes.insert(at, (arm, change));
        }
        out.extra = extra;
        let mut trial = plan.clone();
        out.apply_to(&mut trial);
        let Some(failure) = certify(problem, &trial, now, &out, cause) else {
            return out;
        };
        match failure.retry {
            Retry::Later if extra + RETRY_STEP <= RETRY_LIMIT + 1e-9 => extra += RETRY_STEP,
            _ => {
                let (arm, task) = failure.task.unwrap_or_else(|| origin(cause));
                out.notes.push(Note {
                    kind: NoteKind::Uncertified,
                    arm,
                    task,
                    reason: failure.reason,
                });
                return out;
            }
        }
    }
}

fn origin(cause: &Cause) -> (usize, usize) {
    match *cause {
        Cause::LateStart { arm, task, .. }
        | Cause::Resume { arm, task, .. }
        | Cause::Stop { arm, task, .. }
        | Cause::Assume { arm, task, .. } => (arm, task),
        Cause::Pause { arm, .. } => (arm, 0),
    }
}
