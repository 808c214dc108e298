//! One tick of the world, by its stepping: lock-step (every command awaited) or real time
//! (paced by the wall clock, by the policy the stepping holds); and continuous coupling's
//! requests, one per arm and RK4 stage, in lock-step.

use super::deadline::{Behind, Miss, RealTime};
use super::{Link, Mode, Remote};
use crate::clock::Clock;
use crate::hold::hold_torque;
use crate::{ArmHold, FaultKind, SourceError};
use kairos_contract::{PlantError, RunMode, TorqueLaw};
use kairos_control::Command;
use kairos_model::{JVec, JointState};
use std::time::{Duration, Instant};

/// How the world paces its ticks, built from the public [`Mode`] when the world starts. A
/// real-time world holds its policy here, so there is no real-time world without one.
pub(super) enum Stepping {
    /// As fast as possible, every command awaited.
    LockStep {
        /// An arm silent this long on one request is hung.
        timeout: Duration,
    },
    /// Paced by the wall clock, by this policy.
    RealTime(RealTime),
}

impl Stepping {
    /// The stepping of `mode` for `arms` arms; `now` stands in for the arms' last answer
    /// until the first tick.
    pub(super) fn new(mode: Mode, arms: usize, now: Instant) -> Self {
        match mode {
            Mode::LockStep { timeout } => Self::LockStep { timeout },
            Mode::RealTime {
                rate_hz,
                hold_last,
                hang_timeout,
            } => Self::RealTime(RealTime::new(rate_hz, hold_last, hang_timeout, arms, now)),
        }
    }

    /// The run's mode, as summaries and logs name it.
    pub(super) fn run_mode(&self) -> RunMode {
        match self {
            Self::LockStep { .. } => RunMode::LockStep,
            Self::RealTime(_) => RunMode::RealTime,
        }
    }

    /// The real-time policy (`None` in lock-step).
    pub(super) fn policy(&self) -> Option<&RealTime> {
        match self {
            Self::LockStep { .. } => None,
            Self::RealTime(rt) => Some(rt),
        }
    }
}

impl<C: Clock> Remote<C> {
    /// The commands of `tick` into `out` ([`CommandSource::commands`](crate::CommandSource)).
    pub(super) fn step(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        out: &mut [Command],
    ) -> Result<(), SourceError> {
        let link = &mut self.link;
        if link.t0.is_none() && matches!(self.stepping, Stepping::LockStep { .. }) {
            link.t0 = Some(link.clock.now());
        }
        link.ticks = tick;
        let r = match &mut self.stepping {
            Stepping::LockStep { timeout } => link.lock_step(tick, t, states, out, *timeout),
            Stepping::RealTime(rt) => link.real_time(rt, tick, t, states, out),
        };
        link.ticks = tick + 1;
        r
    }
}

impl<C: Clock> Link<C> {
    fn lock_step(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        out: &mut [Command],
        timeout: Duration,
    ) -> Result<(), SourceError> {
        self.seq += 1;
        for i in 0..self.arms.len() {
            if self.arms[i].held {
                out[i] = self.hold(i, &states[i]);
            } else {
                self.send(i, tick, t, &states[i])?;
            }
        }
        let deadline = self.clock.now() + timeout;
        let dead = self.collect(tick, deadline, None, |i, c| out[i] = c)?;
        for (i, kind) in dead {
            self.fault(i, tick, t, kind)?;
            out[i] = self.hold(i, &states[i]);
        }
        for i in 0..self.arms.len() {
            if self.pending[i] {
                let silent_ms = self.since(self.sent[i]).as_secs_f64() * 1e3;
                self.fault(i, tick, t, FaultKind::Hung { silent_ms })?;
                out[i] = self.hold(i, &states[i]);
            }
            self.holds[i] = if self.arms[i].held {
                ArmHold::Held
            } else {
                ArmHold::Commanded
            };
        }
        Ok(())
    }

