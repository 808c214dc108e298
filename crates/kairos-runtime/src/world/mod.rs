//! The world side: spawns one arm process per arm, sends every arm its state each tick and
//! collects the commands, in lock-step or paced by the wall clock, and watches the arms.
//!
//! # Lock-step (default)
//! Tick `k`: every arm gets its state for `k` (and a notification); the world waits until
//! every arm has answered request `k`, then steps. Nothing is dropped or reordered, so the
//! run is bit-identical to the in-process run. An arm that does not answer within the
//! timeout (`--timeout-ms`, default 1 s) is **hung**; an arm whose process exited is
//! **dead** — seen within one 20 ms wait slice, since the world is the arms' parent and
//! reaps them (`waitpid`), which is immediate, unlike iceoryx2's pull-based `Node::list`.
//! An arm across a network is **lost** when its transport says its link is gone (its
//! host's liveliness lapsed), seen within the same slice.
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
//! - this file: [`Remote`], its start (services, processes, handshake, priority), and the
//!   [`CommandSource`] it is — each method one line into the room that does the work;
//! - `step.rs`: one tick, lock-step or real time (the stepping holds the real-time policy),
//!   and continuous coupling's requests;
//! - `messages.rs`: states out, commands in, and the wait for them;
//! - `holds.rs`: faults and the hold law, and the re-timings a held arm is sent later;
//! - `stop.rs`: the run's end: the arms stopped and reaped, the stats summed up;
//! - `deadline.rs`: the real-time policy; `options.rs`: mode, on-fault; `fault.rs`: exit
//!   statuses in words (the reported `Fault` is the contract's, `kairos-contract`);
//!   `stats.rs`: the latency histograms; `spawn.rs`: processes and handshake. The messages
//!   travel on a [`WorldTransport`]: the run's iceoryx2 ports ([`crate::shm`], created
//!   beside their service names in [`crate::ipc`]) or a network's.

mod deadline;
mod fault;
mod holds;
mod messages;
mod options;
mod spawn;
mod stats;
mod step;
mod stop;

pub use fault::describe;
pub use kairos_contract::{ArmStats, Fault, FaultKind, Latency, RuntimeStats};
pub use options::{
    LOCK_STEP_TIMEOUT_MS, Mode, OnFault, REALTIME_PRIORITY, REALTIME_TIMER_SLACK_NS,
    STARTUP_TIMEOUT, WorldOptions,
};
pub use spawn::{ArmSpawn, SpawnError};

use crate::clock::{Clock, SystemClock};
use crate::ipc::RunId;
use crate::os;
use crate::shm::ShmWorld;
use crate::transport::WorldTransport;
use crate::{ArmHold, CommandSource, SourceError};
use kairos_control::Command;
use kairos_model::{Arm, JointState};
use spawn::{handshake, kill_all};
use stats::Histogram;
use std::process::Child;
use std::time::{Duration, Instant};
use step::Stepping;

struct RemoteArm {
    name: String,
    model: Arm,
    /// Re-timing messages sent to this arm (its timing version).
    timing: u32,
    /// Re-timings that wait for this arm to come back from the hold law, merged (see
    /// [`holds::merge`]): a stalled arm reads them in one message, not one per re-timing.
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
    /// Lock-step, or real time with its policy.
    stepping: Stepping,
    /// The arms and what the world has seen of them.
    link: Link<C>,
}

/// The world's end of the run: its arms' processes and ports, and its bookkeeping (apart
/// from the stepping, so that a tick can step the link by the policy it holds).
struct Link<C: Clock> {
    token: u64,
    /// The settings as given; their `mode` is read once, into the stepping.
    opts: WorldOptions,
    clock: C,
    arms: Vec<RemoteArm>,
    /// The arms' links.
    transport: Box<dyn WorldTransport>,
    seq: u64,
    faults: Vec<Fault>,
    pending_error: Option<SourceError>,
    /// Tick 0's wall-clock start.
    t0: Option<Instant>,
    ticks: u64,
    lateness: Histogram,
    finished: Option<RuntimeStats>,
    /// The world thread's scheduling class, in words, and whether it was raised.
    scheduling: (String, bool),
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
            .field("token", &self.link.token)
            .field(
                "arms",
                &self.link.arms.iter().map(|a| &a.name).collect::<Vec<_>>(),
            )
            .field("opts", &self.link.opts)
            .finish()
    }
}

