//! `kairos inspect`: a log's contents, and the run's physics recomputed from the log alone
//! by the run's own monitors.

use super::{CONFIG_ATTACHMENT, RunConfig, phase_of};
use crate::metrics::ArmSummary;
use crate::monitor::PairClearance;
use crate::tick::Monitors;
use crate::timing::Timing;
use crate::trace::{ArmTrace, Sample, Trace};
use kairos_control::{Command, TimedTask};
use kairos_log::{ArmCommand, ArmState, LogFile, OpenError, ScheduleRecord, TbgState};
use kairos_model::{JVec, JointState, Vec2};
use kairos_scenario::{PlantKind, Scenario};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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

/// Ticks missing from a log (a recovered log whose damaged chunks were dropped).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gap {
    /// First missing tick.
    pub first_tick: u64,
    /// Last missing tick.
    pub last_tick: u64,
    /// Simulated time of the first missing tick, s (`first_tick · dt`).
    pub from_s: f64,
    /// Simulated time of the last missing tick, s.
    pub to_s: f64,
}

/// The physics of a run recomputed from its log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recomputed {
    /// Whether the log ended inside a tick (a recovered crash log): only the ticks every
    /// arm has complete are used.
    pub truncated: bool,
    /// Last complete tick.
    pub ticks: u64,
    /// Runs of ticks missing before the last complete one, in order (empty for an intact
    /// log). The figures then come from the ticks present: the monitors never saw the gaps.
    pub gaps: Vec<Gap>,
    /// Per arm, as in the run summary.
    pub arms: Vec<ArmSummary>,
    /// Per pair, as in the run summary (recomputed from the logged joint angles).
    pub clearance: Vec<PairClearance>,
    /// Every limit broken, as in the run summary (from the logged torques and angles).
    pub violations: Vec<crate::violations::Violation>,
}

/// Recomputes a run's per-task and clearance figures from its log alone: the scenario and
/// the resolved timing from the attachments, every tick's state, command and TBG records.
///
/// # Errors
/// Those of [`load`], and an [`InspectError`] for records that do not fit the run.
pub fn recompute(log: &LogFile) -> Result<Recomputed, InspectError> {
    let run = load(log)?;
    let mut monitors = Monitors::new(&run.scenario, &run.timing);
    let retimes = retimes(log, &run.scenario);
    let mut samples = Vec::with_capacity(run.trace.arms.len());
    for (i, &k) in run.ticks.iter().enumerate() {
        for m in retimes.iter().filter(|m| m.0 == k) {
            monitors.retime(m.1, m.2, m.3, m.4, m.5);
        }
        samples.clear();
        samples.extend(run.trace.arms.iter().map(|a| a.samples[i]));
        // Every arm's record of a tick carries the same time.
        let t = samples.last().map_or(0.0, |s| s.t);
        monitors.observe_tick(t, &samples);
    }
    let found = monitors.finish();
    Ok(Recomputed {
        truncated: run.truncated,
        ticks: run.ticks.last().copied().unwrap_or(0),
        gaps: run.gaps,
        arms: found.arms,
        clearance: found.clearance,
        violations: found.violations,
    })
}

/// A run read back from its log alone.
#[derive(Debug, Clone)]
pub struct LoggedRun {
    /// The scenario, parsed from the attached file (as written, labelled `LOG#file`).
    pub scenario: Scenario,
    /// The timing it ran with (`config.json`).
    pub timing: Timing,
    /// The schedule (`/schedule`), when the cell was scheduled.
    pub schedule: Option<ScheduleRecord>,
    /// Every arm's samples at every complete tick, as the run's [`Recorder`](crate::Recorder)
    /// recorded them, except that an infinite virtual time `s` reads back as `±f64::MAX`
    /// (the log's stand-in).
    pub trace: Trace,
    /// Whether the log ended inside a tick (a recovered crash log): only the ticks every
    /// arm has complete are in the trace.
    pub truncated: bool,
    /// The tick of each trace sample (consecutive from 0 unless the log has gaps).
    pub ticks: Vec<u64>,
    /// Runs of ticks missing before the last complete one (a recovered log whose damaged
    /// chunks were dropped); empty for an intact log.
    pub gaps: Vec<Gap>,
}

