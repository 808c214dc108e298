//! A run's MCAP log (the records are `kairos-log`'s): the observer that writes it during a
//! run, and `kairos inspect`, which recomputes the physics summary from a log alone.
//!
//! A log carries two attachments: the scenario file as given, and `config.json`, the
//! resolved configuration — the duration and every task's start and `t_f` after scheduling,
//! exact (JSON numbers round-trip `f64`). With them and the per-tick state, command and TBG
//! records, [`recompute`] rebuilds the run's summary with the same monitors the run used,
//! so a log's recomputed summary equals the run's own.

use crate::metrics::{ArmMonitor, ArmSummary, Summary};
use crate::monitor::{ClearanceMonitor, PairClearance};
use crate::sim::{Observer, Stop, TickView};
use crate::trace::Sample;
use kairos_control::{Command, Phase};
use kairos_geometry::{ArmShape, Obstacle};
use kairos_log::{
    ArmCommand, ArmGeometry, ArmState, AttachmentSpec, ClearanceRecord, CreateError, EventRecord,
    Level, LogFile, LogOptions, ObstacleGeometry, OpenError, PairDistance, RunLog, SceneInfo,
    ScheduleRecord, ScheduledTask, TbgState, WriteError,
};
use kairos_model::{JVec, JointState, Vec2};
use kairos_scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Name of the resolved-configuration attachment.
pub const CONFIG_ATTACHMENT: &str = "config.json";

/// The resolved configuration of a run (attachment `config.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// Scenario name.
    pub scenario: String,
    /// The attachment holding the scenario file as given.
    pub scenario_attachment: String,
    /// Control period [s].
    pub dt: f64,
    /// Simulated duration [s] (after scheduling).
    pub duration: f64,
    /// Coupling.
    pub coupling: String,
    /// `in-process`, `lock-step` or `realtime`.
    pub mode: String,
    /// Clearance margin [m].
    pub margin: f64,
    /// Per arm, its tasks' timing.
    pub arms: Vec<ArmConfig>,
}

/// One arm's resolved tasks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmConfig {
    /// Arm name.
    pub name: String,
    /// Joints.
    pub dof: usize,
    /// Per task: goal, absolute start, `t_f`.
    pub tasks: Vec<TaskConfig>,
}

/// One task's resolved timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskConfig {
    /// Goal [m].
    pub goal: [f64; 2],
    /// Absolute start [s].
    pub start: f64,
    /// Duration [s].
    pub t_f: f64,
}

/// What the run log records about the run itself (metadata `run`).
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// `in-process`, `lock-step` or `realtime`.
    pub mode: String,
    /// `exact`.
    pub plant: String,
    /// Wait strategy (multi-process) or `none`.
    pub wait: String,
}

fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Waiting => "waiting",
        Phase::Moving => "moving",
        Phase::Holding => "holding",
    }
}

fn phase_of(name: &str) -> Phase {
    match name {
        "moving" => Phase::Moving,
        "holding" => Phase::Holding,
        _ => Phase::Waiting,
    }
}

/// The scenario's tasks' resolved timing, per arm (scheduled scenarios: after scheduling).
pub fn config(scenario: &Scenario, attachment: &str, mode: &str) -> RunConfig {
    RunConfig {
        scenario: scenario.name.clone(),
        scenario_attachment: attachment.to_owned(),
        dt: scenario.dt,
        duration: scenario.duration,
        coupling: scenario.coupling.name().to_owned(),
        mode: mode.to_owned(),
        margin: scenario.margin,
        arms: scenario
            .arms
            .iter()
            .map(|a| ArmConfig {
                name: a.name.clone(),
                dof: a.arm.dof(),
                tasks: a
                    .timed_tasks()
                    .unwrap_or_default()
                    .iter()
                    .map(|t| TaskConfig {
                        goal: [t.goal.x, t.goal.y],
                        start: t.start,
                        t_f: t.t_f,
                    })
                    .collect(),
            })
            .collect(),
    }
}

