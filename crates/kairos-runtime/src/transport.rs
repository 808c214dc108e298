//! What the world and an arm need of the link between them, whatever carries it: the same
//! stepping, deadlines, holds and faults run over shared memory on one machine
//! ([`crate::shm`], iceoryx2) or over a network (the crate `kairos-net`, zenoh).
//!
//! A transport moves the [`crate::msg`] payloads unchanged — the same bytes, headers and
//! checks — so a lock-step run is bit-identical over any of them. It owns nothing of the
//! run's logic: the world's request numbers, deadlines and faults stay in
//! [`crate::world`], the arm's answers in [`crate::arm`].

use crate::error::IpcError;
use crate::msg::{CommandMsg, RetimeMsg, StateMsg};
use std::time::Duration;

/// A transport refused an operation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinkError {
    /// iceoryx2 (the shared-memory transport).
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// A network transport: the resource (a key, an endpoint) and the reason.
    #[error("{transport} ({what}): {reason}")]
    Net {
        /// The transport's name (`zenoh`).
        transport: &'static str,
        /// The resource.
        what: String,
        /// Why, in words.
        reason: String,
    },
}

/// The world's end of its arms' links: arm `i` is the scenario's arm `i`.
pub trait WorldTransport {
    /// Sends arm `arm` its state; `notify`: wake it too (its wait strategy blocks).
    ///
    /// # Errors
    /// [`LinkError`] when the transport refuses the send (a gone receiver is not an error:
    /// the world's deadline catches that arm).
    fn send_state(&mut self, arm: usize, m: &StateMsg, notify: bool) -> Result<(), LinkError>;

    /// Sends arm `arm` a re-timing message.
    ///
    /// # Errors
    /// [`LinkError`] when the transport refuses the send.
    fn send_retime(&mut self, arm: usize, m: &RetimeMsg) -> Result<(), LinkError>;

    /// The next message from arm `arm`, if one is in (unchecked: the world checks it).
    ///
    /// # Errors
    /// [`LinkError`] when the transport cannot read.
    fn receive(&mut self, arm: usize) -> Result<Option<CommandMsg>, LinkError>;

    /// Waits up to `timeout` for any arm's message (a spurious early return is allowed).
    ///
    /// # Errors
    /// [`LinkError`] when the transport's wait fails.
    fn block(&mut self, timeout: Duration) -> Result<(), LinkError>;

    /// Why arm `arm`'s link is gone, if the transport knows it is (its peer's liveliness
    /// lapsed); `None` while it is up or the transport cannot tell (a child process's exit
    /// is the world's own check).
    fn lost(&mut self, arm: usize) -> Option<String>;

    /// Arm `arm` faulted and its process is gone: free what the transport kept for it.
    fn release(&mut self, arm: usize);

    /// The transport's own figures for the run's record (`None`: nothing beyond the
    /// world's, as shared memory).
    fn network(&mut self) -> Option<kairos_contract::NetworkStats> {
        None
    }
}

/// An arm's end of its link to the world.
pub trait ArmTransport {
    /// The next state from the world, if one is in.
    ///
    /// # Errors
    /// [`LinkError`] when the transport cannot read.
    fn receive_state(&mut self) -> Result<Option<StateMsg>, LinkError>;

    /// The next re-timing message, if one is in.
    ///
    /// # Errors
    /// [`LinkError`] when the transport cannot read.
    fn receive_retime(&mut self) -> Result<Option<RetimeMsg>, LinkError>;

    /// Sends the world a command (or a hello, an error); `notify`: wake it too.
    ///
    /// # Errors
    /// [`LinkError`] when the transport refuses the send.
    fn send_command(&mut self, m: &CommandMsg, notify: bool) -> Result<(), LinkError>;

    /// Waits up to `timeout` for the world's next state (a spurious early return is allowed).
    ///
    /// # Errors
    /// [`LinkError`] when the transport's wait fails.
    fn block(&mut self, timeout: Duration) -> Result<(), LinkError>;

    /// Whether the transport has news of the world since the last call (check it now,
    /// before the periodic check is due).
    fn alarm(&mut self) -> bool {
        false
    }

    /// Whether the world is still there.
    ///
    /// # Errors
    /// [`crate::ServeError::WorldGone`] (or [`crate::ServeError::WorldLost`]) once it is not.
    fn world_alive(&mut self) -> Result<(), crate::ServeError>;
}
