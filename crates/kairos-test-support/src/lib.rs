//! Fixtures shared by the tests and benchmarks of the workspace (dev-only, never a
//! dependency of a library): seeded random cells and their generator.
#![warn(missing_docs)]

pub mod cells;