fn scene(s: &Scenario) -> SceneInfo {
    SceneInfo {
        arms: s
            .arms
            .iter()
            .map(|a| ArmGeometry {
                name: a.name.clone(),
                base: [a.arm.base().x, a.arm.base().y],
                link_radius: a.arm.links().iter().map(|l| l.radius).collect(),
                goals: a.tasks.iter().map(|t| [t.goal.x, t.goal.y]).collect(),
            })
            .collect(),
        obstacles: s
            .obstacles
            .iter()
            .map(|o| match *o {
                Obstacle::Circle { center, radius } => ObstacleGeometry::Circle {
                    center: [center.x, center.y],
                    radius,
                },
                Obstacle::Box {
                    center,
                    half_extents,
                    angle,
                } => ObstacleGeometry::Box {
                    center: [center.x, center.y],
                    half_extents: [half_extents.x, half_extents.y],
                    angle,
                },
            })
            .collect(),
    }
}

/// The scenario attachment's name: the file name of the scenario's label (the built-in
/// cell's label is `<built-in default cell: scenarios/cell/handover.toml>`), or
/// `scenario.toml` when the label names no `.toml` file.
fn attachment_name(label: &str) -> String {
    Path::new(label.trim_end_matches('>'))
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .unwrap_or_else(|| "scenario.toml".to_owned())
}

/// The git commit this binary was built from, if the build knew it.
pub fn git_commit() -> Option<&'static str> {
    option_env!("KAIROS_GIT_COMMIT").filter(|c| !c.is_empty())
}

/// Why a run's log could not be started.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// The log file could not be created (a bad [`LogOptions`] value among others).
    #[error(transparent)]
    Create(#[from] CreateError),
    /// The resolved configuration could not be encoded as JSON.
    #[error("{}: {CONFIG_ATTACHMENT}: cannot encode JSON: {source}", path.display())]
    Config {
        /// The log file.
        path: PathBuf,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
    /// The schedule could not be written.
    #[error(transparent)]
    Schedule(#[from] WriteError),
}

/// Writes a run's log while it runs.
pub struct LogObserver {
    log: RunLog,
    /// Per arm, its task goals.
    goals: Vec<Vec<Vec2>>,
    names: Vec<String>,
    /// Per arm: the last (task, phase) seen.
    last: Vec<(Option<usize>, Phase)>,
    /// Per pair: in contact at the last tick.
    contact: Vec<bool>,
    faults_seen: usize,
    /// The first write error; logging stops there, the run goes on.
    error: Option<WriteError>,
    pairs: Vec<PairDistance>,
    points: Vec<Vec<[f64; 2]>>,
    dofs: Vec<usize>,
    /// The tick being observed.
    tick: u64,
}

impl std::fmt::Debug for LogObserver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogObserver")
            .field("path", &self.log.path())
            .finish()
    }
}

impl LogObserver {
    /// Creates the log of a (scheduled) scenario: metadata `run`, the scenario file and the
    /// resolved configuration first, then `/schedule`.
    pub fn create(
        path: &Path,
        options: &LogOptions,
        scenario: &Scenario,
        schedule: Option<&kairos_schedule::Schedule>,
        info: &RunInfo,
    ) -> Result<Self, StartError> {
        let file = attachment_name(scenario.origin.0.path());
        let cfg = config(scenario, &file, &info.mode);
        let cfg_json = serde_json::to_vec_pretty(&cfg).map_err(|source| StartError::Config {
            path: path.to_owned(),
            source,
        })?;
        let mut meta = BTreeMap::new();
        meta.insert("kairos_version".into(), env!("CARGO_PKG_VERSION").into());
        meta.insert(
            "git_commit".into(),
            git_commit().unwrap_or("unknown").into(),
        );
        meta.insert("scenario".into(), scenario.name.clone());
        meta.insert("dt".into(), scenario.dt.to_string());
        meta.insert("mode".into(), info.mode.clone());
        meta.insert("wait".into(), info.wait.clone());
        meta.insert("coupling".into(), scenario.coupling.name().into());
        meta.insert("plant".into(), info.plant.clone());
        meta.insert("seed".into(), "none (deterministic)".into());
        meta.insert("time_base".into(), "simulated time, ns since t = 0".into());
        let attachments = [
            AttachmentSpec {
                name: file,
                media_type: "application/toml".into(),
                data: scenario.origin.0.text().as_bytes().to_vec(),
            },
            AttachmentSpec {
                name: CONFIG_ATTACHMENT.into(),
                media_type: "application/json".into(),
                data: cfg_json,
            },
        ];
        let names: Vec<String> = scenario.arms.iter().map(|a| a.name.clone()).collect();
        let mut log = RunLog::create(path, options, &meta, &attachments, scene(scenario), &names)?;
        if let Some(sch) = schedule {
            log.schedule(&schedule_record(scenario, sch))?;
        }
        let n = names.len();
        Ok(Self {
            log,
            goals: scenario
                .arms
                .iter()
                .map(|a| a.tasks.iter().map(|t| t.goal).collect())
                .collect(),
            names,
            last: vec![(None, Phase::Waiting); n],
            contact: Vec::new(),
            faults_seen: 0,
            error: None,
            pairs: Vec::new(),
            points: vec![Vec::new(); n],
            dofs: scenario.arms.iter().map(|a| a.arm.dof()).collect(),
            tick: 0,
        })
    }

