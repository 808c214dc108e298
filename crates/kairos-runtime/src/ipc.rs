//! The run's iceoryx2 domain: its prefix, its configuration, its service names and QoS, and
//! the ports on them — created by the world, opened by the arms.
//!
//! Every run has its own prefix `kairos_<token>_` on every shared-memory object and file,
//! so concurrent runs never see each other; the token also stamps every sample.

use crate::error::{Iceoryx2Error, IpcError};
use crate::msg::{CommandMsg, RetimeMsg, StateMsg};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::hash::{BuildHasher, Hasher};
use std::time::{Duration, Instant};

/// The iceoryx2 service variant of every run: POSIX shared memory between processes.
pub type Ipc = iceoryx2::service::ipc::Service;

/// Prefix of every kairos run's iceoryx2 resources.
pub const PREFIX_HEAD: &str = "kairos_";

/// A run's identity on the machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunId {
    /// Random, nonzero: stamps every sample and names the prefix.
    pub token: u64,
}

impl RunId {
    /// A fresh random identity (from the OS-seeded hasher, the pid and the clock).
    pub fn fresh() -> Self {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u32(std::process::id());
        if let Ok(d) = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
            h.write_u128(d.as_nanos());
        }
        Self {
            token: h.finish().max(1),
        }
    }

    /// The iceoryx2 prefix, `kairos_<16 hex digits>_`.
    pub fn prefix(&self) -> String {
        format!("{PREFIX_HEAD}{:016x}_", self.token)
    }

    /// Parses a prefix back (`None` if it is not one of ours).
    pub fn from_prefix(prefix: &str) -> Option<Self> {
        let hex = prefix.strip_prefix(PREFIX_HEAD)?.strip_suffix('_')?;
        if hex.len() != 16 {
            return None;
        }
        u64::from_str_radix(hex, 16)
            .ok()
            .map(|token| Self { token })
    }

    /// The iceoryx2 configuration of this run's domain.
    ///
    /// # Errors
    /// [`IpcError`] (on `prefix`) when iceoryx2 refuses the prefix as a file name.
    pub fn config(&self) -> Result<Config, IpcError> {
        let mut cfg = Config::default();
        cfg.global.prefix =
            FileName::new(self.prefix().as_bytes()).map_err(|e| IpcError::new("prefix", e))?;
        Ok(cfg)
    }
}

/// Per-arm state service (pub-sub world → arm, and its event).
pub fn state_service(arm: usize) -> String {
    format!("kairos/arm/{arm}/state")
}

/// Per-arm command service (pub-sub arm → world).
pub fn command_service(arm: usize) -> String {
    format!("kairos/arm/{arm}/command")
}

/// Per-arm re-timing service (pub-sub world → arm).
pub fn retime_service(arm: usize) -> String {
    format!("kairos/arm/{arm}/retime")
}

/// Re-timing messages an arm keeps unread: the world sends at most one per arm and tick,
/// and the arm reads them before answering that tick.
pub const RETIME_BUFFER: usize = 8;

/// The event every arm notifies after publishing a command.
pub const COMMAND_EVENT: &str = "kairos/commands";

/// Commands a world keeps unread per arm: the current one plus stale ones it drains.
pub const COMMAND_BUFFER: usize = 4;

/// An iceoryx2 service name.
///
/// # Errors
/// [`IpcError`] (on `name`) when iceoryx2 refuses `name` as a service name.
pub fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(|e| IpcError::new(name, e))
}

/// A node of this run, with iceoryx2's signal handling off (kairos handles signals).
/// iceoryx2 logs errors only (its warnings — e.g. about a peer caught mid-creation while
/// cleaning dead nodes — are noise here); `IOX2_LOG_LEVEL` raises it.
///
/// # Errors
/// [`IpcError`] (on `name`) when iceoryx2 refuses `name` as a node name or cannot create
/// the node.
pub fn node(cfg: &Config, name: &str) -> Result<Node<Ipc>, IpcError> {
    set_log_level_from_env_or(LogLevel::Error);
    let node_name = NodeName::new(name).map_err(|e| IpcError::new(name, e))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(cfg)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| IpcError::new(name, e))
}

/// The world's publisher of one arm's states.
pub(crate) type StatePub = Publisher<Ipc, StateMsg, ()>;
/// The world's subscriber to one arm's commands.
pub(crate) type CommandSub = Subscriber<Ipc, CommandMsg, ()>;

/// Creates [`COMMAND_EVENT`] for `arms` notifiers and returns the world's listener on it.
pub(crate) fn create_command_event(
    node: &Node<Ipc>,
    arms: usize,
) -> Result<Listener<Ipc>, IpcError> {
    node.service_builder(&service_name(COMMAND_EVENT)?)
        .event()
        .max_notifiers(arms.max(1))
        .max_listeners(1)
        .max_nodes(arms + 2)
        .create()
        .map_err(|e| IpcError::new(COMMAND_EVENT, e))?
        .listener_builder()
        .create()
        .map_err(|e| IpcError::new(COMMAND_EVENT, e))
}

/// The world's end of one arm's services.
pub(crate) struct WorldPorts {
    /// States to the arm.
    pub state_pub: StatePub,
    /// Wakes the arm after a state.
    pub notifier: Notifier<Ipc>,
    /// Commands from the arm.
    pub commands: CommandSub,
    /// Re-timings to the arm.
    pub retime_pub: Publisher<Ipc, RetimeMsg, ()>,
}

