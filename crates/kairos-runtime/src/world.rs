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
//! `hang_timeout` (default 100 ms) is hung; a dead arm is seen at the next tick. When the
//! world itself wakes more than a period late (the machine stalled it), the arms' silence
//! clocks restart and the misses of that tick are counted as `misses_in_world_stalls`.
//!
//! # Faults
//! A hung arm is killed (SIGKILL) and reaped. Then `--on-fault stop` (default) ends the run
//! with the fault; `--on-fault hold` holds that arm (hold law) for the rest of the run and
//! the others go on. Either way the fault is reported with the arm and the tick.

use crate::hold::hold_torque;
use crate::ipc::{self, COMMAND_BUFFER, COMMAND_EVENT, Ipc, RunId};
use crate::msg::{CommandMsg, Header, Kind, StateMsg};
use crate::wait::{Pacer, Step, WaitStrategy, block_on};
use crate::{CommandSource, RuntimeError, SourceError};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use kairos_control::Command;
use kairos_model::{Arm, JVec, JointState};
use kairos_plant::{PlantError, TorqueLaw};
use serde::Serialize;
use std::io::Write;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// How often a waiting world checks that its arms are alive.
const LIVENESS_SLICE: Duration = Duration::from_millis(20);

/// How long stopped arms get to exit before they are killed.
const EXIT_GRACE: Duration = Duration::from_secs(2);

/// Pacing of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// As fast as possible, every command awaited.
    LockStep {
        /// An arm silent this long on one request is hung.
        timeout: Duration,
    },
    /// Paced by the wall clock.
    RealTime {
        /// Ticks per second of wall time.
        rate_hz: f64,
        /// Misses in a row during which the last command is still applied.
        hold_last: u32,
        /// An arm silent this long is hung.
        hang_timeout: Duration,
    },
}

impl Mode {
    /// Its name in summaries.
    pub fn name(&self) -> &'static str {
        match self {
            Self::LockStep { .. } => "lock-step",
            Self::RealTime { .. } => "realtime",
        }
    }
}

/// What a fault does to the run (`--on-fault`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnFault {
    /// End the run.
    Stop,
    /// Hold the faulted arm, go on with the others.
    Hold,
}

/// The world's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldOptions {
    /// How the world waits for commands (the arms get the same strategy).
    pub wait: WaitStrategy,
    /// Lock-step or real time.
    pub mode: Mode,
    /// What a fault does.
    pub on_fault: OnFault,
    /// How long the arms get to start and connect.
    pub startup_timeout: Duration,
    /// Control period [s] (for the hold law).
    pub dt: f64,
}

/// One arm process to start.
#[derive(Debug)]
pub struct ArmSpawn {
    /// Arm name.
    pub name: String,
    /// Its model (for the hold law).
    pub model: Arm,
    /// The process (`kairos arm …`); stdin, stdout are set by the world.
    pub command: std::process::Command,
    /// Written to the process's stdin, then closed: its setup.
    pub stdin: Vec<u8>,
}

/// How an arm faulted.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum FaultKind {
    /// Its process exited.
    Died {
        /// The exit status as the OS reported it.
        status: String,
    },
    /// It stopped answering (killed by the world).
    Hung {
        /// How long it had been silent [ms].
        silent_ms: f64,
    },
}

/// An arm that faulted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fault {
    /// Arm name.
    pub arm: String,
    /// Arm index.
    pub index: usize,
    /// The tick whose command it did not give.
    pub tick: u64,
    /// Simulated time of that tick [s].
    pub t: f64,
    /// How.
    #[serde(flatten)]
    pub kind: FaultKind,
    /// From the request it did not answer to the detection [ms].
    pub detected_after_ms: f64,
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.kind {
            FaultKind::Died { status } => write!(
                f,
                "arm {} died at tick {} (t = {:.3} s): {status}; detected {:.1} ms after the request",
                self.arm, self.tick, self.t, self.detected_after_ms
            ),
            FaultKind::Hung { silent_ms } => write!(
                f,
                "arm {} hung at tick {} (t = {:.3} s): no answer for {silent_ms:.0} ms; killed",
                self.arm, self.tick, self.t
            ),
        }
    }
}

/// A latency histogram with 1 µs bins up to 20 ms (beyond: counted at 20 ms, max exact).
#[derive(Debug, Clone)]
struct Histogram {
    bins: Vec<u32>,
    count: u64,
    max_ns: u64,
}

const HIST_BINS: usize = 20_000;

