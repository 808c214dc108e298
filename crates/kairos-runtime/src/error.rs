//! iceoryx2's refusals, kept as values: which resource, and iceoryx2's own error.

use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::listener::{ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::NotifierCreateError;
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::port::{ReceiveError, SendError};
use iceoryx2::prelude::SemanticStringError;
use iceoryx2::service::builder::event::{EventCreateError, EventOpenError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError,
};
use iceoryx2::service::service_name::ServiceNameError;

/// iceoryx2 refused an operation on one of the run's resources.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("iceoryx2 ({what}): {source}")]
pub struct IpcError {
    /// The resource: a service, a node, or the run's prefix.
    pub what: String,
    /// iceoryx2's error.
    #[source]
    pub source: Iceoryx2Error,
}

impl IpcError {
    /// iceoryx2's `error` on the resource `what`.
    pub fn new(what: impl ToString, error: impl Into<Iceoryx2Error>) -> Self {
        Self {
            what: what.to_string(),
            source: error.into(),
        }
    }
}

/// One of iceoryx2's errors, by the operation that failed.
///
/// Each says iceoryx2's variant name, as its `Debug` writes it (`AlreadyExists`): iceoryx2's
/// own `Display` prefixes the type (`EventCreateError::AlreadyExists`), and kairos's messages
/// have always shown the bare variant. This enum is the one place that text is made.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[allow(missing_docs)] // each variant is named after the iceoryx2 error it holds
pub enum Iceoryx2Error {
    #[error("{0:?}")]
    Name(#[from] SemanticStringError),
    #[error("{0:?}")]
    ServiceName(#[from] ServiceNameError),
    #[error("node: {0:?}")]
    Node(#[from] NodeCreationFailure),
    #[error("{0:?}")]
    EventCreate(#[from] EventCreateError),
    #[error("{0:?}")]
    EventOpen(#[from] EventOpenError),
    #[error("{0:?}")]
    PublishSubscribeCreate(#[from] PublishSubscribeCreateError),
    #[error("{0:?}")]
    PublishSubscribeOpen(#[from] PublishSubscribeOpenError),
    #[error("{0:?}")]
    ListenerCreate(#[from] ListenerCreateError),
    #[error("{0:?}")]
    NotifierCreate(#[from] NotifierCreateError),
    #[error("{0:?}")]
    PublisherCreate(#[from] PublisherCreateError),
    #[error("{0:?}")]
    SubscriberCreate(#[from] SubscriberCreateError),
    #[error("{0:?}")]
    Send(#[from] SendError),
    #[error("{0:?}")]
    Receive(#[from] ReceiveError),
    #[error("{0:?}")]
    Wait(#[from] ListenerWaitError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_show_the_bare_variant_as_before() {
        let e = IpcError::new("kairos/commands", EventCreateError::AlreadyExists);
        assert_eq!(e.to_string(), "iceoryx2 (kairos/commands): AlreadyExists");
        let e = IpcError::new("kairos-world", NodeCreationFailure::InsufficientPermissions);
        assert_eq!(
            e.to_string(),
            "iceoryx2 (kairos-world): node: InsufficientPermissions"
        );
        assert!(std::error::Error::source(&e).is_some());
    }
}