    fn real_time(
        &mut self,
        rt: &mut RealTime,
        tick: u64,
        t: f64,
        states: &[JointState],
        out: &mut [Command],
    ) -> Result<(), SourceError> {
        let now = self.clock.now();
        let start = rt.start(tick, now);
        self.t0 = rt.t0();
        if now < start {
            self.clock.sleep(start - now);
        }
        let wake = rt.woke(start, self.clock.now());
        self.lateness.add(wake.late);
        self.gap = Duration::ZERO;
        self.seq += 1;
        for i in 0..self.arms.len() {
            if !self.arms[i].held {
                self.send(i, tick, t, &states[i])?;
            }
        }
        let mut fresh = vec![false; self.arms.len()];
        let dead = self.collect(tick, wake.deadline, Some(rt), |i, c| {
            out[i] = c;
            fresh[i] = true;
        })?;
        self.max_gap = self.max_gap.max(self.gap);
        let stalled = rt.stalled(&wake, self.gap);
        for (i, kind) in dead {
            self.fault(i, tick, t, kind)?;
        }
        for i in 0..self.arms.len() {
            self.missed[i] = false;
            if fresh[i] {
                if self.holds[i] == ArmHold::Held && self.opts.readmit {
                    // Back from the hold law: this answer ran on the timing from before the
                    // hold; held once more while its motion is restarted.
                    self.holds[i] = ArmHold::Back;
                    self.arms[i].last = None;
                    out[i] = self.hold(i, &states[i]);
                } else {
                    self.holds[i] = ArmHold::Commanded;
                }
                continue;
            }
            if !self.arms[i].held
                && let Some(kind) = self.gone(i)
            {
                self.fault(i, tick, t, kind)?;
            }
            self.missed[i] = !self.arms[i].held;
            if !self.arms[i].held {
                self.pending[i] = false;
                let last = self.arms[i].last;
                match rt.miss(i, self.clock.now(), stalled, last.is_some()) {
                    Miss::Hung { silent } => {
                        let silent_ms = silent.as_secs_f64() * 1e3;
                        self.fault(i, tick, t, FaultKind::Hung { silent_ms })?;
                    }
                    Miss::Last => {
                        if let Some(last) = last {
                            out[i] = last;
                            self.holds[i] = ArmHold::Commanded;
                            continue;
                        }
                    }
                    Miss::Hold => {}
                }
            }
            out[i] = self.hold(i, &states[i]);
            self.holds[i] = ArmHold::Held;
        }
        let missed = self.missed.iter().filter(|&&m| m).count();
        if let Some(behind) = rt.behind(missed, stalled, &wake) {
            return Err(SourceError::Behind(self.behind_message(
                behind,
                tick,
                rt.rate_hz(),
            )));
        }
        Ok(())
    }

    /// The cause and the fix of a real-time run at `rate` Hz that cannot keep up, in words.
    fn behind_message(&self, behind: Behind, tick: u64, rate: f64) -> String {
        let cause = match behind {
            Behind::Misses { short, window } => format!(
                "at tick {tick}, {short} of the last {window} ticks ({:.0} %) had two or more arms miss their deadline",
                100.0 * short as f64 / window as f64
            ),
            Behind::Late { late } => format!(
                "at tick {tick} the world woke {:.1} ms late, past the hang timeout",
                late.as_secs_f64() * 1e3
            ),
        };
        let processes = self.arms.len() + 1;
        let cores = crate::wait::cores();
        format!(
            "{cause}: {} arm process(es) + the world = {processes} on {cores} core(s), --wait {}, {rate} Hz; use --wait block (it frees the cores an arm waits on), fewer arms per host, or a lower --realtime rate",
            self.arms.len(),
            self.opts.wait.name()
        )
    }
}

impl<C: Clock> TorqueLaw for Remote<C> {
    /// Continuous coupling: one request per arm and RK4 stage (lock-step only).
    fn torque(&mut self, arm: usize, t: f64, state: &JointState) -> Result<JVec, PlantError> {
        let link = &mut self.link;
        // The step from the tick `commands` was last asked for.
        let tick = link.ticks.saturating_sub(1);
        let law_err = |message: String| PlantError::Law { arm, message };
        if arm >= link.arms.len() {
            return Err(law_err("no such arm".into()));
        }
        if link.arms[arm].held {
            return Ok(hold_torque(&link.arms[arm].model, state, link.opts.dt));
        }
        let timeout = match self.stepping {
            Stepping::LockStep { timeout } => timeout,
            Stepping::RealTime(_) => {
                return Err(law_err("continuous coupling needs lock-step mode".into()));
            }
        };
        link.seq += 1;
        let result = (|| -> Result<JVec, SourceError> {
            link.send(arm, tick, t, state)?;
            let mut tau = None;
            let deadline = link.clock.now() + timeout;
            let dead = link.collect(tick, deadline, None, |_, c| tau = Some(c.tau))?;
            if let Some((i, kind)) = dead.into_iter().next() {
                link.fault(i, tick, t, kind)?;
            } else if link.pending[arm] {
                let silent_ms = link.since(link.sent[arm]).as_secs_f64() * 1e3;
                link.fault(arm, tick, t, FaultKind::Hung { silent_ms })?;
            }
            Ok(tau.unwrap_or_else(|| hold_torque(&link.arms[arm].model, state, link.opts.dt)))
        })();
        result.map_err(|e| {
            let message = e.to_string();
            link.pending_error = Some(e);
            law_err(message)
        })
    }
}
