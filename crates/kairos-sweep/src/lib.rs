//! Sweeps: many runs of variants of a scenario, in parallel, into one results table.
//!
//! A sweep file ([`file::Sweep`]) names base scenarios and axes — any scenario field by
//! its path, a grid of values or random draws from the sweep's seed — combined as a
//! product, times `repeats`. Each variant is its base's TOML document with the axes'
//! values set ([`edit`]); `[cells]` instead of bases draws random cells ([`cells`]),
//! the seeded generator's parameters in the file, and the axes apply on top. Every variant is parsed again, so it is validated
//! like a file: a refused combination is a result row ([`row`]), never a failed sweep. [`exec`] runs the variants
//! in-process on a rayon pool; [`output`] writes the deterministic tables (sorted by
//! index), resumes, and merges shards into exactly the bytes of a one-machine run; [`report`](mod@report) reads
//! the finished files back into statistics per metric and axis value.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

pub mod cells;
pub mod edit;
pub mod exec;
pub mod file;
pub mod output;
pub mod report;
mod report_text;
pub mod row;

pub use exec::{Finished, Options, execute};
pub use file::{Sweep, Variant};
pub use output::{Manifest, OutputError, Shard, merge};
pub use report::{Data, Report, report};
pub use row::{Row, Status};