impl Histogram {
    fn new() -> Self {
        Self {
            bins: vec![0; HIST_BINS],
            count: 0,
            max_ns: 0,
        }
    }

    fn add(&mut self, d: Duration) {
        let ns = d.as_nanos().min(u64::MAX as u128) as u64;
        let bin = ((ns / 1000) as usize).min(HIST_BINS - 1);
        self.bins[bin] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    /// The upper edge of the bin holding quantile `p` [µs].
    fn quantile_us(&self, p: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let rank = ((p * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0;
        for (i, &n) in self.bins.iter().enumerate() {
            seen += u64::from(n);
            if seen >= rank {
                return ((i + 1) as f64).min(self.max_ns as f64 / 1000.0);
            }
        }
        self.max_ns as f64 / 1000.0
    }

    fn summary(&self) -> Latency {
        Latency {
            samples: self.count,
            p50_us: self.quantile_us(0.5),
            p99_us: self.quantile_us(0.99),
            max_us: self.max_ns as f64 / 1000.0,
        }
    }
}

/// Latency percentiles (1 µs resolution).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Latency {
    /// Samples.
    pub samples: u64,
    /// Median [µs].
    pub p50_us: f64,
    /// 99th percentile [µs].
    pub p99_us: f64,
    /// Maximum [µs].
    pub max_us: f64,
}

/// One arm's runtime figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmStats {
    /// Arm name.
    pub name: String,
    /// Its process id.
    pub pid: u32,
    /// Requests answered in time.
    pub answered: u64,
    /// Ticks whose command was not in by the deadline (real time).
    pub misses: u64,
    /// Of those, in ticks where the machine stalled the world too (see `world_stalls`).
    pub misses_in_world_stalls: u64,
    /// Samples discarded as stale (a past request) or foreign.
    pub stale: u64,
    /// Ticks the hold law was applied.
    pub held_ticks: u64,
    /// From sending the state to having the command.
    pub latency: Latency,
}

/// The runtime's figures of a run (not part of the deterministic results).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuntimeStats {
    /// `lock-step` or `realtime`.
    pub mode: String,
    /// Wait strategy.
    pub wait: String,
    /// Real-time rate [Hz] (`null` in lock-step).
    pub rate_hz: Option<f64>,
    /// Ticks run.
    pub ticks: u64,
    /// Wall time from tick 0 to the end [s].
    pub wall_s: f64,
    /// Ticks per second of wall time.
    pub ticks_per_s: f64,
    /// How late the world woke for its ticks (real time).
    pub world_lateness: Latency,
    /// Ticks where the machine stalled the world: it woke more than a period late, or its
    /// own wait loop stood still for more than half a period.
    pub world_stalls: u64,
    /// The longest standstill of the world's wait loop [µs].
    pub world_max_gap_us: f64,
    /// Per arm.
    pub arms: Vec<ArmStats>,
    /// Faults, in order.
    pub faults: Vec<Fault>,
}

type StatePub = Publisher<Ipc, StateMsg, ()>;
type CommandSub = Subscriber<Ipc, CommandMsg, ()>;

struct RemoteArm {
    name: String,
    model: Arm,
    state_pub: StatePub,
    notifier: Notifier<Ipc>,
    commands: CommandSub,
    child: Option<Child>,
    pid: u32,
    /// The last command received.
    last: Option<Command>,
    /// Faulted: the hold law from now on.
    held: bool,
    /// Misses in a row (real time).
    in_row: u32,
    /// When it last answered (real time).
    last_answer: Instant,
    answered: u64,
    misses: u64,
    misses_in_world_stalls: u64,
    stale: u64,
    held_ticks: u64,
    latency: Histogram,
}

/// The world's [`CommandSource`]: the arm processes.
pub struct Remote {
    token: u64,
    opts: WorldOptions,
    arms: Vec<RemoteArm>,
    listener: Listener<Ipc>,
    seq: u64,
    faults: Vec<Fault>,
    pending_error: Option<SourceError>,
    /// Tick 0's wall-clock start.
    t0: Option<Instant>,
    ticks: u64,
    lateness: Histogram,
    world_stalls: u64,
    finished: Option<RuntimeStats>,
    /// The world's node (also keeps the ports alive).
    node: Node<Ipc>,
    /// Per arm: missed the last tick's deadline.
    missed: Vec<bool>,
    /// The longest time the world's own wait loop did not run in the current tick.
    gap: Duration,
    /// The longest such gap of the run.
    max_gap: Duration,
    /// Scratch: which arms still owe the current request.
    pending: Vec<bool>,
    /// Scratch: when each pending request was sent.
    sent: Vec<Instant>,
}

