//! The run pipeline as a library: a scenario, its resolved timing, a plant, a command
//! source (in-process controllers or arm processes) and observers give a run summary.
//!
//! Everything that runs a cell goes through [`Run`] — `kairos run`, `kairos bench`, the
//! tests and sweeps — so there is one simulation loop, and the monitors that make the
//! summary ([`tick::Monitors`]) are the same ones `kairos inspect` runs over a log.
//!
//! - [`timing`]: the scheduler's answer as a value ([`Timing`]); the scenario stays as
//!   written;
//! - [`run`]: the loop and its builder; [`local`]: the in-process command source;
//!   `multi`: the arm processes (`kairos arm`) and their setup;
//! - [`observer`], [`tick`], [`metrics`], [`monitor`], [`violations`]: who watches a run and what the
//!   summary is made of; [`trace`], [`csv`], [`runlog`], [`report`]: the outputs.
//!
//! # Features
//! - `rapier` (default): the rapier2d plant; without it a scenario on `plant = "rapier"`
//!   is refused at the plant ([`RunError::NotBuilt`]).
//! - `multi-process` (default): `multi`, the arm processes over iceoryx2
//!   (`kairos-runtime`); without it runs are in-process ([`Local`]) — the same arithmetic.
#![warn(missing_docs)]

pub mod certificate;
pub mod csv;
pub mod local;
pub mod metrics;
pub mod monitor;
#[cfg(feature = "multi-process")]
pub mod multi;
pub mod observer;
pub mod plant;
pub mod report;
pub mod retimer;
pub mod run;
pub mod runlog;
pub mod tick;
pub mod timing;
pub mod trace;
pub mod violations;

pub use local::Local;
pub use metrics::Summary;
pub use observer::{Fanout, Observer, Recorder, TickView};
pub use plant::{exact_plant, plant};
pub use run::{Ended, Run, RunError, Stop, run_recorded};
pub use timing::{Resolved, Timing, resolve};
