//! The world side: spawns one arm process per arm, sends every arm its state each tick and
//! collects the commands, in lock-step or paced by the wall clock, and watches the arms.
//!
//! # Lock-step (default)
//! Tick `k`: every arm gets its state for `k` (and a notification); the world waits until
//! every arm has answered request `k`, then steps. Nothing is dropped or reordered, so the
//! run is bit-identical to the in-process run. An arm that does not answer within the
//! timeout (`--timeout-ms`, default 1 s) is **hung**; an arm whose process exited is
//! **dead** — seen within one 10 ms wait slice, since the world is the arms' parent and
//! reaps them (`waitpid`), which is immediate, unlike iceoryx2's pull-based `Node::list`.
//!
//! # Real time (`--realtime [HZ]`)
//! Tick `k` starts at `t0 + k/rate` by the wall clock; its deadline is the next tick's start.
//! A command that is not in by then is a **miss**: the world applies the arm's last command
//! for up to `hold_last` ticks in a row (default 3), then the [hold law](crate::hold) —
//! gravity and Coriolis compensation with joint damping — until a fresh command arrives.
//! Late commands of past ticks are counted as stale and discarded. An arm silent for
//! `hang_timeout` (default 100 ms) — by the wall clock and over that many ticks the world
//! served — is hung; a dead arm is seen at the next tick. When the world itself wakes more
//! than a period late (the machine stalled it), the tick is a world stall and its misses are
//! counted as `misses_in_world_stalls`. The rules are `deadline.rs`'s, decided from times read
//! off an injected [`Clock`].
//!
//! # Faults
//! A hung arm is killed (SIGKILL) and reaped. Then `--on-fault stop` (default) ends the run
//! with the fault; `--on-fault hold` holds that arm (hold law) for the rest of the run and
//! the others go on. Either way the fault is reported with the arm and the tick.

//!
//! # Files
//! This file is the tick loop; beside it `options.rs` (mode, on-fault), `fault.rs` (exit
//! statuses in words; the reported `Fault` is the contract's, `kairos-contract`), `stats.rs`
//! (the latency histograms), `deadline.rs` (the real-time policy),
//! `spawn.rs` (processes and handshake); the ports are created beside their service names
//! in [`crate::ipc`].

mod deadline;
mod fault;
mod options;
mod spawn;
mod stats;

pub use fault::describe;
pub use kairos_contract::{ArmStats, Fault, FaultKind, Latency, RuntimeStats};
pub use options::{Mode, OnFault, REALTIME_PRIORITY, REALTIME_TIMER_SLACK_NS, WorldOptions};
pub use spawn::{ArmSpawn, SpawnError};

use crate::clock::{Clock, SystemClock};
use crate::error::IpcError;
use crate::hold::hold_torque;
use crate::ipc::{self, COMMAND_EVENT, CommandSub, Ipc, RunId, StatePub, WorldPorts};
use crate::msg::{CommandMsg, Header, Kind, StateMsg};
use crate::os;
use crate::wait::{Pacer, Step, block_on};
use crate::{ArmHold, CommandSource, SourceError};
use deadline::{Behind, Miss, RealTime};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use kairos_contract::{PlantError, TorqueLaw};
use kairos_control::Command;
use kairos_model::{Arm, JVec, JointState};
use spawn::{handshake, kill_all};
use stats::Histogram;
use std::process::Child;
use std::time::{Duration, Instant};

/// How often a waiting world checks that its arms are alive.
const LIVENESS_SLICE: Duration = Duration::from_millis(20);

/// How long stopped arms get to exit before they are killed.
const EXIT_GRACE: Duration = Duration::from_secs(2);

struct RemoteArm {
    name: String,
    model: Arm,
    state_pub: StatePub,
    notifier: Notifier<Ipc>,
    commands: CommandSub,
    retime_pub: iceoryx2::port::publisher::Publisher<Ipc, crate::msg::RetimeMsg, ()>,
    /// Re-timing messages sent to this arm (its timing version).
    timing: u32,
    /// Re-timings that wait for this arm to come back from the hold law, merged (see
    /// [`merge`]): a stalled arm reads them in one message, not one per re-timing.
    deferred: Vec<kairos_control::Retime>,
    child: Option<Child>,
    pid: u32,
    /// The last command received.
    last: Option<Command>,
    /// Faulted: the hold law from now on.
    held: bool,
    answered: u64,
    stale: u64,
    held_ticks: u64,
    latency: Histogram,
}