impl std::fmt::Debug for Remote {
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

fn dbg<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Kills and reaps every child; used on every early exit so nothing is left running.
fn kill_all(children: &mut [Option<Child>]) {
    for c in children.iter_mut().flatten() {
        let _ = c.kill();
        let _ = c.wait();
    }
}

impl Remote {
    /// Creates the run's services, starts every arm process and waits until all are
    /// connected. On any failure every started process is killed and reaped.
    pub fn start(
        run: RunId,
        spawns: Vec<ArmSpawn>,
        opts: WorldOptions,
    ) -> Result<Self, RuntimeError> {
        let cfg = run.config()?;
        let node = ipc::node(&cfg, "kairos-world")?;
        let n = spawns.len();
        let event_name = ipc::service_name(COMMAND_EVENT)?;
        let event = node
            .service_builder(&event_name)
            .event()
            .max_notifiers(n.max(1))
            .max_listeners(1)
            .max_nodes(n + 2)
            .create()
            .map_err(|e| RuntimeError::ipc(COMMAND_EVENT, dbg(e)))?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(|e| RuntimeError::ipc(COMMAND_EVENT, dbg(e)))?;
        let mut ports = Vec::with_capacity(n);
        for i in 0..n {
            let sname = ipc::state_service(i);
            let name = ipc::service_name(&sname)?;
            let states = node
                .service_builder(&name)
                .publish_subscribe::<StateMsg>()
                .max_publishers(1)
                .max_subscribers(1)
                .max_nodes(2)
                .history_size(0)
                .subscriber_max_buffer_size(1)
                .subscriber_max_borrowed_samples(1)
                .enable_safe_overflow(true)
                .create()
                .map_err(|e| RuntimeError::ipc(&sname, dbg(e)))?;
            let state_pub = states
                .publisher_builder()
                .max_loaned_samples(1)
                .create()
                .map_err(|e| RuntimeError::ipc(&sname, dbg(e)))?;
            let wake = node
                .service_builder(&name)
                .event()
                .max_notifiers(1)
                .max_listeners(1)
                .max_nodes(2)
                .create()
                .map_err(|e| RuntimeError::ipc(&sname, dbg(e)))?;
            let notifier = wake
                .notifier_builder()
                .create()
                .map_err(|e| RuntimeError::ipc(&sname, dbg(e)))?;
            let cname = ipc::command_service(i);
            let cmd = node
                .service_builder(&ipc::service_name(&cname)?)
                .publish_subscribe::<CommandMsg>()
                .max_publishers(1)
                .max_subscribers(1)
                .max_nodes(2)
                .history_size(0)
                .subscriber_max_buffer_size(COMMAND_BUFFER)
                .subscriber_max_borrowed_samples(1)
                .enable_safe_overflow(true)
                .create()
                .map_err(|e| RuntimeError::ipc(&cname, dbg(e)))?;
            let commands = cmd
                .subscriber_builder()
                .buffer_size(COMMAND_BUFFER)
                .create()
                .map_err(|e| RuntimeError::ipc(&cname, dbg(e)))?;
            ports.push((state_pub, notifier, commands));
        }
        // Start the processes only now: every service they open exists.
        let mut children: Vec<Option<Child>> = Vec::with_capacity(n);
        for s in &spawns {
            match spawn(s) {
                Ok(c) => children.push(Some(c)),
                Err(e) => {
                    kill_all(&mut children);
                    return Err(e);
                }
            }
        }
        let now = Instant::now();
        let mut arms: Vec<RemoteArm> = spawns
            .into_iter()
            .zip(ports)
            .zip(children)
            .map(|((s, (state_pub, notifier, commands)), child)| RemoteArm {
                pid: child.as_ref().map_or(0, Child::id),
                name: s.name,
                model: s.model,
                state_pub,
                notifier,
                commands,
                child,
                last: None,
                held: false,
                in_row: 0,
                last_answer: now,
                answered: 0,
                misses: 0,
                misses_in_world_stalls: 0,
                stale: 0,
                held_ticks: 0,
                latency: Histogram::new(),
            })
            .collect();
        if let Err(e) = handshake(run.token, &mut arms, &listener, &opts) {
            let mut children: Vec<_> = arms.iter_mut().map(|a| a.child.take()).collect();
            kill_all(&mut children);
            return Err(e);
        }
        Ok(Self {
            token: run.token,
            opts,
            pending: vec![false; arms.len()],
            missed: vec![false; arms.len()],
            gap: Duration::ZERO,
            max_gap: Duration::ZERO,
            sent: vec![now; arms.len()],
            arms,
            listener,
            seq: 0,
            faults: Vec::new(),
            pending_error: None,
            t0: None,
            ticks: 0,
            lateness: Histogram::new(),
            world_stalls: 0,
            finished: None,
            node,
        })
    }