    fn record(&mut self, r: Result<(), WriteError>) {
        if let Err(e) = r
            && self.error.is_none()
        {
            self.error = Some(e);
        }
    }

    fn event(
        &mut self,
        t: f64,
        kind: &str,
        arm: Option<usize>,
        task: Option<usize>,
        level: Level,
        message: String,
    ) {
        let rec = EventRecord {
            t,
            kind: kind.into(),
            arm: arm.map(|i| self.names[i].clone()),
            task: task.map(|k| k as u64),
            level,
            message,
        };
        let r = self.log.event(&rec);
        self.record(r);
    }

    /// Writes the end of the run (its summary as metadata `results`) and closes the file.
    pub fn finish(
        mut self,
        summary: &Summary,
        stopped: Option<&Stop>,
    ) -> Result<PathBuf, WriteError> {
        let t = summary.ticks as f64 * summary.dt;
        let status = match stopped {
            None if summary.faults.is_empty() => "completed",
            None => "completed with faults",
            Some(Stop::Fault(_)) => "stopped by a fault",
            Some(Stop::Signal(_)) => "interrupted",
        };
        if let Some(stop) = stopped {
            let message = match stop {
                Stop::Fault(f) => format!("run stopped: {f}"),
                Stop::Signal(s) => format!("run interrupted by signal {s}"),
            };
            let arm = match stop {
                Stop::Fault(f) => Some(f.index),
                Stop::Signal(_) => None,
            };
            if let Stop::Fault(f) = stop
                && self.faults_seen < summary.faults.len()
            {
                self.faults_seen = summary.faults.len();
                self.event(
                    f.t,
                    "fault",
                    Some(f.index),
                    None,
                    Level::Error,
                    f.to_string(),
                );
            }
            self.event(t, "stop", arm, None, Level::Warning, message);
        }
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let mut results = BTreeMap::new();
        results.insert("status".into(), status.into());
        results.insert("ticks".into(), summary.ticks.to_string());
        let json = serde_json::to_string(summary).map_err(|source| WriteError::Encode {
            path: self.log.path().to_owned(),
            topic: "results".into(),
            source,
        })?;
        results.insert("summary".into(), json);
        self.log.finish(&results)
    }
}

fn schedule_record(s: &Scenario, sch: &kairos_schedule::Schedule) -> ScheduleRecord {
    let r = crate::report::ScheduleReport::new(s, sch);
    // JSON has no infinity: a cell with nothing to clear reports f64::MAX.
    let finite = |v: f64| {
        if v.is_finite() {
            v
        } else {
            f64::MAX.copysign(v)
        }
    };
    ScheduleRecord {
        scenario: r.scenario,
        margin: r.margin,
        makespan: r.makespan,
        lower_bound: r.lower_bound,
        sequential_makespan: r.sequential_makespan,
        predicted_min_clearance: finite(r.predicted_min_clearance),
        tasks: r
            .tasks
            .into_iter()
            .map(|t| ScheduledTask {
                arm: t.arm,
                task: t.task,
                goal: t.goal,
                start: t.start,
                t_f: t.t_f,
                arrival: t.arrival,
                min_t_f: t.min_t_f,
                predicted_clearance: finite(t.predicted_clearance),
            })
            .collect(),
    }
}

