//! What an arm says when it asks for its setup, the host names and clocks it reports, and
//! the rule by which each end counts the other gone.

use serde::{Deserialize, Serialize};
use std::time::Duration;
use zenoh::Wait;
use zenoh::session::ZenohId;

/// While a peer's liveliness token is deleted but its session is not (a clean close in
/// progress, or zenoh re-declaring the token as its mesh changes), how soon an end looks
/// again: a token's deletion is a hint, the peer is gone when its session is gone too.
pub(crate) const RECHECK: Duration = Duration::from_millis(5);

/// Whether `session` still has a session with peer `peer`.
pub(crate) fn connected(session: &zenoh::Session, peer: ZenohId) -> bool {
    session.info().peers_zid().wait().any(|z| z == peer)
}

/// Arm → world, with its setup query: who it is and what it speaks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JoinRequest {
    /// [`kairos_runtime::msg::SCHEMA_VERSION`] of the arm's build.
    pub version: u32,
    /// The arm's kairos version (said in a refusal).
    pub kairos: String,
    /// The arm it serves.
    pub arm: String,
    /// Its host's name.
    pub host: String,
    /// Its wall clock at the query, ns since the Unix epoch.
    pub unix_ns: u64,
    /// Its zenoh session's id: the world counts the arm gone when this session is gone
    /// too, not on a liveliness deletion alone.
    #[serde(default)]
    pub zid: Option<String>,
}

/// This host's name (`uname -n`), or `unknown`.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_owned())
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// The wall clock, ns since the Unix epoch (0 before it).
pub fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}