    /// Process ids of the arms, in scenario order.
    pub fn pids(&self) -> Vec<u32> {
        self.arms.iter().map(|a| a.pid).collect()
    }

    /// Sends request `seq` for `tick` to arm `i`.
    fn send(
        &mut self,
        i: usize,
        tick: u64,
        t: f64,
        state: &JointState,
    ) -> Result<(), RuntimeError> {
        let arm = &mut self.arms[i];
        let h = Header::new(self.token, Kind::Tick, i as u32, tick, self.seq, t);
        // A dead subscriber only means zero receivers: the deadline catches that arm.
        arm.state_pub
            .send_copy(StateMsg::new(h, state))
            .map_err(|e| RuntimeError::ipc(ipc::state_service(i), dbg(e)))?;
        if self.opts.wait.notifies() {
            // A failed notify is a gone listener: again the deadline's business.
            let _ = arm.notifier.notify();
        }
        self.pending[i] = true;
        self.sent[i] = Instant::now();
        Ok(())
    }

    /// Drains arm `i`'s commands; `Some` once the answer to the current request is in.
    fn receive(&mut self, i: usize, tick: u64) -> Result<Option<Command>, SourceError> {
        let seq = self.seq;
        let token = self.token;
        let arm = &mut self.arms[i];
        let mut answer = None;
        loop {
            let sample = arm
                .commands
                .receive()
                .map_err(|e| RuntimeError::ipc(ipc::command_service(i), dbg(e)))?;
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
            arm.latency.add(self.sent[i].elapsed());
            arm.answered += 1;
            arm.last = Some(c);
            arm.in_row = 0;
            arm.last_answer = Instant::now();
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
        mut out: impl FnMut(usize, Command),
    ) -> Result<Vec<(usize, FaultKind)>, SourceError> {
        let mut dead = Vec::new();
        let pacer = Pacer::new(self.opts.wait, LIVENESS_SLICE);
        let mut next_check = Instant::now() + LIVENESS_SLICE;
        loop {
            for i in 0..self.arms.len() {
                if self.pending[i]
                    && let Some(c) = self.receive(i, tick)?
                {
                    out(i, c);
                }
            }
            if !self.pending.iter().any(|&p| p) {
                return Ok(dead);
            }
            let now = Instant::now();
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
                Step::Spin => self.gap = self.gap.max(now.elapsed()),
                Step::Sleep(d) => {
                    std::thread::sleep(d);
                    self.gap = self.gap.max(now.elapsed().saturating_sub(d));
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
        let detected_after_ms = self.sent[i].elapsed().as_secs_f64() * 1e3;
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
        let mut c = arm.last.unwrap_or_else(crate::msg::idle_command);
        c.tau = hold_torque(&arm.model, state, self.opts.dt);
        c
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
        let deadline = Instant::now() + timeout;
        let dead = self.collect(tick, deadline, |i, c| out[i] = c)?;
        for (i, kind) in dead {
            self.fault(i, tick, t, kind)?;
            out[i] = self.hold(i, &states[i]);
        }
        for i in 0..self.arms.len() {
            if self.pending[i] {
                let silent_ms = self.sent[i].elapsed().as_secs_f64() * 1e3;
                self.fault(i, tick, t, FaultKind::Hung { silent_ms })?;
                out[i] = self.hold(i, &states[i]);
            }
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn real_time(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        out: &mut [Command],
        rate_hz: f64,
        hold_last: u32,
        hang_timeout: Duration,
    ) -> Result<(), SourceError> {
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        let t0 = match self.t0 {
            Some(t0) => t0,
            None => {
                // Silence is counted from the first tick, not from the spawn.
                let t0 = Instant::now();
                for a in &mut self.arms {
                    a.last_answer = t0;
                }
                self.t0 = Some(t0);
                t0
            }
        };
        let start = t0 + period.mul_f64(tick as f64);
        let now = Instant::now();
        if now < start {
            std::thread::sleep(start - now);
        }
        let woke = Instant::now();
        let late = woke.saturating_duration_since(start);
        self.lateness.add(late);
        let woke_late = late > period;
        self.gap = Duration::ZERO;
        self.seq += 1;
        for i in 0..self.arms.len() {
            if !self.arms[i].held {
                self.send(i, tick, t, &states[i])?;
            }
        }
        // The tick's deadline is the next tick's start; a world that woke late (stalled)
        // still gives the arms half a period, and so catches up by half a period per tick.
        let deadline = (start + period).max(woke + period / 2);
        let mut fresh = vec![false; self.arms.len()];
        let dead = self.collect(tick, deadline, |i, c| {
            out[i] = c;
            fresh[i] = true;
        })?;
        self.max_gap = self.max_gap.max(self.gap);
        // A machine stall seen by the world: it woke a period late, or its own wait loop
        // stood still for half a period.
        let stalled = woke_late || self.gap > period / 2;
        if stalled {
            self.world_stalls += 1;
        }
        for (i, kind) in dead {
            self.fault(i, tick, t, kind)?;
        }
        for i in 0..self.arms.len() {
            self.missed[i] = false;
            if fresh[i] {
                continue;
            }
            if !self.arms[i].held
                && let Some(status) = self.exited(i)
            {
                self.fault(i, tick, t, FaultKind::Died { status })?;
            }
            self.missed[i] = !self.arms[i].held;
            if !self.arms[i].held {
                let arm = &mut self.arms[i];
                arm.misses += 1;
                if stalled {
                    arm.misses_in_world_stalls += 1;
                }
                arm.in_row += 1;
                let silent = arm.last_answer.elapsed();
                self.pending[i] = false;
                // Hung: silent that long by the wall clock *and* over that many ticks the
                // world actually served (each with at least half a period to answer) — a
                // world the machine stalled does not make its arms look hung.
                let ticks_silent = f64::from(arm.in_row) * period.as_secs_f64();
                if silent > hang_timeout && ticks_silent >= hang_timeout.as_secs_f64() {
                    let silent_ms = silent.as_secs_f64() * 1e3;
                    self.fault(i, tick, t, FaultKind::Hung { silent_ms })?;
                } else if let Some(last) = arm.last.filter(|_| arm.in_row <= hold_last) {
                    out[i] = last;
                    continue;
                }
            }
            out[i] = self.hold(i, &states[i]);
        }
        Ok(())
    }

    fn stats(&self, wall: Duration) -> RuntimeStats {
        let wall_s = wall.as_secs_f64();
        RuntimeStats {
            mode: self.opts.mode.name().to_owned(),
            wait: self.opts.wait.name().to_owned(),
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
            world_stalls: self.world_stalls,
            world_max_gap_us: self.max_gap.as_secs_f64() * 1e6,
            arms: self
                .arms
                .iter()
                .map(|a| ArmStats {
                    name: a.name.clone(),
                    pid: a.pid,
                    answered: a.answered,
                    misses: a.misses,
                    misses_in_world_stalls: a.misses_in_world_stalls,
                    stale: a.stale,
                    held_ticks: a.held_ticks,
                    latency: a.latency.summary(),
                })
                .collect(),
            faults: self.faults.clone(),
        }
    }
}

impl TorqueLaw for Remote {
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
            let dead = self.collect(tick, Instant::now() + timeout, |_, c| tau = Some(c.tau))?;
            if let Some((i, kind)) = dead.into_iter().next() {
                self.fault(i, tick, t, kind)?;
            } else if self.pending[arm] {
                let silent_ms = self.sent[arm].elapsed().as_secs_f64() * 1e3;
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

impl CommandSource for Remote {
    fn commands(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        out: &mut [Command],
    ) -> Result<(), SourceError> {
        if self.t0.is_none() && matches!(self.opts.mode, Mode::LockStep { .. }) {
            self.t0 = Some(Instant::now());
        }
        self.ticks = tick;
        let r = match self.opts.mode {
            Mode::LockStep { timeout } => self.lock_step(tick, t, states, out, timeout),
            Mode::RealTime {
                rate_hz,
                hold_last,
                hang_timeout,
            } => self.real_time(tick, t, states, out, rate_hz, hold_last, hang_timeout),
        };
        self.ticks = tick + 1;
        r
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
            let wall = self.t0.map_or(Duration::ZERO, |t0| t0.elapsed());
            let stop = Header::new(self.token, Kind::Stop, 0, self.ticks, self.seq, 0.0);
            for a in &mut self.arms {
                if a.child.is_some() {
                    let _ = a
                        .state_pub
                        .send_copy(StateMsg::new(stop, &JointState::at_rest(JVec::zeros())));
                    let _ = a.notifier.notify();
                }
            }
            let deadline = Instant::now() + EXIT_GRACE;
            for a in &mut self.arms {
                if let Some(mut c) = a.child.take() {
                    while Instant::now() < deadline {
                        if matches!(c.try_wait(), Ok(Some(_))) {
                            break;
                        }
                        std::thread::sleep(Duration::from_millis(2));
                    }
                    let _ = c.kill();
                    let _ = c.wait();
                }
            }
            self.finished = Some(self.stats(wall));
        }
        self.finished.clone()
    }
}

impl Drop for Remote {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

fn spawn(s: &ArmSpawn) -> Result<Child, RuntimeError> {
    let mut cmd = std::process::Command::new(s.command.get_program());
    cmd.args(s.command.get_args());
    for (k, v) in s.command.get_envs() {
        match v {
            Some(v) => cmd.env(k, v),
            None => cmd.env_remove(k),
        };
    }
    cmd.stdin(Stdio::piped()).stdout(Stdio::null());
    let mut child = cmd.spawn().map_err(|e| RuntimeError::Spawn {
        arm: s.name.clone(),
        reason: format!("cannot start {:?}: {e}", s.command.get_program()),
    })?;
    let written = child
        .stdin
        .take()
        .map(|mut stdin| stdin.write_all(&s.stdin));
    if let Some(Err(e)) = written {
        let _ = child.kill();
        let _ = child.wait();
        return Err(RuntimeError::Spawn {
            arm: s.name.clone(),
            reason: format!("cannot send its setup: {e}"),
        });
    }
    Ok(child)
}

/// Waits for every arm's hello.
fn handshake(
    token: u64,
    arms: &mut [RemoteArm],
    listener: &Listener<Ipc>,
    opts: &WorldOptions,
) -> Result<(), RuntimeError> {
    let deadline = Instant::now() + opts.startup_timeout;
    let mut connected = vec![false; arms.len()];
    while connected.iter().any(|c| !c) {
        for (i, arm) in arms.iter_mut().enumerate() {
            while let Some(s) = arm
                .commands
                .receive()
                .map_err(|e| RuntimeError::ipc(ipc::command_service(i), dbg(e)))?
            {
                if s.header.check(token) == Some(Kind::Hello) && s.header.arm == i as u32 {
                    connected[i] = true;
                }
            }
            if !connected[i]
                && let Some(c) = arm.child.as_mut()
                && let Ok(Some(status)) = c.try_wait()
            {
                arm.child = None;
                return Err(RuntimeError::Spawn {
                    arm: arm.name.clone(),
                    reason: format!("its process exited before connecting: {}", describe(status)),
                });
            }
        }
        if Instant::now() >= deadline {
            let late: Vec<_> = arms
                .iter()
                .zip(&connected)
                .filter(|(_, c)| !**c)
                .map(|(a, _)| a.name.as_str())
                .collect();
            return Err(RuntimeError::Spawn {
                arm: late.join(", "),
                reason: format!(
                    "did not connect within {:.1} s",
                    opts.startup_timeout.as_secs_f64()
                ),
            });
        }
        block_on(listener, Duration::from_millis(5), COMMAND_EVENT)?;
    }
    Ok(())
}

/// An exit status in words (`signal 9 (SIGKILL)`, `exit code 3`).
pub fn describe(status: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    if let Some(sig) = status.signal() {
        let name = match sig {
            9 => " (SIGKILL)",
            15 => " (SIGTERM)",
            2 => " (SIGINT)",
            6 => " (SIGABRT)",
            11 => " (SIGSEGV)",
            _ => "",
        };
        format!("killed by signal {sig}{name}")
    } else {
        match status.code() {
            Some(c) => format!("exited with code {c}"),
            None => "exited".to_owned(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_quantiles() {
        let mut h = Histogram::new();
        for us in 1..=100u64 {
            h.add(Duration::from_micros(us) - Duration::from_nanos(500));
        }
        let s = h.summary();
        assert_eq!(s.samples, 100);
        assert_eq!(s.p50_us, 50.0);
        assert_eq!(s.p99_us, 99.0);
        assert!((s.max_us - 99.5).abs() < 1e-9);
        h.add(Duration::from_secs(1));
        assert_eq!(h.summary().max_us, 1e6);
    }
}
