//! The arm side: one process per arm (`kairos arm`, spawned by the world, or joining it
//! over a network). It knows its controller only; it answers every state it receives with
//! the command for it, until the world says stop — or until the world is gone, as its
//! transport tells: on one machine its parent process changes when the world dies, even by
//! SIGKILL ([`crate::shm`]: the kernel sends [`WORLD_DEATH_SIGNAL`] when the world exits,
//! `PR_SET_PDEATHSIG`, which also ends a blocking wait, and the parent is checked every
//! [`PARENT_CHECK`] in any case); across hosts the world's liveliness lapses.

use crate::error::IpcError;
use crate::msg::{CommandMsg, Header, Kind, StateMsg};
use crate::os;
pub use crate::shm::{PARENT_CHECK, WORLD_DEATH_SIGNAL};
use crate::transport::{ArmTransport, LinkError};
use crate::wait::{Pacer, Step, WaitStrategy};
use kairos_control::ArmController;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// A fault an arm can be told to simulate (tests of the world's fault handling).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Injected {
    /// From this tick on, stop answering without exiting (sleep, still alive).
    HangAt(u64),
    /// At this tick, stop answering for `ms` milliseconds (sleep), then go on: the world
    /// sees a run of deadline misses, holds the arm, and takes it back.
    StallAt {
        /// First tick of the stall.
        tick: u64,
        /// Its length \[ms\].
        ms: u64,
    },
}

/// An arm process's link to its run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunLink {
    /// The run's token (and so its iceoryx2 prefix, or its network keys).
    pub token: u64,
    /// This arm's index in the scenario.
    pub arm: usize,
    /// How to wait for states.
    pub wait: WaitStrategy,
    /// The world's process id: the arm exits when its parent is no longer the world (on
    /// one machine; 0 across hosts, where the world's liveliness says it).
    pub world_pid: u32,
    /// A simulated fault.
    pub inject: Option<Injected>,
    /// The real-time priority to ask for (`SCHED_FIFO`), with fine timer slack
    /// ([`crate::WorldOptions::priority`]); `None`: the normal class.
    #[serde(default)]
    pub priority: Option<i32>,
}

/// How an arm process ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// The world said stop.
    Stopped,
}

/// Why an arm process stopped serving before the world said stop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServeError {
    /// The transport refused an operation.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The world process went away.
    #[error("the world process is gone (parent process is {parent}, not the world {world})")]
    WorldGone {
        /// This process's parent now.
        parent: u32,
        /// The world's process id.
        world: u32,
    },
    /// The world's liveliness lapsed (a network transport: the world's host is gone or
    /// hung, or the link is down).
    #[error("the world is gone: {0}")]
    WorldLost(String),
}

impl From<IpcError> for ServeError {
    fn from(e: IpcError) -> Self {
        Self::Link(LinkError::Ipc(e))
    }
}

/// Serves the world over the run's shared memory until it says stop. `ctrl` is this arm's
/// controller, built from the same scenario and schedule as the world's, so its commands
/// are the in-process ones.
///
/// # Errors
/// [`ServeError::WorldGone`] when the world is no longer this process's parent (checked
/// before and while serving); [`ServeError::Link`] when iceoryx2 refuses the arm's node,
/// its ports, or a send, receive or wait on them.
pub fn serve(link: &RunLink, ctrl: &mut ArmController) -> Result<Exit, ServeError> {
    let mut transport = crate::shm::ShmArm::open(link)?;
    serve_on(&mut transport, link, ctrl)
}

