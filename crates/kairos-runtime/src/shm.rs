//! The shared-memory transport: the run's iceoryx2 ports ([`crate::ipc`]) behind the
//! [`WorldTransport`] and [`ArmTransport`] the world and the arms run on. The world is the
//! arms' parent: an arm knows its world is gone when its parent process changes (at once by
//! [`WORLD_DEATH_SIGNAL`], and every [`PARENT_CHECK`] in any case).

use crate::arm::{RunLink, ServeError};
use crate::error::IpcError;
use crate::ipc::{self, ArmPorts, COMMAND_EVENT, Ipc, RunId, WorldPorts};
use crate::msg::{CommandMsg, RetimeMsg, StateMsg};
use crate::os;
use crate::transport::{ArmTransport, LinkError, WorldTransport};
use crate::wait::block_on;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often a waiting arm checks that the world is still its parent.
pub const PARENT_CHECK: Duration = Duration::from_millis(100);

/// The signal the kernel sends an arm when the thread that spawned it exits: SIGUSR1
/// (nothing else in kairos uses it; its handler only raises a flag).
pub const WORLD_DEATH_SIGNAL: i32 = signal_hook::consts::SIGUSR1;

/// How long an arm retries opening the world's services.
const OPEN_TIMEOUT: Duration = Duration::from_secs(10);

/// The world's end over iceoryx2: its node, the command event, one set of ports per arm.
pub(crate) struct ShmWorld {
    ports: Vec<WorldPorts>,
    listener: Listener<Ipc>,
    /// The world's node (also keeps the ports alive).
    node: Node<Ipc>,
}

impl ShmWorld {
    /// Creates run `run`'s node and every service of its `arms` arms.
    pub(crate) fn create(run: RunId, arms: usize) -> Result<Self, IpcError> {
        let cfg = run.config()?;
        let node = ipc::node(&cfg, "kairos-world")?;
        let listener = ipc::create_command_event(&node, arms)?;
        let ports = (0..arms)
            .map(|i| WorldPorts::create(&node, i))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            ports,
            listener,
            node,
        })
    }
}

impl WorldTransport for ShmWorld {
    fn send_state(&mut self, arm: usize, m: &StateMsg, notify: bool) -> Result<(), LinkError> {
        let p = &self.ports[arm];
        // A dead subscriber only means zero receivers: the deadline catches that arm.
        p.state_pub
            .send_copy(*m)
            .map_err(|e| IpcError::new(ipc::state_service(arm), e))?;
        if notify {
            // A failed notify is a gone listener: again the deadline's business.
            let _ = p.notifier.notify();
        }
        Ok(())
    }

    fn send_retime(&mut self, arm: usize, m: &RetimeMsg) -> Result<(), LinkError> {
        self.ports[arm]
            .retime_pub
            .send_copy(*m)
            .map_err(|e| IpcError::new(ipc::retime_service(arm), e))?;
        Ok(())
    }

    fn receive(&mut self, arm: usize) -> Result<Option<CommandMsg>, LinkError> {
        let sample = self.ports[arm]
            .commands
            .receive()
            .map_err(|e| IpcError::new(ipc::command_service(arm), e))?;
        Ok(sample.map(|s| *s))
    }

    fn block(&mut self, timeout: Duration) -> Result<(), LinkError> {
        Ok(block_on(&self.listener, timeout, COMMAND_EVENT)?)
    }

    fn lost(&mut self, _arm: usize) -> Option<String> {
        // A child's exit is the world's own `waitpid`, immediate; nothing to add here.
        None
    }

    fn release(&mut self, _arm: usize) {
        // Its process is gone (reaped): let iceoryx2 release its ports and memory
        // (`Node::list` sees it dead now; the per-run prefix limits this to our run).
        let _ = self.node.try_cleanup_dead_nodes();
    }
}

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

/// An arm's end over iceoryx2: its node and ports, and the watch on its parent, the world.
pub(crate) struct ShmArm {
    ports: ArmPorts,
    death: DeathWatch,
    world_pid: u32,
    arm: usize,
    /// Keeps the ports alive.
    _node: Node<Ipc>,
}

/// The world is this process's parent, or it is gone.
fn parent_is(world_pid: u32) -> Result<(), ServeError> {
    let parent = std::os::unix::process::parent_id();
    if parent == world_pid {
        Ok(())
    } else {
        Err(ServeError::WorldGone {
            parent,
            world: world_pid,
        })
    }
}

impl ShmArm {
    /// Opens `link`'s ports (the world may not have created them yet: retried, while the
    /// world is alive). The death signal is asked for before the first check: a world that
    /// died in between is seen by the check.
    pub(crate) fn open(link: &RunLink) -> Result<Self, ServeError> {
        let death = DeathWatch::install();
        parent_is(link.world_pid)?;
        let cfg = RunId { token: link.token }.config()?;
        let node = ipc::node(&cfg, &format!("kairos-arm-{}", link.arm))?;
        // A world that died while this arm was starting: leave at once.
        let ports = ArmPorts::open(&node, link.arm, OPEN_TIMEOUT, || parent_is(link.world_pid))?;
        Ok(Self {
            ports,
            death,
            world_pid: link.world_pid,
            arm: link.arm,
            _node: node,
        })
    }
}

impl ArmTransport for ShmArm {
    fn receive_state(&mut self) -> Result<Option<StateMsg>, LinkError> {
        let s = self
            .ports
            .states
            .receive()
            .map_err(|e| IpcError::new(ipc::state_service(self.arm), e))?;
        Ok(s.map(|s| *s))
    }

    fn receive_retime(&mut self) -> Result<Option<RetimeMsg>, LinkError> {
        let s = self
            .ports
            .retime
            .receive()
            .map_err(|e| IpcError::new(ipc::retime_service(self.arm), e))?;
        Ok(s.map(|s| *s))
    }

    fn send_command(&mut self, m: &CommandMsg, notify: bool) -> Result<(), LinkError> {
        self.ports
            .commands
            .send_copy(*m)
            .map_err(|e| IpcError::new(ipc::command_service(self.arm), e))?;
        if notify {
            let _ = self.ports.notifier.notify();
        }
        Ok(())
    }

    fn block(&mut self, timeout: Duration) -> Result<(), LinkError> {
        Ok(block_on(
            &self.ports.wake,
            timeout,
            &ipc::state_service(self.arm),
        )?)
    }

    fn alarm(&mut self) -> bool {
        self.death.take()
    }

    fn world_alive(&mut self) -> Result<(), ServeError> {
        parent_is(self.world_pid)
    }
}
