//! The observer that writes a run's log while it runs.

use super::contacts::{Episode, Episodes};
use super::{CONFIG_ATTACHMENT, RunInfo, attachment_name, config, git_commit, phase_name, scene};
use crate::metrics::Summary;
use crate::observer::{Observer, TickView};
use crate::report;
use crate::run::Stop;
use crate::timing::Timing;
use crate::trace::Sample;
use kairos_contract::{ContactBody, PlantKind};
use kairos_control::Phase;
use kairos_log::{
    ArmCommand, ArmState, AttachmentSpec, ClearanceRecord, CreateError, EventRecord, Level,
    LogOptions, PairDistance, RunLog, TbgState, WriteError,
};
use kairos_model::Vec2;
use kairos_scenario::Scenario;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
    /// The plant reports contacts (rapier with contacts on): events are its episodes, not
    /// the clearance monitor's overlaps.
    physics_contacts: bool,
    episodes: Episodes,
    faults_seen: usize,
    /// The `/schedule` record, republished after each re-timing.
    published: Option<kairos_log::ScheduleRecord>,
    /// The first write error; logging stops there, the run goes on.
    error: Option<WriteError>,
    pairs: Vec<PairDistance>,
    points: Vec<Vec<[f64; 2]>>,
    dofs: Vec<usize>,
    /// Per arm, its records, refilled every tick.
    scratch: Vec<Scratch>,
    /// The tick being observed.
    tick: u64,
}

