//! The network transport of the multi-process runtime: arms on other hosts, over zenoh.
//!
//! The world and its arms run the same stepping, deadlines, holds and faults as on one
//! machine ([`kairos_runtime::world`], [`kairos_runtime::arm`]); only the link differs. This
//! crate is that link: [`NetWorld`] (the world's [`kairos_runtime::WorldTransport`]) and
//! [`NetArm`] (an arm's [`kairos_runtime::ArmTransport`]), moving the runtime's own
//! messages byte for byte ([`kairos_runtime::msg`]), so a lock-step run is bit-identical
//! over a network too.
//!
//! - **Setup** travels over the session: an arm [`join()`]s by name, with its message version,
//!   host and clock, and is served the setup its world's caller made; the run's token it
//!   carries keys everything after ([`keys`]).
//! - **Faults**: each end declares a liveliness token and announces a short lease
//!   ([`options::DEFAULT_LEASE_MS`]); the world's [`kairos_runtime::WorldTransport::lost`]
//!   names an arm whose token lapsed, an arm whose world's token lapsed stops.
//! - **Only the run's own peers**: mutual TLS with the run's CA ([`certs`] makes one for a
//!   lab); plain TCP on loopback, or off it only when asked (`--insecure`). The world admits
//!   each arm once, at its own message version, and names every peer it refuses.
//! - Multicast scouting is off: peers are named explicitly (the world listens, arms connect).
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

pub mod arm;
pub mod certs;
pub mod error;
pub mod join;
pub mod keys;
pub mod options;
pub mod relay;
pub mod world;

pub use arm::{Joined, NetArm, join};
pub use error::NetError;
pub use options::{Endpoint, NetOptions, Security, TlsFiles};
pub use world::NetWorld;