/// Reads a run back from its log: the scenario and the resolved timing from the
/// attachments, the schedule, and every tick's state, command and TBG records.
///
/// # Errors
/// An [`InspectError`]: a log without the run's attachments or configuration (not a
/// kairos run log), an attached scenario that no longer loads, undecodable records.
pub fn load(log: &LogFile) -> Result<LoggedRun, InspectError> {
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
    // The run's plant (a command-line flag may have replaced the file's): the arrival
    // tolerances' defaults depend on it.
    if let Some(kind) = log
        .metadata(kairos_log::RUN_METADATA)
        .and_then(|m| m.get("plant").cloned())
        .and_then(|name| {
            [PlantKind::Exact, PlantKind::Rapier]
                .into_iter()
                .find(|k| k.name() == name)
        })
    {
        scenario.plant.kind = kind;
    }
    if scenario.arms.len() != cfg.arms.len() {
        return Err(bad(
            "config.json and the scenario disagree on the arms".into()
        ));
    }
    let mut arms = Vec::with_capacity(cfg.arms.len());
    for (arm, ac) in scenario.arms.iter().zip(&cfg.arms) {
        if arm.tasks.len() != ac.tasks.len() {
            return Err(bad(format!(
                "arm {}: config.json and the scenario disagree on the tasks",
                arm.name
            )));
        }
        arms.push(
            arm.tasks
                .iter()
                .zip(&ac.tasks)
                .map(|(t, tc)| TimedTask {
                    goal: t.goal,
                    ..*tc
                })
                .collect(),
        );
    }
    let timing = Timing {
        arms,
        duration: cfg.duration,
        dt: scenario.dt,
    };
    let schedule = if log
        .topics()
        .iter()
        .any(|t| t == kairos_log::topics::SCHEDULE)
    {
        let mut records: Vec<ScheduleRecord> = log.read_topic(kairos_log::topics::SCHEDULE)?;
        records.pop()
    } else {
        None
    };
    let mut series = Vec::new();
    for a in &scenario.arms {
        let states: Vec<ArmState> = log.read_topic(&kairos_log::topics::arm_state(&a.name))?;
        let cmds: Vec<ArmCommand> = log.read_topic(&kairos_log::topics::arm_command(&a.name))?;
        let tbgs: Vec<TbgState> = log.read_topic(&kairos_log::topics::arm_tbg(&a.name))?;
        let ordered = [
            states.windows(2).all(|w| w[0].tick < w[1].tick),
            cmds.windows(2).all(|w| w[0].tick < w[1].tick),
            tbgs.windows(2).all(|w| w[0].tick < w[1].tick),
        ];
        if ordered.contains(&false) {
            return Err(bad(format!(
                "arm {}: its records are out of order or repeated",
                a.name
            )));
        }
        let last = (states.last().map(|s| s.tick))
            .max(cmds.last().map(|c| c.tick))
            .max(tbgs.last().map(|g| g.tick));
        // A recovered log may miss chunks (gaps) and end inside a tick: keep the ticks whose
        // three records are all there.
        let mut ticks = BTreeMap::new();
        let (mut st_k, mut c_k, mut g_k) = (states.into_iter(), cmds.into_iter(), tbgs.into_iter());
        let (mut st, mut c, mut g) = (st_k.next(), c_k.next(), g_k.next());
        while let (Some(s), Some(cm), Some(tb)) = (&st, &c, &g) {
            let (ks, kc, kg) = (s.tick, cm.tick, tb.tick);
            let k = ks.max(kc).max(kg);
            if ks == k && kc == k && kg == k {
                let next = (st_k.next(), c_k.next(), g_k.next());
                if let (Some(s), Some(cm), Some(tb)) = (st, c, g) {
                    ticks.insert(k, (s, cm, tb));
                }
                (st, c, g) = next;
                continue;
            }
            // Skip the records of a tick another topic lacks.
            if ks < k {
                st = st_k.next();
            }
            if kc < k {
                c = c_k.next();
            }
            if kg < k {
                g = g_k.next();
            }
        }
        series.push((ticks, last));
    }
    // The ticks every arm has complete, up to the last one all arms reached.
    let common: Vec<u64> = match series.split_first() {
        Some((first, rest)) => first
            .0
            .keys()
            .copied()
            .filter(|k| rest.iter().all(|s| s.0.contains_key(k)))
            .collect(),
        None => Vec::new(),
    };
    let last_common = common.last().copied();
    let complete = series.iter().all(|s| s.1 == last_common);
    let mut gaps = Vec::new();
    let mut expect = 0u64;
    for &k in &common {
        if k > expect {
            gaps.push(Gap {
                first_tick: expect,
                last_tick: k - 1,
                from_s: expect as f64 * scenario.dt,
                to_s: (k - 1) as f64 * scenario.dt,
            });
        }
        expect = k + 1;
    }
    let trace = Trace {
        scenario: scenario.name.clone(),
        dt: scenario.dt,
        arms: scenario
            .arms
            .iter()
            .zip(&series)
            .map(|(a, (ticks, _))| ArmTrace {
                name: a.name.clone(),
                dof: a.arm.dof(),
                base: a.arm.base(),
                goals: a.tasks.iter().map(|t| t.goal).collect(),
                samples: common
                    .iter()
                    .filter_map(|k| ticks.get(k).map(|(st, c, g)| logged_sample(st, c, g)))
                    .collect(),
            })
            .collect(),
    };
    Ok(LoggedRun {
        scenario,
        timing,
        schedule,
        trace,
        truncated: !complete,
        ticks: common,
        gaps,
    })
}