impl Remote {
    /// Creates the run's services, starts every arm process and waits until all are
    /// connected. On any failure every started process is killed and reaped.
    ///
    /// # Errors
    /// [`SpawnError::Ipc`] when iceoryx2 refuses the run's node or services;
    /// [`SpawnError::Start`], [`SpawnError::Setup`], [`SpawnError::Exited`] or
    /// [`SpawnError::Timeout`] when an arm process cannot be started or does not connect.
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
    ///
    /// # Errors
    /// As [`Remote::start`]: [`SpawnError::Ipc`] for the run's services, the other
    /// [`SpawnError`] variants for an arm process that cannot start or connect.
    pub fn start_with_clock(
        run: RunId,
        spawns: Vec<ArmSpawn>,
        opts: WorldOptions,
        clock: C,
    ) -> Result<Self, SpawnError> {
        let transport = ShmWorld::create(run, spawns.len())?;
        Self::start_on(run.token, Box::new(transport), spawns, opts, clock)
    }

    /// Starts the arms of run `token` on `transport` (every link it carries exists: the
    /// processes started here can connect at once; arms without a command join on their
    /// own) and waits until all said hello. On any failure every started process is killed
    /// and reaped.
    ///
    /// # Errors
    /// [`SpawnError::Start`], [`SpawnError::Setup`], [`SpawnError::Exited`] or
    /// [`SpawnError::Timeout`] when an arm process cannot be started or an arm does not
    /// connect; [`SpawnError::Link`] when the transport fails meanwhile.
    pub fn start_on(
        token: u64,
        mut transport: Box<dyn WorldTransport>,
        spawns: Vec<ArmSpawn>,
        opts: WorldOptions,
        clock: C,
    ) -> Result<Self, SpawnError> {
        let n = spawns.len();
        // Start the processes only now: every service they open exists.
        let mut children: Vec<Option<Child>> = Vec::with_capacity(n);
        for s in &spawns {
            match spawn::spawn(s) {
                Ok(c) => children.push(c),
                Err(e) => {
                    kill_all(&mut children);
                    return Err(e);
                }
            }
        }
        let now = clock.now();
        let mut arms: Vec<RemoteArm> = spawns
            .into_iter()
            .zip(children)
            .map(|(s, child)| RemoteArm {
                pid: child.as_ref().map_or(0, Child::id),
                name: s.name,
                model: s.model,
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
            token,
            &mut arms,
            transport.as_mut(),
            opts.startup_timeout,
            &clock,
        ) {
            let mut children: Vec<_> = arms.iter_mut().map(|a| a.child.take()).collect();
            kill_all(&mut children);
            return Err(e);
        }
        let stepping = Stepping::new(opts.mode, n, now);
        let scheduling = prioritise(&opts);
        let link = Link {
            token,
            opts,
            clock,
            pending: vec![false; arms.len()],
            missed: vec![false; arms.len()],
            holds: vec![ArmHold::Commanded; arms.len()],
            gap: Duration::ZERO,
            max_gap: Duration::ZERO,
            sent: vec![now; arms.len()],
            arms,
            transport,
            seq: 0,
            faults: Vec::new(),
            pending_error: None,
            t0: None,
            ticks: 0,
            lateness: Histogram::new(),
            finished: None,
            scheduling,
        };
        Ok(Self { stepping, link })
    }

    /// Process ids of the arms, in scenario order.
    pub fn pids(&self) -> Vec<u32> {
        self.link.arms.iter().map(|a| a.pid).collect()
    }
}

impl<C: Clock> Link<C> {
    /// Time since `then` by the world's clock.
    fn since(&self, then: Instant) -> Duration {
        self.clock.now().saturating_duration_since(then)
    }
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

impl<C: Clock> CommandSource for Remote<C> {
    fn commands(
        &mut self,
        tick: u64,
        t: f64,
        states: &[JointState],
        out: &mut [Command],
    ) -> Result<(), SourceError> {
        self.step(tick, t, states, out)
    }

    fn retime(
        &mut self,
        tick: u64,
        _version: u32,
        changes: &[(usize, kairos_control::Retime)],
    ) -> Result<(), SourceError> {
        self.link.retime(tick, changes)
    }

    fn holds(&self) -> &[ArmHold] {
        &self.link.holds
    }

    fn faults(&self) -> &[Fault] {
        &self.link.faults
    }

    fn missed(&self) -> &[bool] {
        &self.link.missed
    }

    fn take_error(&mut self) -> Option<SourceError> {
        self.link.pending_error.take()
    }

    fn finish(&mut self) -> Option<RuntimeStats> {
        if self.link.finished.is_none() {
            self.link.finished = Some(self.stop());
        }
        self.link.finished.clone()
    }
}

impl<C: Clock> Drop for Remote<C> {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
