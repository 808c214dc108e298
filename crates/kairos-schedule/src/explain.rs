//! Step 6 — why each task starts and lasts as it does: what binds its earliest start (time
//! 0, its `start`, the previous task and its hold, an `after` task), what sets its
//! shortest duration (the torque limit — which joint, where —, the rate cap, a fixed
//! `t_f`), and, when it arrives later than that allows, what delays it: its sync group
//! (and which member sets the pace) or a collision, found by moving the task to its
//! earliest arrival in the schedule and checking it against every other arm.

use crate::assign::{TORQUE_RESERVE, cap_limited};
use crate::check;
use crate::problem::{Problem, Schedule, TaskRef};
use crate::retime::min_duration_at;
use crate::timeline::{Motion, Timeline};
use kairos_geometry::{ArmShape, arm_arm};

/// Stretches beyond this many times the torque-limited minimum are always named.
pub const STRETCH_NOTE: f64 = 1.5;

/// What sets a task's earliest start.
#[derive(Debug, Clone, PartialEq)]
pub enum Ready {
    /// Nothing: time 0.
    Zero,
    /// Its `start`.
    Start(f64),
    /// The previous task's arrival \[s\] and its hold \[s\].
    Previous {
        /// Arrival of the previous task \[s\].
        arrival: f64,
        /// Its hold \[s\].
        hold: f64,
    },
    /// An `after` task's arrival.
    After {
        /// The task waited for.
        task: TaskRef,
        /// Its arrival \[s\].
        arrival: f64,
    },
}

/// What sets a task's shortest duration.
#[derive(Debug, Clone, PartialEq)]
pub enum Shortest {
    /// The file's `t_f`.
    Fixed,
    /// The torque limit (with its reserve) of `joint` (from 1) at `u`.
    Torque {
        /// Joint, from 1.
        joint: usize,
        /// Where along the path.
        u: f64,
    },
    /// The controller's rate cap.
    RateCap,
    /// One tick (no limit).
    Tick,
}

/// What makes a task arrive later than its earliest start and shortest duration allow.
#[derive(Debug, Clone, PartialEq)]
pub enum Delay {
    /// Its sync group arrives together; `pace` is the member whose own earliest arrival is
    /// the latest (itself when it sets the pace and something else delays the group).
    Sync {
        /// Group label.
        group: String,
        /// The pacing member.
        pace: TaskRef,
    },
    /// Arriving earlier collides with arm `other` at time `at`.
    Collision {
        /// The other arm.
        other: usize,
        /// What the other arm does then: its task (from 0), or `None` at rest or holding.
        other_task: Option<usize>,
        /// When \[s\].
        at: f64,
        /// The clearance there \[m\].
        clearance: f64,
    },
    /// A sync group paced by `pace`, delayed itself by a collision of one member.
    SyncCollision {
        /// Group label.
        group: String,
        /// The member that would collide.
        member: TaskRef,
        /// The other arm.
        other: usize,
        /// When \[s\].
        at: f64,
    },
    /// Nothing in the schedule forces it: the greedy's order and 50 ms arrival grid.
    Order,
}

/// Why one task is timed as it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Why {
    /// The task.
    pub task: TaskRef,
    /// Scheduled start, duration and arrival \[s\].
    pub start: f64,
    /// Duration \[s\].
    pub t_f: f64,
    /// Its earliest start \[s\] and what sets it.
    pub earliest: f64,
    /// What sets `earliest`.
    pub ready: Ready,
    /// Its shortest duration \[s\] and what sets it.
    pub shortest: f64,
    /// What sets `shortest`.
    pub limited_by: Shortest,
    /// How much later than `earliest + shortest` it arrives \[s\].
    pub delay: f64,
    /// What delays it (`None` when it arrives as early as it can).
    pub delayed_by: Option<Delay>,
    /// `t_f` over its torque-limited minimum (1 without torque limits).
    pub stretch: f64,
}