/// The run's re-timings as the monitors took them — `(tick, arm, task, start, t_f,
/// arrival)` — from the summary in metadata `results` (the timing in `config.json` is the
/// planned one); none when the log has no summary.
fn retimes(log: &LogFile, scenario: &Scenario) -> Vec<(u64, usize, usize, f64, f64, f64)> {
    let Some(run) = log
        .metadata(kairos_log::RESULTS_METADATA)
        .and_then(|m| m.get("summary").cloned())
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
    else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for r in run
        .get("retimes")
        .and_then(|v| v.as_array())
        .into_iter()
        .flatten()
    {
        let tick = r
            .get("tick")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0);
        for m in r
            .get("moved")
            .and_then(|v| v.as_array())
            .into_iter()
            .flatten()
        {
            let num = |key: &str| m.get(key).and_then(serde_json::Value::as_f64);
            let arm = m
                .get("arm")
                .and_then(|v| v.as_str())
                .and_then(|name| scenario.arms.iter().position(|a| a.name == name));
            let task = m.get("task").and_then(serde_json::Value::as_u64);
            if let (Some(arm), Some(task), Some(start), Some(t_f), Some(arrival)) =
                (arm, task, num("start"), num("t_f"), num("new_arrival"))
                && task >= 1
            {
                out.push((tick, arm, task as usize - 1, start, t_f, arrival));
            }
        }
    }
    out
}

/// One arm's sample of one tick, rebuilt from its state, command and TBG records.
fn logged_sample(st: &ArmState, c: &ArmCommand, g: &TbgState) -> Sample {
    let n = st.q.len();
    let mut q = JVec::zeros();
    let mut qd = JVec::zeros();
    let mut tau = JVec::zeros();
    for j in 0..n.min(q.len()) {
        q[j] = st.q[j];
        qd[j] = st.qd.get(j).copied().unwrap_or(0.0);
        tau[j] = c.tau.get(j).copied().unwrap_or(0.0);
    }
    Sample {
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
    }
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
///
/// # Errors
/// The log cannot be opened (not a finished MCAP file: see `kairos log recover`), or
/// those of [`recompute`].
pub fn inspect(path: &Path) -> Result<Inspection, InspectError> {
    let log = LogFile::open(path)?;
    let physics = recompute(&log)?;
    let matches_run_summary = log
        .metadata(kairos_log::RESULTS_METADATA)
        .and_then(|m| m.get("summary").cloned())
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .map(|run| {
            let ours = serde_json::to_value(&physics).unwrap_or_default();
            run.get("arms") == ours.get("arms")
                && run.get("clearance") == ours.get("clearance")
                && run.get("violations") == ours.get("violations")
        });
    Ok(Inspection {
        info: log.info(),
        physics,
        matches_run_summary,
    })
}