/// The world's [`CommandSource`]: the arm processes, timed by clock `C`.
pub struct Remote<C: Clock = SystemClock> {
    token: u64,
    opts: WorldOptions,
    clock: C,
    arms: Vec<RemoteArm>,
    listener: Listener<Ipc>,
    seq: u64,
    faults: Vec<Fault>,
    pending_error: Option<SourceError>,
    /// The real-time policy (`None` in lock-step); taken out while a tick runs.
    realtime: Option<RealTime>,
    /// Tick 0's wall-clock start.
    t0: Option<Instant>,
    ticks: u64,
    lateness: Histogram,
    finished: Option<RuntimeStats>,
    /// The world thread's scheduling class, in words, and whether it was raised.
    scheduling: (String, bool),
    /// The world's node (also keeps the ports alive).
    node: Node<Ipc>,
    /// Per arm: missed the last tick's deadline.
    missed: Vec<bool>,
    /// Per arm: held by the hold law at the last tick, or just back from it.
    holds: Vec<ArmHold>,
    /// The longest time the world's own wait loop did not run in the current tick.
    gap: Duration,
    /// The longest such gap of the run.
    max_gap: Duration,
    /// Scratch: which arms still owe the current request.
    pending: Vec<bool>,
    /// Scratch: when each pending request was sent.
    sent: Vec<Instant>,
}

impl<C: Clock> std::fmt::Debug for Remote<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Remote")
            .field("token", &self.token)
            .field(
                "arms",
                &self.arms.iter().map(|a| &a.name).collect::<Vec<_>>(),
            )
            .field("opts", &self.opts)
            .finish()
    }
}

impl Remote {
    /// Creates the run's services, starts every arm process and waits until all are
    /// connected. On any failure every started process is killed and reaped.
    pub fn start(
        run: RunId,
        spawns: Vec<ArmSpawn>,
        opts: WorldOptions,
    ) -> Result<Self, SpawnError> {
        Self::start_with_clock(run, spawns, opts, SystemClock)
    }
}

impl<C: Clock> Remote<C> {
    /// [`Remote::start`], timed by `clock`.
    pub fn start_with_clock(
        run: RunId,
        spawns: Vec<ArmSpawn>,
        opts: WorldOptions,
        clock: C,
    ) -> Result<Self, SpawnError> {
        let cfg = run.config()?;
        let node = ipc::node(&cfg, "kairos-world")?;
        let n = spawns.len();
        let listener = ipc::create_command_event(&node, n)?;
        let ports = (0..n)
            .map(|i| WorldPorts::create(&node, i))
            .collect::<Result<Vec<_>, _>>()?;
        // Start the processes only now: every service they open exists.
        let mut children: Vec<Option<Child>> = Vec::with_capacity(n);
        for s in &spawns {
            match spawn::spawn(s) {
                Ok(c) => children.push(Some(c)),
                Err(e) => {
                    kill_all(&mut children);
                    return Err(e);
                }
            }
        }
        let now = clock.now();
        let mut arms: Vec<RemoteArm> = spawns
            .into_iter()
            .zip(ports)
            .zip(children)
            .map(|((s, p), child)| RemoteArm {
                pid: child.as_ref().map_or(0, Child::id),
                name: s.name,
                model: s.model,
                state_pub: p.state_pub,
                notifier: p.notifier,
                commands: p.commands,
                retime_pub: p.retime_pub,
                timing: 0,
                deferred: Vec::new(),
                child,
                last: None,
                held: false,
                answered: 0,
                stale: 0,
                held_ticks: 0,
                latency: Histogram::new(),
            })
            .collect();
        if let Err(e) = handshake(
            run.token,
            &mut arms,
            &listener,
            opts.startup_timeout,
            &clock,
        ) {
            let mut children: Vec<_> = arms.iter_mut().map(|a| a.child.take()).collect();
            kill_all(&mut children);
            return Err(e);
        }
        let realtime = match opts.mode {
            Mode::RealTime {
                rate_hz,
                hold_last,
                hang_timeout,
            } => Some(RealTime::new(rate_hz, hold_last, hang_timeout, n, now)),
            Mode::LockStep { .. } => None,
        };
        let scheduling = prioritise(&opts);
        Ok(Self {
            token: run.token,
            opts,
            clock,
            pending: vec![false; arms.len()],
            missed: vec![false; arms.len()],
            holds: vec![ArmHold::Commanded; arms.len()],
            gap: Duration::ZERO,
            max_gap: Duration::ZERO,
            sent: vec![now; arms.len()],
            arms,
            listener,
            seq: 0,
            faults: Vec::new(),
            pending_error: None,
            realtime,
            t0: None,
            ticks: 0,
            lateness: Histogram::new(),
            finished: None,
            scheduling,
            node,
        })
    }