impl Why {
    /// The one-line answer to "why does this task wait, or take this long?".
    pub fn line(&self, p: &Problem) -> String {
        let name = |r: TaskRef| format!("{} task {}", p.arms[r.arm].name, r.task + 1);
        let mut s = format!("{}: starts {:.3} s", name(self.task), self.start);
        let ready = match &self.ready {
            Ready::Zero => "time 0".to_owned(),
            Ready::Start(t) => format!("its start = {t:.3} s"),
            Ready::Previous { arrival, hold } if *hold > 0.0 => {
                format!("the previous task's arrival {arrival:.3} s + hold {hold:.3} s")
            }
            Ready::Previous { arrival, .. } => {
                format!("the previous task's arrival {arrival:.3} s")
            }
            Ready::After { task, arrival } => {
                format!("after = {} (arrives {arrival:.3} s)", name(*task))
            }
        };
        let wait = self.start - self.earliest;
        if wait > 0.5 * p.dt {
            s.push_str(&format!(", waiting {wait:.3} s past {ready}"));
        } else {
            s.push_str(&format!(" at {ready}"));
        }
        let limit = match &self.limited_by {
            Shortest::Fixed => "the file's t_f".to_owned(),
            Shortest::Torque { joint, u } => format!("torque limit of joint {joint} at u = {u:.2}"),
            Shortest::RateCap => "the controller's rate cap".to_owned(),
            Shortest::Tick => "one tick".to_owned(),
        };
        if self.t_f > self.shortest + 0.5 * p.dt {
            s.push_str(&format!(
                "; lasts {:.3} s, stretched from its shortest {:.3} s ({limit})",
                self.t_f, self.shortest
            ));
        } else {
            s.push_str(&format!(
                "; lasts {:.3} s, its shortest ({limit})",
                self.t_f
            ));
        }
        if self.stretch > STRETCH_NOTE {
            s.push_str(&format!(
                ", {:.2}x its torque-limited minimum",
                self.stretch
            ));
        }
        if let Some(d) = &self.delayed_by {
            s.push_str(&format!("; arrives {:.3} s late: ", self.delay));
            s.push_str(&match d {
                Delay::Sync { group, pace } if *pace == self.task => {
                    format!("sync group {group:?}, which it paces")
                }
                Delay::Sync { group, pace } => {
                    format!("sync group {group:?}, paced by {}", name(*pace))
                }
                Delay::Collision {
                    other,
                    other_task,
                    at,
                    clearance,
                } => format!(
                    "arriving earlier collides with {} at t = {at:.3} s (clearance {clearance:.4} m against the margin {} m)",
                    match other_task {
                        Some(k) => name(TaskRef {
                            arm: *other,
                            task: *k
                        }),
                        None => format!("{} (standing still)", p.arms[*other].name),
                    },
                    p.margin
                ),
                Delay::SyncCollision {
                    group,
                    member,
                    other,
                    at,
                } => format!(
                    "sync group {group:?}: arriving earlier, {} collides with {} at t = {at:.3} s",
                    name(*member),
                    p.arms[*other].name
                ),
                Delay::Order => {
                    "nothing in the schedule forces it (the greedy's order and 50 ms grid; --optimize re-times it)".to_owned()
                }
            });
        }
        s
    }
}

impl Why {
    /// A few words for the Gantt chart when the task waits or stretches (`None` when it
    /// does neither, or stretches only within 1.5x for no named reason).
    pub fn short(&self, p: &Problem) -> Option<String> {
        let task = |r: &TaskRef| format!("{}/{}", p.arms[r.arm].name, r.task + 1);
        let delay = self.delayed_by.as_ref().map(|d| match d {
            Delay::Sync { group, pace } if *pace == self.task => format!("paces sync {group}"),
            Delay::Sync { group, pace } => format!("sync {group}, paced by {}", task(pace)),
            Delay::Collision {
                other, other_task, ..
            } => match other_task {
                Some(k) => format!(
                    "yields to {}",
                    task(&TaskRef {
                        arm: *other,
                        task: *k
                    })
                ),
                None => format!("yields to {}", p.arms[*other].name),
            },
            Delay::SyncCollision {
                group,
                member,
                other,
                ..
            } => {
                format!(
                    "sync {group}: {} yields to {}",
                    task(member),
                    p.arms[*other].name
                )
            }
            Delay::Order => "greedy order".to_owned(),
        });
        let stretch = (self.stretch > STRETCH_NOTE).then(|| {
            let why = match self.limited_by {
                Shortest::Fixed => "fixed t_f",
                Shortest::RateCap => "rate cap",
                _ => "stretched",
            };
            format!("{why} {:.1}x", self.stretch)
        });
        match (delay, stretch) {
            (Some(d), Some(s)) => Some(format!("{d}; {s}")),
            (d, s) => d.or(s),
        }
    }
}