impl Observer for LogObserver {
    fn observe(&mut self, arm: usize, s: &Sample) {
        if self.error.is_some() {
            return;
        }
        let n = self.dofs[arm];
        let goal = s.command.task.and_then(|k| self.goals[arm].get(k)).copied();
        let tick = self.tick;
        let state = ArmState {
            t: s.t,
            tick,
            q: s.state.q.iter().take(n).copied().collect(),
            qd: s.state.qd.iter().take(n).copied().collect(),
            x: [s.x.x, s.x.y],
            xd: [s.v.x, s.v.y],
            goal: goal.map(|g| [g.x, g.y]),
            error: goal.map(|g| (s.x - g).norm()),
        };
        let r = self.log.arm_state(arm, &state);
        self.record(r);
        let cmd = ArmCommand {
            t: s.t,
            tick,
            tau: s.command.tau.iter().take(n).copied().collect(),
        };
        let r = self.log.arm_command(arm, &cmd);
        self.record(r);
        let c = &s.command;
        let tbg = TbgState {
            t: s.t,
            tick,
            task: c.task.map(|k| k as u64),
            phase: phase_name(c.phase).into(),
            xi: c.xi,
            // After the motion the hold law's virtual time is s = ∞; JSON has no infinity,
            // so the log writes the largest finite f64 (plots stay continuous).
            s: if c.s.is_finite() {
                c.s
            } else {
                f64::MAX.copysign(c.s)
            },
            a: c.a,
            zeta: c.zeta,
            q_subtask: c.subtask,
        };
        let r = self.log.tbg(arm, &tbg);
        self.record(r);
    }

    fn end_tick(&mut self, v: &TickView<'_>) {
        if self.error.is_some() {
            return;
        }
        // Task starts and arrivals, from the controllers' phases: a motion ends when its arm
        // stops moving on that task (to hold it, or straight into the next task).
        for (i, s) in v.samples.iter().enumerate() {
            let now = (s.command.task, s.command.phase);
            let before = self.last[i];
            if now != before {
                if let (Some(k), Phase::Moving) = before {
                    let err = self.goals[i].get(k).map_or(f64::NAN, |g| (s.x - g).norm());
                    self.event(
                        v.t,
                        "arrival",
                        Some(i),
                        Some(k),
                        Level::Info,
                        format!(
                            "{} arrives at task {} (error {err:.3e} m)",
                            self.names[i],
                            k + 1
                        ),
                    );
                }
                if let (Some(k), Phase::Moving) = now {
                    self.event(
                        v.t,
                        "task_start",
                        Some(i),
                        Some(k),
                        Level::Info,
                        format!("{} starts task {}", self.names[i], k + 1),
                    );
                }
                self.last[i] = now;
            }
            if v.missed.get(i).copied().unwrap_or(false) {
                self.event(
                    v.t,
                    "deadline_miss",
                    Some(i),
                    s.command.task,
                    Level::Warning,
                    format!("{}: no command by the tick's deadline", self.names[i]),
                );
            }
        }
        for f in v.faults.iter().skip(self.faults_seen) {
            let msg = f.to_string();
            self.event(f.t, "fault", Some(f.index), None, Level::Error, msg);
        }
        self.faults_seen = v.faults.len();
        // Contacts: onsets only.
        let last = v.clearance.last();
        if self.contact.len() != last.len() {
            self.contact = vec![false; last.len()];
        }
        let names: Vec<&str> = v.clearance.names().collect();
        for (k, &d) in last.iter().enumerate() {
            let touching = d < 0.0;
            if touching && !self.contact[k] {
                self.event(
                    v.t,
                    "contact",
                    None,
                    None,
                    Level::Error,
                    format!("contact {}: clearance {d:.4} m", names[k]),
                );
            }
            self.contact[k] = touching;
        }
        if !last.is_empty() && self.log.clearance_due(v.t) {
            self.pairs.clear();
            self.pairs
                .extend(names.iter().zip(last).map(|(p, &d)| PairDistance {
                    pair: (*p).to_owned(),
                    clearance: d,
                }));
            let rec = ClearanceRecord {
                t: v.t,
                tick: v.tick,
                pairs: std::mem::take(&mut self.pairs),
            };
            let r = self.log.clearance(&rec);
            self.pairs = rec.pairs;
            self.record(r);
        }
        if self.log.scene_due(v.t) {
            for (dst, src) in self.points.iter_mut().zip(v.points) {
                dst.clear();
                dst.extend(src.iter().map(|p| [p.x, p.y]));
            }
            let r = self.log.scene(v.t, v.tick, &self.points);
            self.record(r);
        }
        self.tick = v.tick + 1;
    }
}