    /// Process ids of the arms, in scenario order.
    pub fn pids(&self) -> Vec<u32> {
        self.arms.iter().map(|a| a.pid).collect()
    }

    /// Time since `then` by the world's clock.
    fn since(&self, then: Instant) -> Duration {
        self.clock.now().saturating_duration_since(then)
    }

    /// Sends request `seq` for `tick` to arm `i`.
    fn send(&mut self, i: usize, tick: u64, t: f64, state: &JointState) -> Result<(), SourceError> {
        if self.holds[i] != ArmHold::Held && !self.arms[i].deferred.is_empty() {
            self.flush(i, tick)?;
        }
        let arm = &mut self.arms[i];
        let mut h = Header::new(self.token, Kind::Tick, i as u32, tick, self.seq, t);
        h.timing = arm.timing;
        // A dead subscriber only means zero receivers: the deadline catches that arm.
        arm.state_pub
            .send_copy(StateMsg::new(h, state))
            .map_err(|e| IpcError::new(ipc::state_service(i), e))?;
        if self.opts.wait.notifies() {
            // A failed notify is a gone listener: again the deadline's business.
            let _ = arm.notifier.notify();
        }
        self.pending[i] = true;
        self.sent[i] = self.clock.now();
        Ok(())
    }

    /// Drains arm `i`'s commands; `Some` once the answer to the current request is in.
    fn receive(
        &mut self,
        i: usize,
        tick: u64,
        realtime: Option<&mut RealTime>,
    ) -> Result<Option<Command>, SourceError> {
        let seq = self.seq;
        let token = self.token;
        let arm = &mut self.arms[i];
        let mut answer = None;
        loop {
            let sample = arm
                .commands
                .receive()
                .map_err(|e| IpcError::new(ipc::command_service(i), e))?;
            let Some(sample) = sample else { break };
            let m: CommandMsg = *sample;
            drop(sample);
            let current = m.header.seq == seq && m.header.arm == i as u32;
            match m.header.check(token) {
                Some(Kind::Tick) if current => {
                    let c = m.command();
                    if !c.tau.iter().all(|v| v.is_finite()) {
                        return Err(SourceError::Control {
                            arm: i,
                            tick,
                            message: format!("non-finite torque command {:?}", &m.tau),
                        });
                    }
                    answer = Some(c);
                }
                Some(Kind::Error) if current => {
                    return Err(SourceError::Control {
                        arm: i,
                        tick,
                        message: m.text(),
                    });
                }
                _ => arm.stale += 1,
            }
        }
        if let Some(c) = answer {
            let latency = self.clock.now().saturating_duration_since(self.sent[i]);
            let arm = &mut self.arms[i];
            arm.latency.add(latency);
            arm.answered += 1;
            arm.last = Some(c);
            if let Some(rt) = realtime {
                rt.answered(i, self.clock.now());
            }
            self.pending[i] = false;
        }
        Ok(answer)
    }

    /// Waits until every pending arm answered (their commands into `out`) or `deadline`.
    /// Dead arms are reported at once; arms still pending at the deadline stay pending.
    fn collect(
        &mut self,
        tick: u64,
        deadline: Instant,
        mut realtime: Option<&mut RealTime>,
        mut out: impl FnMut(usize, Command),
    ) -> Result<Vec<(usize, FaultKind)>, SourceError> {
        let mut dead = Vec::new();
        let pacer = Pacer::new(self.opts.wait, LIVENESS_SLICE, self.clock.now());
        let mut next_check = self.clock.now() + LIVENESS_SLICE;
        loop {
            for i in 0..self.arms.len() {
                if self.pending[i]
                    && let Some(c) = self.receive(i, tick, realtime.as_deref_mut())?
                {
                    out(i, c);
                }
            }
            if !self.pending.iter().any(|&p| p) {
                return Ok(dead);
            }
            let now = self.clock.now();
            if now >= next_check {
                next_check = now + LIVENESS_SLICE;
                for i in 0..self.arms.len() {
                    if self.pending[i]
                        && let Some(status) = self.exited(i)
                    {
                        self.pending[i] = false;
                        dead.push((i, FaultKind::Died { status }));
                    }
                }
                if !self.pending.iter().any(|&p| p) {
                    return Ok(dead);
                }
            }
            if now >= deadline {
                return Ok(dead);
            }
            match pacer.step(now, deadline) {
                // A yield or a short sleep that returns much later than asked means this
                // thread was not running: a stall of the machine, seen by the world.
                Step::Spin => self.gap = self.gap.max(self.since(now)),
                Step::Sleep(d) => {
                    self.clock.sleep(d);
                    self.gap = self.gap.max(self.since(now).saturating_sub(d));
                }
                Step::Block(d) => {
                    block_on(&self.listener, d, COMMAND_EVENT)?;
                }
            }
        }
    }