/// Why every task of `schedule` (of `problem`) is timed as it is, per arm, per task.
pub fn explain(p: &Problem, sch: &Schedule) -> Vec<Vec<Why>> {
    let dt = p.dt;
    let tick = |x: f64| (x / dt - 1e-9).ceil() * dt;
    let mut out: Vec<Vec<Why>> = Vec::with_capacity(p.arms.len());
    // Earliest starts and shortest durations first (sync pacing needs every member's).
    let mut earliest = Vec::new();
    for (a, arm) in p.arms.iter().enumerate() {
        let mut row = Vec::new();
        for (k, t) in arm.tasks.iter().enumerate() {
            let mut e = (0.0, Ready::Zero);
            if let Some(s) = t.start {
                e = (tick(s), Ready::Start(s));
            }
            if k > 0 {
                let arrival = sch.tasks[a][k - 1].timing.arrival;
                let hold = arm.tasks[k - 1].hold;
                let at = arrival + tick(hold);
                if at > e.0 + 1e-9 {
                    e = (at, Ready::Previous { arrival, hold });
                }
            }
            for r in &t.after {
                let arrival = sch.tasks[r.arm][r.task].timing.arrival;
                if arrival > e.0 + 1e-9 {
                    e = (arrival, Ready::After { task: *r, arrival });
                }
            }
            row.push(e);
        }
        earliest.push(row);
    }
    for (a, arm) in p.arms.iter().enumerate() {
        let mut row = Vec::new();
        for (k, t) in arm.tasks.iter().enumerate() {
            let r = TaskRef { arm: a, task: k };
            let st = sch.tasks[a][k];
            let (e, ready) = earliest[a][k].clone();
            let path = &sch.timelines[a].motions()[k].path;
            let limited_by = if t.t_f.is_some() {
                Shortest::Fixed
            } else {
                let torque = arm
                    .tau_max
                    .as_ref()
                    .and_then(|l| min_duration_at(path, &(l * (1.0 - TORQUE_RESERVE))).ok());
                let cap = cap_limited(&arm.controller);
                match torque {
                    Some((tm, joint, u)) if tm >= cap && tm > dt => Shortest::Torque { joint, u },
                    _ if cap > dt => Shortest::RateCap,
                    _ => Shortest::Tick,
                }
            };
            let delay = st.timing.arrival - (e + st.shortest);
            let delayed_by = (delay > 0.5 * dt).then(|| why_late(p, sch, r, &earliest));
            row.push(Why {
                task: r,
                start: st.timing.start,
                t_f: st.timing.t_f,
                earliest: e,
                ready,
                shortest: st.shortest,
                limited_by,
                delay: delay.max(0.0),
                delayed_by,
                stretch: if st.min_t_f > 0.0 {
                    st.timing.t_f / st.min_t_f
                } else {
                    1.0
                },
            });
        }
        out.push(row);
    }
    out
}

fn why_late(p: &Problem, sch: &Schedule, r: TaskRef, earliest: &[Vec<(f64, Ready)>]) -> Delay {
    let dt = p.dt;
    let own = earliest[r.arm][r.task].0 + sch.tasks[r.arm][r.task].shortest;
    if let Some(group) = &p.arms[r.arm].tasks[r.task].sync {
        let members: Vec<TaskRef> = p
            .arms
            .iter()
            .enumerate()
            .flat_map(|(a, arm)| {
                arm.tasks
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| t.sync.as_ref() == Some(group))
                    .map(move |(k, _)| TaskRef { arm: a, task: k })
            })
            .collect();
        let arrive = |m: &TaskRef| earliest[m.arm][m.task].0 + sch.tasks[m.arm][m.task].shortest;
        let pace = members
            .iter()
            .copied()
            .max_by(|x, y| arrive(x).total_cmp(&arrive(y)))
            .unwrap_or(r);
        let group_earliest = arrive(&pace);
        if sch.tasks[r.arm][r.task].timing.arrival - group_earliest <= 0.5 * dt {
            // the group arrives as early as its pacer can
            return Delay::Sync {
                group: group.clone(),
                pace,
            };
        }
        for m in &members {
            let e = earliest[m.arm][m.task].0;
            // a fixed duration stays fixed (its earliest arrival is at most the group's)
            let shortest = sch.tasks[m.arm][m.task].shortest;
            let d = if p.arms[m.arm].tasks[m.task].t_f.is_some() {
                shortest
            } else {
                (group_earliest - e).max(shortest)
            };
            if let Some((other, _, at, _)) = collides(p, sch, *m, group_earliest - d, d) {
                return Delay::SyncCollision {
                    group: group.clone(),
                    member: *m,
                    other,
                    at,
                };
            }
        }
        return Delay::Order;
    }
    let start = earliest[r.arm][r.task].0;
    match collides(p, sch, r, start, own - start) {
        Some((other, other_task, at, clearance)) => Delay::Collision {
            other,
            other_task,
            at,
            clearance,
        },
        None => Delay::Order,
    }
}

/// Whether task `r` moved to start at `start` with duration `t_f` (everything else as
/// scheduled) comes within the margin of another arm: which, doing what, when, how close.
fn collides(
    p: &Problem,
    sch: &Schedule,
    r: TaskRef,
    start: f64,
    t_f: f64,
) -> Option<(usize, Option<usize>, f64, f64)> {
    let mut line = Timeline::new(p.arms[r.arm].q0);
    for (k, m) in sch.timelines[r.arm].motions().iter().enumerate() {
        line.push(if k == r.task {
            Motion::new(start, t_f, m.path.clone())
        } else {
            m.clone()
        });
    }
    for (b, other) in sch.timelines.iter().enumerate() {
        if b == r.arm {
            continue;
        }
        let (arm_a, arm_b) = (&p.arms[r.arm].arm, &p.arms[b].arm);
        let res = check::pair(arm_a, &line, arm_b, other, p.margin, start, true);
        if let Some(at) = res.conflict {
            let task = other
                .motions()
                .iter()
                .position(|m| m.start <= at && at < m.arrival());
            let d = arm_arm(
                &ArmShape::new(arm_a, &line.posture(at)),
                &ArmShape::new(arm_b, &other.posture(at)),
            )
            .distance;
            return Some((b, task, at, d));
        }
    }
    None
}
