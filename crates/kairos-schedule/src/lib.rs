//! The scheduler of kairos: gives every task of every arm its start and arrival time so
//! that synchronised tasks arrive together, no joint torque exceeds its limit and no two
//! bodies come closer than a margin.
//!
//! It rests on the retiming property of the TBG controller, `q(t) = Q(t / t_f)`: each
//! task's path is computed once ([`Path`], step 1), torque limits give its minimal
//! duration in closed form ([`min_duration`], step 2), and any candidate `(start, t_f)` is a
//! rescaling whose clearance against the other arms is certified by conservative
//! advancement ([`check::pair`], step 3). [`schedule`] (step 4) assigns the times by
//! prioritised list scheduling.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

mod assign;
pub mod check;
pub mod explain;
mod law;
pub mod online;
mod path;
mod problem;
mod retime;
mod rollout;
pub mod stop;
mod timeline;

pub use assign::{
    CAP_FROM, DEFAULT_TIME_LIMIT, MAX_OPEN_NODES, Method, OptimizeOptions, OptimizeReport,
    PROBE_DURATION, PROBE_SAMPLES, SAMPLED_PROBE_TICKS, SAMPLED_TOLERANCE, SHAPE_TOLERANCE,
    SINGULARITY_FRACTION, TORQUE_RESERVE, cap_limited, schedule, schedule_with,
};
pub use law::Continuous;
pub use path::{PATH_SAMPLES, Path, PathError, SPEED_SAFETY, lever_arms, share_paths};
pub use problem::{
    ArmProblem, Problem, Schedule, ScheduleError, ScheduledTask, TaskProblem, TaskRef,
};
pub use retime::{TorqueInfeasible, min_duration, min_duration_at, torque_ratio};
pub use timeline::{Motion, Timeline};