    /// The exit status of arm `i`'s process, if it has exited (then it is reaped).
    fn exited(&mut self, i: usize) -> Option<String> {
        let child = self.arms[i].child.as_mut()?;
        match child.try_wait() {
            Ok(Some(status)) => {
                self.arms[i].child = None;
                Some(describe(status))
            }
            Ok(None) => None,
            Err(e) => Some(format!("cannot be waited for: {e}")),
        }
    }

    /// Records a fault of arm `i`: kills a hung process, applies the policy.
    fn fault(&mut self, i: usize, tick: u64, t: f64, kind: FaultKind) -> Result<(), SourceError> {
        let detected_after_ms = self.since(self.sent[i]).as_secs_f64() * 1e3;
        let arm = &mut self.arms[i];
        if let Some(mut c) = arm.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
        arm.held = true;
        self.pending[i] = false;
        let fault = Fault {
            arm: arm.name.clone(),
            index: i,
            tick,
            t,
            kind,
            detected_after_ms,
        };
        // Its process is gone (reaped above): let iceoryx2 release its ports and memory
        // (`Node::list` sees it dead now; the per-run prefix limits this to our run).
        let _ = self.node.try_cleanup_dead_nodes();
        self.faults.push(fault.clone());
        match self.opts.on_fault {
            OnFault::Stop => Err(SourceError::Fault(fault)),
            OnFault::Hold => Ok(()),
        }
    }

    fn hold(&mut self, i: usize, state: &JointState) -> Command {
        let arm = &mut self.arms[i];
        arm.held_ticks += 1;
        let mut c = arm.last.unwrap_or_else(Command::idle);
        c.tau = hold_torque(&arm.model, state, self.opts.dt);
        c
    }

    /// Sends arm `i`'s deferred re-timings: one message (the next timing version), or, past
    /// [`crate::msg::MAX_CHANGES`] changes, consecutive versions that the arm applies in
    /// order.
    fn flush(&mut self, i: usize, tick: u64) -> Result<(), SourceError> {
        let arm = &mut self.arms[i];
        for chunk in arm.deferred.chunks(crate::msg::MAX_CHANGES) {
            let h = Header::new(self.token, Kind::Retime, i as u32, tick, self.seq, 0.0);
            let msg = crate::msg::RetimeMsg::new(h, arm.timing + 1, chunk).ok_or_else(|| {
                SourceError::Retime {
                    arm: i,
                    message: format!(
                        "{} changes at once, a message carries at most {}",
                        chunk.len(),
                        crate::msg::MAX_CHANGES
                    ),
                }
            })?;
            arm.retime_pub
                .send_copy(msg)
                .map_err(|e| IpcError::new(ipc::retime_service(i), e))?;
            arm.timing += 1;
        }
        arm.deferred.clear();
        Ok(())
    }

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
                && let Some(status) = self.exited(i)
            {
                self.fault(i, tick, t, FaultKind::Died { status })?;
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
            return Err(SourceError::Behind(self.behind_message(behind, tick)));
        }
        Ok(())
    }

    /// The cause and the fix of a real-time run that cannot keep up, in words.
    fn behind_message(&self, behind: Behind, tick: u64) -> String {
        let rate = match self.opts.mode {
            Mode::RealTime { rate_hz, .. } => rate_hz,
            Mode::LockStep { .. } => 0.0,
        };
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

    fn stats(&self, wall: Duration) -> RuntimeStats {
        let wall_s = wall.as_secs_f64();
        let rt = self.realtime.as_ref();
        RuntimeStats {
            mode: self.opts.mode.run_mode(),
            wait: self.opts.wait.name().to_owned(),
            scheduling: self.scheduling.0.clone(),
            rate_hz: match self.opts.mode {
                Mode::RealTime { rate_hz, .. } => Some(rate_hz),
                Mode::LockStep { .. } => None,
            },
            ticks: self.ticks,
            wall_s,
            ticks_per_s: if wall_s > 0.0 {
                self.ticks as f64 / wall_s
            } else {
                0.0
            },
            world_lateness: self.lateness.summary(),
            world_stalls: rt.map_or(0, RealTime::world_stalls),
            world_max_gap_us: self.max_gap.as_secs_f64() * 1e6,
            arms: self
                .arms
                .iter()
                .enumerate()
                .map(|(i, a)| {
                    let (misses, misses_in_world_stalls) = rt.map_or((0, 0), |r| r.misses(i));
                    ArmStats {
                        name: a.name.clone(),
                        pid: a.pid,
                        answered: a.answered,
                        misses,
                        misses_in_world_stalls,
                        stale: a.stale,
                        held_ticks: a.held_ticks,
                        latency: a.latency.summary(),
                    }
                })
                .collect(),
            faults: self.faults.clone(),
        }
    }
}