/// Why a log could not be inspected.
#[derive(Debug, thiserror::Error)]
pub enum InspectError {
    /// The file is not a readable, finished log.
    #[error("{0}")]
    Log(#[from] OpenError),
    /// It is an MCAP file, but not a kairos run log (or a damaged one).
    #[error("{path}: {reason}")]
    Content {
        /// The log.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// The physics of a run recomputed from its log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recomputed {
    /// Whether the log ended inside a tick (a recovered crash log): only the ticks every
    /// arm has complete are used.
    pub truncated: bool,
    /// Last complete tick.
    pub ticks: u64,
    /// Per arm, as in the run summary.
    pub arms: Vec<ArmSummary>,
    /// Per pair, as in the run summary (recomputed from the logged joint angles).
    pub clearance: Vec<PairClearance>,
}

/// Recomputes a run's per-task and clearance figures from its log alone: the scenario and
/// the resolved timing from the attachments, every tick's state, command and TBG records.
pub fn recompute(log: &LogFile) -> Result<Recomputed, InspectError> {
    let path = log.path().to_owned();
    let bad = |reason: String| InspectError::Content {
        path: path.clone(),
        reason,
    };
    let cfg_bytes = log.attachment(CONFIG_ATTACHMENT).ok_or_else(|| {
        bad(format!(
            "no {CONFIG_ATTACHMENT} attachment: not a kairos run log"
        ))
    })?;
    let cfg: RunConfig =
        serde_json::from_slice(&cfg_bytes).map_err(|e| bad(format!("{CONFIG_ATTACHMENT}: {e}")))?;
    let text = log
        .attachment(&cfg.scenario_attachment)
        .ok_or_else(|| bad(format!("no {} attachment", cfg.scenario_attachment)))?;
    let text =
        String::from_utf8(text).map_err(|e| bad(format!("{}: {e}", cfg.scenario_attachment)))?;
    let label = PathBuf::from(format!("{}#{}", path.display(), cfg.scenario_attachment));
    let mut scenario = Scenario::parse(&label, text).map_err(|e| bad(e.to_string()))?;
    if scenario.arms.len() != cfg.arms.len() {
        return Err(bad(
            "config.json and the scenario disagree on the arms".into()
        ));
    }
    for (arm, ac) in scenario.arms.iter_mut().zip(&cfg.arms) {
        if arm.tasks.len() != ac.tasks.len() {
            return Err(bad(format!(
                "arm {}: config.json and the scenario disagree on the tasks",
                arm.name
            )));
        }
        for (t, tc) in arm.tasks.iter_mut().zip(&ac.tasks) {
            t.start = Some(tc.start);
            t.t_f = Some(tc.t_f);
        }
    }
    scenario.duration = cfg.duration;
    let dt = scenario.dt;
    let mut monitor = ClearanceMonitor::new(&scenario);
    let mut series = Vec::new();
    let mut monitors = Vec::new();
    for a in &scenario.arms {
        let states: Vec<ArmState> = log.read_topic(&kairos_log::topics::arm_state(&a.name))?;
        let cmds: Vec<ArmCommand> = log.read_topic(&kairos_log::topics::arm_command(&a.name))?;
        let tbgs: Vec<TbgState> = log.read_topic(&kairos_log::topics::arm_tbg(&a.name))?;
        // A recovered crash log may end inside a tick: keep the complete ticks only.
        for (k, ((st, c), g)) in states.iter().zip(&cmds).zip(&tbgs).enumerate() {
            if st.tick != k as u64 || c.tick != k as u64 || g.tick != k as u64 {
                return Err(bad(format!(
                    "arm {}: the records of tick {k} are missing or out of order",
                    a.name
                )));
            }
        }
        let tasks = a.timed_tasks().unwrap_or_default();
        monitors.push(ArmMonitor::new(&a.name, a.arm.dof(), dt, &tasks));
        series.push((states, cmds, tbgs));
    }
    let ticks = series
        .iter()
        .map(|s| s.0.len().min(s.1.len()).min(s.2.len()))
        .min()
        .unwrap_or(0);
    let complete = series
        .iter()
        .all(|s| s.0.len() == ticks && s.1.len() == ticks && s.2.len() == ticks);
    let mut shapes = Vec::with_capacity(scenario.arms.len());
    for k in 0..ticks {
        shapes.clear();
        let mut t = 0.0;
        for (i, (states, cmds, tbgs)) in series.iter().enumerate() {
            let (st, c, g) = (&states[k], &cmds[k], &tbgs[k]);
            let n = st.q.len();
            let mut q = JVec::zeros();
            let mut qd = JVec::zeros();
            let mut tau = JVec::zeros();
            for j in 0..n.min(q.len()) {
                q[j] = st.q[j];
                qd[j] = st.qd.get(j).copied().unwrap_or(0.0);
                tau[j] = c.tau.get(j).copied().unwrap_or(0.0);
            }
            let sample = Sample {
                t: st.t,
                state: JointState { q, qd },
                x: Vec2::new(st.x[0], st.x[1]),
                v: Vec2::new(st.xd[0], st.xd[1]),
                command: Command {
                    tau,
                    task: g.task.map(|k| k as usize),
                    phase: phase_of(&g.phase),
                    xi: g.xi,
                    s: g.s,
                    a: g.a,
                    zeta: g.zeta,
                    subtask: g.q_subtask,
                },
            };
            monitors[i].observe(&sample);
            t = st.t;
            if !monitor.is_empty() {
                shapes.push(ArmShape::new(&scenario.arms[i].arm, &q));
            }
        }
        if !monitor.is_empty() {
            monitor.observe(t, &shapes);
        }
    }
    Ok(Recomputed {
        truncated: !complete,
        ticks: ticks.saturating_sub(1) as u64,
        arms: monitors.iter().map(ArmMonitor::finish).collect(),
        clearance: monitor.finish(),
    })
}

/// `kairos inspect`: the file's contents and the recomputed physics.
#[derive(Debug, Clone, Serialize)]
pub struct Inspection {
    /// Like `mcap info`.
    pub info: kairos_log::Info,
    /// Recomputed from the log alone.
    pub physics: Recomputed,
    /// Whether the recomputed figures equal the run's own summary (metadata `results`);
    /// `null` when the log has no summary.
    pub matches_run_summary: Option<bool>,
}

/// Opens and inspects a log.
pub fn inspect(path: &Path) -> Result<Inspection, InspectError> {
    let log = LogFile::open(path)?;
    let physics = recompute(&log)?;
    let matches_run_summary = log
        .metadata(kairos_log::RESULTS_METADATA)
        .and_then(|m| m.get("summary").cloned())
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .map(|run| {
            let ours = serde_json::to_value(&physics).unwrap_or_default();
            run.get("arms") == ours.get("arms") && run.get("clearance") == ours.get("clearance")
        });
    Ok(Inspection {
        info: log.info(),
        physics,
        matches_run_summary,
    })
}

#[cfg(test)]
mod tests {
    use super::attachment_name;

    #[test]
    fn the_scenario_attachment_is_named_after_its_file() {
        assert_eq!(
            attachment_name("scenarios/cell/crossing.toml"),
            "crossing.toml"
        );
        assert_eq!(
            attachment_name("<built-in default cell: scenarios/cell/handover.toml>"),
            "handover.toml"
        );
        assert_eq!(attachment_name("<bench cell, 4 arms>"), "scenario.toml");
    }
}
