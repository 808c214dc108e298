//! The run pipeline as a library: a scenario, its resolved timing, a plant, a command
//! source (in-process controllers or arm processes) and observers give a run summary.
//!
//! Everything that runs a cell goes through [`Run`] — `kairos run`, `kairos bench`, the
//! tests and sweeps — so there is one simulation loop, and the monitors that make the
//! summary ([`tick::Monitors`]) are the same ones `kairos inspect` runs over a log.
//!
//! - [`timing`]: the scheduler's answer as a value ([`Timing`]); the scenario stays as
//!   written;
//! - [`spec`]: one place that builds a run ([`RunSpec`]: plant, log, loop, summary) —
//!   `kairos run`, `kairos bench` and the sweeps' rows;
//! - [`run`]: the loop and its builder; [`local`]: the in-process command source;
//!   `multi`: the arm processes (`kairos arm`) and their setup; `bench`: the runtime's
//!   and the log's benchmarks (`kairos bench`);
//! - [`observer`], [`tick`], [`metrics`], [`monitor`], [`violations`]: who watches a run and what the
//!   summary is made of; [`trace`], [`csv`], [`runlog`], [`report`]: the outputs; [`text`]:
//!   the tables `kairos` prints; [`verdict`]: a run judged (the exit codes).
//!
//! # Features
//! - `rapier` (default): the rapier2d plant; without it a scenario on `plant = "rapier"`
//!   is refused at the plant ([`RunError::NotBuilt`]).
//! - `multi-process` (default): `multi`, the arm processes over iceoryx2
//!   (`kairos-runtime`); without it runs are in-process ([`Local`]) — the same arithmetic.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

#[cfg(feature = "multi-process")]
pub mod bench;
pub mod certificate;
pub mod csv;
pub mod local;
pub mod metrics;
pub mod monitor;
#[cfg(feature = "multi-process")]
pub mod multi;
#[cfg(feature = "zenoh")]
pub mod net;
pub mod observer;
pub mod plant;
pub mod report;
pub mod retimer;
pub mod run;
pub mod runlog;
pub mod spec;
pub mod text;
pub mod tick;
pub mod timing;
pub mod trace;
pub mod verdict;
pub mod violations;

pub use local::Local;
pub use metrics::Summary;
pub use observer::{Fanout, Observer, Recorder, TickView};
pub use plant::{exact_plant, plant};
pub use run::{Ended, Run, RunError, Stop, run_recorded};
pub use spec::{Parts, RunSpec};
pub use timing::{Resolved, Timing, resolve};
pub use verdict::Verdict;
