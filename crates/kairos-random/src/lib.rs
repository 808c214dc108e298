//! Seeded randomness shared by the tests, the benchmarks and `kairos sweep`: the SplitMix64
//! generator ([`rng::Rng`]) and the generator of random cells ([`cells::cell`] with its
//! [`cells::CellParams`], [`cells::random_cell`] for the tests' defaults), which writes
//! scenario text. Depends on nothing, so every floor may use it.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

pub mod cells;
pub mod rng;

pub use cells::CellParams;
pub use rng::{Rng, mix};