/// Adds `change` to an arm's pending re-timings so that applying them in order still gives
/// what applying every change would: a restart (or resume) of a task sets its whole timing,
/// so it replaces that task's earlier changes; a warp, a stop or a go composes with what
/// came before, so it is appended.
fn merge(pending: &mut Vec<kairos_control::Retime>, change: kairos_control::Retime) {
    if !change.composes() {
        pending.retain(|c| c.task() != change.task());
    }
    pending.push(change);
}

/// A real-time world thread asks for fine timer slack and, when its strategy blocks, the
/// real-time class ([`WorldOptions::priority`]); returns the class in words and whether it
/// was raised (undone when the run finishes).
fn prioritise(opts: &WorldOptions) -> (String, bool) {
    if matches!(opts.mode, Mode::RealTime { .. }) {
        let _ = os::timer_slack(REALTIME_TIMER_SLACK_NS);
    }
    match opts.priority() {
        None => ("normal".into(), false),
        Some(p) => match os::fifo(p) {
            Ok(()) => (format!("SCHED_FIFO {p}"), true),
            Err(e) => (format!("normal (SCHED_FIFO {p} refused: {e})"), false),
        },
    }
}

impl<C: Clock> TorqueLaw for Remote<C> {
    /// Continuous coupling: one request per arm and RK4 stage (lock-step only).
    fn torque(&mut self, arm: usize, t: f64, state: &JointState) -> Result<JVec, PlantError> {
        // The step from the tick `commands` was last asked for.
        let tick = self.ticks.saturating_sub(1);
        let law_err = |message: String| PlantError::Law { arm, message };
        if arm >= self.arms.len() {
            return Err(law_err("no such arm".into()));
        }
        if self.arms[arm].held {
            return Ok(hold_torque(&self.arms[arm].model, state, self.opts.dt));
        }
        let timeout = match self.opts.mode {
            Mode::LockStep { timeout } => timeout,
            Mode::RealTime { .. } => {
                return Err(law_err("continuous coupling needs lock-step mode".into()));
            }
        };
        self.seq += 1;
        let result = (|| -> Result<JVec, SourceError> {
            self.send(arm, tick, t, state)?;
            let mut tau = None;
            let deadline = self.clock.now() + timeout;
            let dead = self.collect(tick, deadline, None, |_, c| tau = Some(c.tau))?;
            if let Some((i, kind)) = dead.into_iter().next() {
                self.fault(i, tick, t, kind)?;
            } else if self.pending[arm] {
                let silent_ms = self.since(self.sent[arm]).as_secs_f64() * 1e3;
                self.fault(arm, tick, t, FaultKind::Hung { silent_ms })?;
            }
            Ok(tau.unwrap_or_else(|| hold_torque(&self.arms[arm].model, state, self.opts.dt)))
        })();
        result.map_err(|e| {
            let message = e.to_string();
            self.pending_error = Some(e);
            law_err(message)
        })
    }
}

