//! The write discipline of every file kairos produces (SQLite's and git's): an output is
//! written to `<path>.partial`, flushed and synced, then renamed onto its final name, so a
//! file under its final name is always complete; a `.partial` is locked by its writer
//! while it is written, so another process can tell a live writer from a stopped one.
//!
//! - [`Plan`]: a command's outputs, checked together before any work — no two overlap
//!   (equal paths, one the other's `.partial`, a file one of a directory's outputs), each
//!   is a new or regular file (a symlink is resolved to its target; a FIFO, a device or a
//!   socket is refused, never replaced), its directory is creatable and writable, a
//!   record (a run log) is not replaced without `--force`, and the free space covers what
//!   can be known of the size.
//! - [`Partial`] and [`write_atomic`]: the writing itself.
//! - [`DirLock`]: a directory locked while a process works in it (a sweep's).
//! - [`Failure`]: a failed write, naming its path, the operation and the errno.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

mod atomic;
pub mod errno;
mod failure;
mod lock;
mod plan;
mod space;

pub use atomic::{Partial, in_use, partial_path, write_atomic};
pub use failure::Failure;
pub use lock::{DirLock, LockError};
pub use plan::{Checked, Plan, Refusal, kind_words};
