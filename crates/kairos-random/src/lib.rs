//! Seeded randomness shared by the tests, the benchmarks and `kairos sweep`: the SplitMix64
//! generator ([`rng::Rng`]) and the generator of random cells ([`cells::random_cell`]),
//! which writes scenario text. Depends on nothing, so every floor may use it.
#![warn(missing_docs)]

pub mod cells;
pub mod rng;

pub use rng::{Rng, mix};