impl<C: Clock> CommandSource for Remote<C> {
    fn commands(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        out: &mut [Command],
    ) -> Result<(), SourceError> {
        if self.t0.is_none() && matches!(self.opts.mode, Mode::LockStep { .. }) {
            self.t0 = Some(self.clock.now());
        }
        self.ticks = tick;
        let r = match (self.opts.mode, self.realtime.take()) {
            (_, Some(mut rt)) => {
                let r = self.real_time(&mut rt, tick, t, states, out);
                self.realtime = Some(rt);
                r
            }
            (Mode::LockStep { timeout }, None) => self.lock_step(tick, t, states, out, timeout),
            (Mode::RealTime { .. }, None) => {
                unreachable!("a real-time world has its policy from the start")
            }
        };
        self.ticks = tick + 1;
        r
    }

    fn retime(
        &mut self,
        tick: u64,
        _version: u32,
        changes: &[(usize, kairos_control::Retime)],
    ) -> Result<(), SourceError> {
        for i in 0..self.arms.len() {
            let arm = &mut self.arms[i];
            let mut mine = changes.iter().filter(|c| c.0 == i).map(|c| c.1).peekable();
            if mine.peek().is_none() || arm.held {
                continue;
            }
            for c in mine {
                merge(&mut arm.deferred, c);
            }
            // An arm on the hold law is not reading: its re-timings wait, merged, until it
            // answers again (then `send` flushes them before its next state).
            if self.holds[i] != ArmHold::Held {
                self.flush(i, tick)?;
            }
        }
        Ok(())
    }

    fn holds(&self) -> &[ArmHold] {
        &self.holds
    }

    fn faults(&self) -> &[Fault] {
        &self.faults
    }

    fn missed(&self) -> &[bool] {
        &self.missed
    }

    fn take_error(&mut self) -> Option<SourceError> {
        self.pending_error.take()
    }

    fn finish(&mut self) -> Option<RuntimeStats> {
        if self.finished.is_none() {
            let wall = self.t0.map_or(Duration::ZERO, |t0| self.since(t0));
            let stop = Header::new(self.token, Kind::Stop, 0, self.ticks, self.seq, 0.0);
            for a in &mut self.arms {
                if a.child.is_some() {
                    let _ = a
                        .state_pub
                        .send_copy(StateMsg::new(stop, &JointState::at_rest(JVec::zeros())));
                    let _ = a.notifier.notify();
                }
            }
            let deadline = self.clock.now() + EXIT_GRACE;
            for a in &mut self.arms {
                if let Some(mut c) = a.child.take() {
                    while self.clock.now() < deadline {
                        if matches!(c.try_wait(), Ok(Some(_))) {
                            break;
                        }
                        self.clock.sleep(Duration::from_millis(2));
                    }
                    let _ = c.kill();
                    let _ = c.wait();
                }
            }
            self.finished = Some(self.stats(wall));
            if self.scheduling.1 {
                let _ = os::normal();
            }
            if matches!(self.opts.mode, Mode::RealTime { .. }) {
                os::default_timer_slack();
            }
        }
        self.finished.clone()
    }
}

impl<C: Clock> Drop for Remote<C> {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::merge;
    use kairos_control::Retime;

    fn restart(task: usize, start: f64) -> Retime {
        Retime::Restart {
            task,
            start,
            t_f: 1.0,
        }
    }

    fn warp(task: usize, arrival: f64) -> Retime {
        Retime::Warp {
            task,
            t0: 0.5,
            window: 0.25,
            arrival,
        }
    }

    #[test]
    fn a_held_arms_re_timings_merge_to_what_applying_each_would_give() {
        let mut pending = Vec::new();
        // two extensions of a hold move the same tasks: only the last timing of each stays
        for change in [
            restart(0, 1.0),
            restart(1, 3.0),
            restart(0, 1.5),
            restart(1, 3.5),
        ] {
            merge(&mut pending, change);
        }
        assert_eq!(pending, vec![restart(0, 1.5), restart(1, 3.5)]);
        // a warp composes with what came before it: kept, in order
        merge(&mut pending, warp(1, 4.0));
        merge(&mut pending, warp(1, 4.5));
        assert_eq!(
            pending,
            vec![restart(0, 1.5), restart(1, 3.5), warp(1, 4.0), warp(1, 4.5)]
        );
        // and a restart of that task replaces its warps too
        merge(&mut pending, restart(1, 5.0));
        assert_eq!(pending, vec![restart(0, 1.5), restart(1, 5.0)]);
    }
}