/// Serves the world over `transport` until it says stop (the body of [`serve`], for any
/// transport).
///
/// # Errors
/// [`ServeError::WorldGone`] / [`ServeError::WorldLost`] when the transport says the world
/// is gone; [`ServeError::Link`] when it refuses a send, receive or wait.
pub fn serve_on(
    transport: &mut dyn ArmTransport,
    link: &RunLink,
    ctrl: &mut ArmController,
) -> Result<Exit, ServeError> {
    if let Some(p) = link.priority {
        // Best effort, as the world's: refused, the arm runs in the normal class.
        let _ = os::timer_slack(crate::world::REALTIME_TIMER_SLACK_NS);
        let _ = os::fifo(p);
    }
    let mut applied = 0_u32;
    let arm = link.arm as u32;
    let notify = link.wait.notifies();
    transport.send_command(
        &CommandMsg::with_message(
            Header::new(link.token, Kind::Hello, arm, 0, 0, 0.0),
            "hello",
        ),
        notify,
    )?;
    let mut last_seq = 0;
    let mut stall = match link.inject {
        Some(Injected::StallAt { tick, ms }) => Some((tick, Duration::from_millis(ms))),
        _ => None,
    };
    loop {
        let m = next_state(link, transport)?;
        match m.header.check(link.token) {
            Some(Kind::Stop) => return Ok(Exit::Stopped),
            Some(Kind::Tick) if m.header.arm == arm && m.header.seq > last_seq => {}
            _ => continue,
        }
        last_seq = m.header.seq;
        if let Some(Injected::HangAt(tick)) = link.inject
            && m.header.tick >= tick
        {
            // Hung: alive, silent. Still leave with the world, so nothing outlives a run.
            loop {
                std::thread::sleep(PARENT_CHECK);
                transport.world_alive()?;
            }
        }
        if let Some((tick, d)) = stall
            && m.header.tick >= tick
        {
            // Stalled: this request and every one until the sleep ends go unanswered.
            stall = None;
            std::thread::sleep(d);
            transport.world_alive()?;
            continue;
        }
        let h = m.header;
        if let Err(why) = catch_up(link, transport, ctrl, &mut applied, h.timing)? {
            transport.send_command(
                &CommandMsg::with_message(
                    Header::new(link.token, Kind::Error, arm, h.tick, h.seq, h.t),
                    &why,
                ),
                notify,
            )?;
            continue;
        }
        let reply = match ctrl.command(h.t, &m.state()) {
            Ok(c) => CommandMsg::new(
                Header::new(link.token, Kind::Tick, arm, h.tick, h.seq, h.t),
                &c,
            ),
            Err(e) => CommandMsg::with_message(
                Header::new(link.token, Kind::Error, arm, h.tick, h.seq, h.t),
                &e.to_string(),
            ),
        };
        transport.send_command(&reply, notify)?;
    }
}

/// How long an arm waits for a re-timing message its state announces (it is published
/// before the state, so it is normally there at once).
const RETIME_PATIENCE: Duration = Duration::from_secs(1);

/// Applies the world's re-timing messages until `applied` reaches `wanted` (the state's
/// timing version). `Ok(Err(reason))`: the timing cannot be applied (a missing or malformed
/// message, or the controller refused it) — the arm answers with an error.
fn catch_up(
    link: &RunLink,
    transport: &mut dyn ArmTransport,
    ctrl: &mut ArmController,
    applied: &mut u32,
    wanted: u32,
) -> Result<Result<(), String>, ServeError> {
    let deadline = Instant::now() + RETIME_PATIENCE;
    // every message the state announces is applied as one change: the world splits a long
    // list of a held arm's re-timings into consecutive messages, whose parts alone need
    // not be valid timings (a restart whose predecessor moves in the next part)
    let mut changes = Vec::new();
    let mut version = *applied;
    while version < wanted {
        let Some(m) = transport.receive_retime()? else {
            if Instant::now() >= deadline {
                return Ok(Err(format!(
                    "re-timing message {} announced but not received",
                    version + 1
                )));
            }
            std::thread::yield_now();
            continue;
        };
        if m.header.check(link.token) != Some(Kind::Retime) || m.version <= version {
            continue;
        }
        if m.version != version + 1 {
            return Ok(Err(format!(
                "re-timing message {} lost (received {})",
                version + 1,
                m.version
            )));
        }
        let Some(part) = m.changes() else {
            return Ok(Err(format!("re-timing message {} is malformed", m.version)));
        };
        changes.extend(part);
        version = m.version;
    }
    if let Err(e) = ctrl.retime(&changes) {
        return Ok(Err(format!("re-timing refused: {e}")));
    }
    *applied = version;
    Ok(Ok(()))
}

/// Waits for the next state sample, checking the world's liveness every [`PARENT_CHECK`]
/// and at once when the transport has news of it.
fn next_state(link: &RunLink, transport: &mut dyn ArmTransport) -> Result<StateMsg, ServeError> {
    let pacer = Pacer::new(link.wait, PARENT_CHECK, Instant::now());
    let mut next_check = Instant::now() + PARENT_CHECK;
    loop {
        if let Some(s) = transport.receive_state()? {
            return Ok(s);
        }
        let now = Instant::now();
        if transport.alarm() || now >= next_check {
            transport.world_alive()?;
            next_check = now + PARENT_CHECK;
        }
        // No deadline of its own: blocks last one slice, then the world is checked.
        match pacer.step(now, now + PARENT_CHECK) {
            Step::Spin => {}
            Step::Sleep(d) => std::thread::sleep(d),
            Step::Block(d) => transport.block(d)?,
        }
    }
}
