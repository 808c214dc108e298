//! The arm side: one process per arm (`kairos arm`, spawned by the world). It knows its
//! controller only; it answers every state it receives with the command for it, until the
//! world says stop — or until the world is gone (its parent process changes when the world
//! dies, even by SIGKILL). It learns that at once: the kernel sends it [`WORLD_DEATH_SIGNAL`]
//! when the world exits (`PR_SET_PDEATHSIG`), which also ends a blocking wait; and it
//! checks its parent every [`PARENT_CHECK`] in any case (the signal is tied to the thread
//! that spawned the arm, and a kernel may refuse it).

use crate::error::IpcError;
use crate::ipc::{self, ArmPorts, Ipc, RunId};
use crate::msg::{CommandMsg, Header, Kind, StateMsg};
use crate::os;
use crate::wait::{Pacer, Step, WaitStrategy, block_on};
use kairos_control::ArmController;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How often a waiting arm checks that the world is still its parent.
pub const PARENT_CHECK: Duration = Duration::from_millis(100);

/// The signal the kernel sends an arm when the thread that spawned it exits: SIGUSR1
/// (nothing else in kairos uses it; its handler only raises a flag).
pub const WORLD_DEATH_SIGNAL: i32 = signal_hook::consts::SIGUSR1;

/// Raised by [`WORLD_DEATH_SIGNAL`]: check the parent now.
#[derive(Debug)]
struct DeathWatch {
    raised: Arc<AtomicBool>,
}

impl DeathWatch {
    /// Installs the flag's handler, then asks for the signal. Best effort: without them
    /// the periodic check remains.
    fn install() -> Self {
        let raised = Arc::new(AtomicBool::new(false));
        if signal_hook::flag::register(WORLD_DEATH_SIGNAL, Arc::clone(&raised)).is_ok() {
            let _ = os::parent_death_signal(WORLD_DEATH_SIGNAL);
        }
        Self { raised }
    }

    /// Whether the signal came since the last call.
    fn take(&self) -> bool {
        self.raised.swap(false, Ordering::Relaxed)
    }
}

/// How long an arm retries opening the world's services.
const OPEN_TIMEOUT: Duration = Duration::from_secs(10);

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
    /// The run's token (and so its iceoryx2 prefix).
    pub token: u64,
    /// This arm's index in the scenario.
    pub arm: usize,
    /// How to wait for states.
    pub wait: WaitStrategy,
    /// The world's process id: the arm exits when its parent is no longer the world.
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
    /// iceoryx2 refused an operation.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The world process went away.
    #[error("the world process is gone (parent process is {parent}, not the world {world})")]
    WorldGone {
        /// This process's parent now.
        parent: u32,
        /// The world's process id.
        world: u32,
    },
}

fn world_alive(link: &RunLink) -> Result<(), ServeError> {
    let parent = std::os::unix::process::parent_id();
    if parent == link.world_pid {
        Ok(())
    } else {
        Err(ServeError::WorldGone {
            parent,
            world: link.world_pid,
        })
    }
}

/// Serves the world until it says stop. `ctrl` is this arm's controller, built from the
/// same scenario and schedule as the world's, so its commands are the in-process ones.
///
/// # Errors
/// [`ServeError::WorldGone`] when the world is no longer this process's parent (checked
/// before and while serving); [`ServeError::Ipc`] when iceoryx2 refuses the arm's node,
/// its ports, or a send, receive or wait on them.
pub fn serve(link: &RunLink, ctrl: &mut ArmController) -> Result<Exit, ServeError> {
    // Asked for before the first check: a world that died in between is seen by the check.
    let death = DeathWatch::install();
    world_alive(link)?;
    if let Some(p) = link.priority {
        // Best effort, as the world's: refused, the arm runs in the normal class.
        let _ = os::timer_slack(crate::world::REALTIME_TIMER_SLACK_NS);
        let _ = os::fifo(p);
    }
    let cfg = RunId { token: link.token }.config()?;
    let node = ipc::node(&cfg, &format!("kairos-arm-{}", link.arm))?;
    let sname = ipc::state_service(link.arm);
    let cname = ipc::command_service(link.arm);
    // A world that died while this arm was starting: leave at once.
    let ports = ArmPorts::open(&node, link.arm, OPEN_TIMEOUT, || world_alive(link))?;
    let ArmPorts {
        states: subscriber,
        wake: listener,
        commands: publisher,
        notifier,
        retime,
    } = ports;
    let rname = ipc::retime_service(link.arm);
    let mut applied = 0_u32;
    let arm = link.arm as u32;
    let send = |m: CommandMsg| -> Result<(), IpcError> {
        publisher
            .send_copy(m)
            .map_err(|e| IpcError::new(&cname, e))?;
        if link.wait.notifies() {
            let _ = notifier.notify();
        }
        Ok(())
    };
    send(CommandMsg::with_message(
        Header::new(link.token, Kind::Hello, arm, 0, 0, 0.0),
        "hello",
    ))?;
    let mut last_seq = 0;
    let mut stall = match link.inject {
        Some(Injected::StallAt { tick, ms }) => Some((tick, Duration::from_millis(ms))),
        _ => None,
    };
    loop {
        let m = next_state(link, &death, &subscriber, &listener, &sname)?;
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
                world_alive(link)?;
            }
        }
        if let Some((tick, d)) = stall
            && m.header.tick >= tick
        {
            // Stalled: this request and every one until the sleep ends go unanswered.
            stall = None;
            std::thread::sleep(d);
            world_alive(link)?;
            continue;
        }
        let h = m.header;
        if let Err(why) = catch_up(link, &retime, &rname, ctrl, &mut applied, h.timing)? {
            send(CommandMsg::with_message(
                Header::new(link.token, Kind::Error, arm, h.tick, h.seq, h.t),
                &why,
            ))?;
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
        send(reply)?;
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
    sub: &iceoryx2::port::subscriber::Subscriber<Ipc, crate::msg::RetimeMsg, ()>,
    what: &str,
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
        let Some(sample) = sub.receive().map_err(|e| IpcError::new(what, e))? else {
            if Instant::now() >= deadline {
                return Ok(Err(format!(
                    "re-timing message {} announced but not received",
                    version + 1
                )));
            }
            std::thread::yield_now();
            continue;
        };
        let m = *sample;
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
/// and at once when the death signal came.
fn next_state(
    link: &RunLink,
    death: &DeathWatch,
    subscriber: &iceoryx2::port::subscriber::Subscriber<Ipc, StateMsg, ()>,
    listener: &iceoryx2::port::listener::Listener<Ipc>,
    what: &str,
) -> Result<StateMsg, ServeError> {
    let pacer = Pacer::new(link.wait, PARENT_CHECK, Instant::now());
    let mut next_check = Instant::now() + PARENT_CHECK;
    loop {
        if let Some(s) = subscriber.receive().map_err(|e| IpcError::new(what, e))? {
            return Ok(*s);
        }
        let now = Instant::now();
        if death.take() || now >= next_check {
            world_alive(link)?;
            next_check = now + PARENT_CHECK;
        }
        // No deadline of its own: blocks last one slice, then the world is checked.
        match pacer.step(now, now + PARENT_CHECK) {
            Step::Spin => {}
            Step::Sleep(d) => std::thread::sleep(d),
            Step::Block(d) => {
                block_on(listener, d, what)?;
            }
        }
    }
}
