//! The run's iceoryx2 domain: its prefix, its configuration, its service names and QoS.
//!
//! Every run has its own prefix `kairos_<token>_` on every shared-memory object and file,
//! so concurrent runs never see each other; the token also stamps every sample.

use crate::RuntimeError;
use iceoryx2::prelude::*;
use std::hash::{BuildHasher, Hasher};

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
    pub fn config(&self) -> Result<Config, RuntimeError> {
        let mut cfg = Config::default();
        cfg.global.prefix = FileName::new(self.prefix().as_bytes())
            .map_err(|e| RuntimeError::ipc("prefix", format!("{e:?}")))?;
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

/// The event every arm notifies after publishing a command.
pub const COMMAND_EVENT: &str = "kairos/commands";

/// Commands a world keeps unread per arm: the current one plus stale ones it drains.
pub const COMMAND_BUFFER: usize = 4;

/// An iceoryx2 service name.
pub fn service_name(name: &str) -> Result<ServiceName, RuntimeError> {
    ServiceName::new(name).map_err(|e| RuntimeError::ipc(name, format!("{e:?}")))
}

/// A node of this run, with iceoryx2's signal handling off (kairos handles signals).
/// iceoryx2 logs errors only (its warnings — e.g. about a peer caught mid-creation while
/// cleaning dead nodes — are noise here); `IOX2_LOG_LEVEL` raises it.
pub fn node(cfg: &Config, name: &str) -> Result<Node<Ipc>, RuntimeError> {
    set_log_level_from_env_or(LogLevel::Error);
    let node_name = NodeName::new(name).map_err(|e| RuntimeError::ipc(name, format!("{e:?}")))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(cfg)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| RuntimeError::ipc(name, format!("node: {e:?}")))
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