impl WorldPorts {
    /// Creates arm `arm`'s state, wake-up and command services, with their QoS.
    pub(crate) fn create(node: &Node<Ipc>, arm: usize) -> Result<Self, IpcError> {
        let sname = state_service(arm);
        let name = service_name(&sname)?;
        let state_pub = node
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
            .map_err(|e| IpcError::new(&sname, e))?
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|e| IpcError::new(&sname, e))?;
        let notifier = node
            .service_builder(&name)
            .event()
            .max_notifiers(1)
            .max_listeners(1)
            .max_nodes(2)
            .create()
            .map_err(|e| IpcError::new(&sname, e))?
            .notifier_builder()
            .create()
            .map_err(|e| IpcError::new(&sname, e))?;
        let cname = command_service(arm);
        let commands = node
            .service_builder(&service_name(&cname)?)
            .publish_subscribe::<CommandMsg>()
            .max_publishers(1)
            .max_subscribers(1)
            .max_nodes(2)
            .history_size(0)
            .subscriber_max_buffer_size(COMMAND_BUFFER)
            .subscriber_max_borrowed_samples(1)
            .enable_safe_overflow(true)
            .create()
            .map_err(|e| IpcError::new(&cname, e))?
            .subscriber_builder()
            .buffer_size(COMMAND_BUFFER)
            .create()
            .map_err(|e| IpcError::new(&cname, e))?;
        let rname = retime_service(arm);
        let retime_pub = node
            .service_builder(&service_name(&rname)?)
            .publish_subscribe::<RetimeMsg>()
            .max_publishers(1)
            .max_subscribers(1)
            .max_nodes(2)
            .history_size(0)
            .subscriber_max_buffer_size(RETIME_BUFFER)
            .subscriber_max_borrowed_samples(1)
            .create()
            .map_err(|e| IpcError::new(&rname, e))?
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|e| IpcError::new(&rname, e))?;
        Ok(Self {
            state_pub,
            notifier,
            commands,
            retime_pub,
        })
    }
}

/// An arm's end of its services.
pub(crate) struct ArmPorts {
    /// States from the world.
    pub states: Subscriber<Ipc, StateMsg, ()>,
    /// Woken after a state.
    pub wake: Listener<Ipc>,
    /// Commands to the world.
    pub commands: Publisher<Ipc, CommandMsg, ()>,
    /// Wakes the world after a command.
    pub notifier: Notifier<Ipc>,
    /// Re-timings from the world.
    pub retime: Subscriber<Ipc, RetimeMsg, ()>,
}

impl ArmPorts {
    /// Opens arm `arm`'s services, which the world may not have created yet: each open is
    /// retried for up to `patience`, and `between` runs before every retry (an `Err` gives up).
    pub(crate) fn open<E: From<IpcError>>(
        node: &Node<Ipc>,
        arm: usize,
        patience: Duration,
        mut between: impl FnMut() -> Result<(), E>,
    ) -> Result<Self, E> {
        let sname = state_service(arm);
        let cname = command_service(arm);
        let state_name = service_name(&sname)?;
        let command_name = service_name(&cname)?;
        let event_name = service_name(COMMAND_EVENT)?;
        let states = until_open(patience, &mut between, &sname, || {
            node.service_builder(&state_name)
                .publish_subscribe::<StateMsg>()
                .open()
        })?
        .subscriber_builder()
        .buffer_size(1)
        .create()
        .map_err(|e| IpcError::new(&sname, e))?;
        let wake = until_open(patience, &mut between, &sname, || {
            node.service_builder(&state_name).event().open()
        })?
        .listener_builder()
        .create()
        .map_err(|e| IpcError::new(&sname, e))?;
        let commands = until_open(patience, &mut between, &cname, || {
            node.service_builder(&command_name)
                .publish_subscribe::<CommandMsg>()
                .open()
        })?
        .publisher_builder()
        .max_loaned_samples(1)
        .create()
        .map_err(|e| IpcError::new(&cname, e))?;
        let notifier = until_open(patience, &mut between, COMMAND_EVENT, || {
            node.service_builder(&event_name).event().open()
        })?
        .notifier_builder()
        .create()
        .map_err(|e| IpcError::new(COMMAND_EVENT, e))?;
        let rname = retime_service(arm);
        let retime_name = service_name(&rname)?;
        let retime = until_open(patience, &mut between, &rname, || {
            node.service_builder(&retime_name)
                .publish_subscribe::<RetimeMsg>()
                .open()
        })?
        .subscriber_builder()
        .buffer_size(RETIME_BUFFER)
        .create()
        .map_err(|e| IpcError::new(&rname, e))?;
        Ok(Self {
            states,
            wake,
            commands,
            notifier,
            retime,
        })
    }
}

/// Opens service `what`, retrying for up to `patience` while it does not exist yet.
fn until_open<T, X: Into<Iceoryx2Error>, E: From<IpcError>>(
    patience: Duration,
    between: &mut impl FnMut() -> Result<(), E>,
    what: &str,
    mut open: impl FnMut() -> Result<T, X>,
) -> Result<T, E> {
    let deadline = Instant::now() + patience;
    loop {
        match open() {
            Ok(v) => return Ok(v),
            Err(e) if Instant::now() >= deadline => return Err(IpcError::new(what, e).into()),
            Err(_) => {
                between()?;
                std::thread::sleep(Duration::from_millis(5));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_round_trip_and_differ() {
        let a = RunId::fresh();
        let b = RunId::fresh();
        assert_ne!(a, b);
        assert_eq!(RunId::from_prefix(&a.prefix()), Some(a));
        assert_eq!(RunId::from_prefix("iox2_"), None);
        assert_eq!(RunId::from_prefix("kairos_xyz_"), None);
    }
}