/// One arm's records, kept between ticks so their buffers are reused.
#[derive(Default)]
struct Scratch {
    state: ArmState,
    cmd: ArmCommand,
    tbg: TbgState,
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
    ///
    /// # Errors
    /// [`StartError::Config`] when the configuration does not encode as JSON,
    /// [`StartError::Create`] when the log cannot be created, [`StartError::Schedule`]
    /// when `/schedule` cannot be written.
    pub fn create(
        path: &Path,
        options: &LogOptions,
        scenario: &Scenario,
        timing: &Timing,
        schedule: Option<&kairos_schedule::Schedule>,
        info: &RunInfo,
    ) -> Result<Self, StartError> {
        let file = attachment_name(scenario.origin.0.path());
        let cfg = config(scenario, timing, &file, info.mode);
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
        meta.insert("mode".into(), info.mode.name().into());
        meta.insert("wait".into(), info.wait.clone());
        if let Some(why) = &info.wait_reason {
            meta.insert("wait_reason".into(), why.clone());
        }
        meta.insert("coupling".into(), scenario.coupling.name().into());
        meta.insert("plant".into(), info.plant.kind.name().into());
        meta.insert("plant_substeps".into(), info.plant.substeps.to_string());
        if info.plant.kind == PlantKind::Rapier {
            let on = if info.plant.contacts { "on" } else { "off" };
            meta.insert("plant_contacts".into(), on.into());
        }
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
        let published = schedule.map(|sch| report::finite(report::schedule_record(scenario, sch)));
        if let Some(rec) = &published {
            log.schedule(rec)?;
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
            physics_contacts: info.plant.kind == PlantKind::Rapier && info.plant.contacts,
            episodes: Episodes::default(),
            faults_seen: 0,
            published,
            error: None,
            pairs: Vec::new(),
            points: vec![Vec::new(); n],
            dofs: scenario.arms.iter().map(|a| a.arm.dof()).collect(),
            scratch: (0..n).map(|_| Scratch::default()).collect(),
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

    /// A re-timing: one `retime` event (the cause and every moved task's old and new
    /// arrival), one per shortfall, and `/schedule` again with the new timing.
    fn retime(&mut self, r: &crate::retimer::RetimeRecord) {
        let moved: Vec<String> = r
            .moved
            .iter()
            .map(|m| {
                format!(
                    "{}/{} {} {:.3} -> {:.3} s",
                    m.arm, m.task, m.how, m.old_arrival, m.new_arrival
                )
            })
            .collect();
        let extra = if r.extra > 0.0 {
            format!(" (+{:.3} s to certify)", r.extra)
        } else {
            String::new()
        };
        let text = format!(
            "retime v{}: {}{extra}: {}",
            r.version,
            r.cause,
            moved.join(", ")
        );
        self.event(r.time, "retime", None, None, Level::Warning, text);
        for n in &r.notes {
            let text = format!("retime: {} {}: {}", n.kind, n.task, n.reason);
            self.event(r.time, "retime", None, None, Level::Error, text);
        }
        if let Some(mut rec) = self.published.take() {
            for m in &r.moved {
                if let Some(e) = rec
                    .tasks
                    .iter_mut()
                    .find(|e| e.arm == m.arm && e.task == m.task)
                {
                    e.timing.start = m.start;
                    e.timing.t_f = m.new_arrival - m.start;
                    e.timing.arrival = m.new_arrival;
                }
            }
            rec.figures.makespan = rec
                .tasks
                .iter()
                .fold(rec.figures.makespan, |a, e| a.max(e.timing.arrival));
            let written = self.log.schedule(&rec);
            self.record(written);
            self.published = Some(rec);
        }
    }

    fn body(&self, b: ContactBody) -> String {
        match b {
            ContactBody::Link { arm, link } => format!("{} link {}", self.names[arm], link + 1),
            ContactBody::Obstacle(i) => format!("obstacle {i}"),
        }
    }

    fn episode(&mut self, e: &Episode) {
        let arm = match e.a {
            ContactBody::Link { arm, .. } => Some(arm),
            ContactBody::Obstacle(_) => None,
        };
        let message = format!(
            "contact {} - {} from {:.3} s to {:.3} s: largest penetration {:.4} m, largest impulse {:.3e} N s",
            self.body(e.a),
            self.body(e.b),
            e.start,
            e.end,
            e.penetration,
            e.impulse
        );
        self.event(e.start, "contact", arm, None, Level::Error, message);
    }

    /// Writes the end of the run (its summary as metadata `results`) and closes the file.
    ///
    /// # Errors
    /// The first [`WriteError`] met while logging the run (logging stopped there),
    /// [`WriteError::Encode`] for a summary that does not encode, or those of
    /// [`RunLog::finish`] (the file stays `.partial`).
    pub fn finish(
        mut self,
        summary: &Summary,
        stopped: Option<&Stop>,
    ) -> Result<PathBuf, WriteError> {
        let t = summary.ticks as f64 * summary.dt;
        for e in self.episodes.close() {
            self.episode(&e);
        }
        for v in &summary.violations {
            let arm = self.names.iter().position(|n| *n == v.arm);
            self.event(
                v.first,
                "violation",
                arm,
                None,
                Level::Error,
                format!("limit violated: {v}"),
            );
        }
        let status = match stopped {
            None if summary.faults.is_empty() && summary.violations.is_empty() => "completed",
            None if summary.faults.is_empty() => "completed with limit violations",
            None => "completed with faults",
            Some(Stop::Fault(_)) => "stopped by a fault",
            Some(Stop::Signal(_)) => "interrupted",
            Some(Stop::Behind(_)) => "stopped: real time behind",
        };
        if let Some(stop) = stopped {
            let message = match stop {
                Stop::Fault(f) => format!("run stopped: {f}"),
                Stop::Signal(s) => format!("run interrupted by signal {s}"),
                Stop::Behind(m) => format!("run stopped: real time cannot keep up: {m}"),
            };
            let arm = match stop {
                Stop::Fault(f) => Some(f.index),
                Stop::Signal(_) | Stop::Behind(_) => None,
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

impl Observer for LogObserver {
    fn observe(&mut self, arm: usize, s: &Sample) {
        if self.error.is_some() {
            return;
        }
        let n = self.dofs[arm];
        let goal = s.command.task.and_then(|k| self.goals[arm].get(k)).copied();
        let tick = self.tick;
        // The arm's records are refilled in place: no allocation per arm-tick.
        let Scratch { state, cmd, tbg } = &mut self.scratch[arm];
        state.t = s.t;
        state.tick = tick;
        state.q.clear();
        state.q.extend(s.state.q.iter().take(n));
        state.qd.clear();
        state.qd.extend(s.state.qd.iter().take(n));
        state.x = [s.x.x, s.x.y];
        state.xd = [s.v.x, s.v.y];
        state.goal = goal.map(|g| [g.x, g.y]);
        state.error = goal.map(|g| (s.x - g).norm());
        let r1 = self.log.arm_state(arm, state);
        cmd.t = s.t;
        cmd.tick = tick;
        cmd.tau.clear();
        cmd.tau.extend(s.command.tau.iter().take(n));
        let r2 = self.log.arm_command(arm, cmd);
        let c = &s.command;
        tbg.t = s.t;
        tbg.tick = tick;
        tbg.task = c.task.map(|k| k as u64);
        tbg.phase.clear();
        tbg.phase.push_str(phase_name(c.phase));
        tbg.xi = c.xi;
        // After the motion the hold law's virtual time is s = ∞; JSON has no infinity,
        // so the log writes the largest finite f64 (plots stay continuous).
        tbg.s = if c.s.is_finite() {
            c.s
        } else {
            f64::MAX.copysign(c.s)
        };
        tbg.a = c.a;
        tbg.zeta = c.zeta;
        tbg.q_subtask = c.subtask;
        let r3 = self.log.tbg(arm, tbg);
        for r in [r1, r2, r3] {
            self.record(r);
        }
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
        for r in v.retimes {
            self.retime(r);
        }
        for f in v.faults.iter().skip(self.faults_seen) {
            let msg = f.to_string();
            self.event(f.t, "fault", Some(f.index), None, Level::Error, msg);
        }
        self.faults_seen = v.faults.len();
        // Contacts: the plant's episodes when it has contacts, else the overlaps' onsets.
        if self.physics_contacts {
            for e in self.episodes.update(v.t, v.contacts) {
                self.episode(&e);
            }
        }
        let last = v.clearance.last();
        if self.contact.len() != last.len() {
            self.contact = vec![false; last.len()];
        }
        let names: Vec<&str> = v.clearance.names().collect();
        for (k, &d) in last.iter().enumerate() {
            let touching = d < 0.0;
            if touching && !self.contact[k] && !self.physics_contacts {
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
