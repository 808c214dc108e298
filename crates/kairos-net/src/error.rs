//! Why a network run could not start, join or go on — each with what it is about.

use std::path::PathBuf;

/// A network transport's failure, named by what it is about.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetError {
    /// A malformed or contradictory endpoint.
    #[error("endpoint `{given}`: {reason}")]
    Endpoint {
        /// As given.
        given: String,
        /// What is wrong.
        reason: String,
    },
    /// Plain TCP off loopback without `--insecure`.
    #[error(
        "endpoint `{0}`: plain TCP off this machine lets any process that reaches it join the run; give --tls DIR (certificates of the run's CA: kairos certs --out DIR) or, on a network you trust, --insecure"
    )]
    Insecure(String),
    /// A lease out of range.
    #[error(
        "--lease-ms {0}: the liveliness lease must be {min} to {max} ms",
        min = crate::options::LEASE_RANGE_MS.0,
        max = crate::options::LEASE_RANGE_MS.1
    )]
    Lease(u64),
    /// A certificate file that is missing or unusable.
    #[error("{}: {reason}", path.display())]
    Tls {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// zenoh refused a configuration value (a bug if it happens: the values are ours).
    #[error("zenoh configuration {key}: {reason}")]
    Config {
        /// The key.
        key: String,
        /// zenoh's reason.
        reason: String,
    },
    /// The session could not open: a port in use, an unreachable or refusing peer.
    #[error("{role} {endpoint}: {reason}")]
    Open {
        /// `cannot listen on` / `cannot connect to`.
        role: &'static str,
        /// The endpoint.
        endpoint: String,
        /// Why, in words.
        reason: String,
    },
    /// The world turned this arm away, or did not answer.
    #[error("arm {arm}: {reason}")]
    Join {
        /// The arm.
        arm: String,
        /// Why.
        reason: String,
    },
    /// zenoh refused an operation on a key.
    #[error("zenoh ({what}): {reason}")]
    Zenoh {
        /// The key or the operation.
        what: String,
        /// zenoh's reason.
        reason: String,
    },
    /// Certificates could not be made or written.
    #[error("kairos certs: {0}")]
    Certs(String),
}

impl From<NetError> for kairos_runtime::LinkError {
    fn from(e: NetError) -> Self {
        kairos_runtime::LinkError::Net {
            transport: "zenoh",
            what: match &e {
                NetError::Zenoh { what, .. } => what.clone(),
                _ => "session".into(),
            },
            reason: match e {
                NetError::Zenoh { reason, .. } => reason,
                e => e.to_string(),
            },
        }
    }
}

/// zenoh's error on `what`.
pub(crate) fn zenoh(what: impl ToString, e: impl std::fmt::Display) -> NetError {
    NetError::Zenoh {
        what: what.to_string(),
        reason: words(e),
    }
}

/// A zenoh error in words: without the source location zenoh appends (`… at
/// /path/to/zenoh/src/x.rs:388.`), which says nothing to a user.
pub(crate) fn words(e: impl std::fmt::Display) -> String {
    let s = e.to_string();
    match s.find(" at /") {
        Some(i) if s[i..].contains(".rs:") => s[..i].trim_end_matches('.').to_owned(),
        _ => s,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn zenoh_source_locations_are_cut() {
        assert_eq!(
            super::words("Unable to connect. Timeout! at /root/x/src/net/o.rs:388."),
            "Unable to connect. Timeout!"
        );
        assert_eq!(super::words("Address in use"), "Address in use");
    }
}
