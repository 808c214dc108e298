//! Every line the command line prints goes through here (`outln!`, `out!`, `errln!`), never
//! through `println!`, which panics when the reader has gone. A closed stdout or stderr
//! (`kairos schedule … | head -1`: `EPIPE`) is not an error: what would have been printed
//! is dropped, the command finishes its files, and the exit code is the command's own.
//! Any other failure to write stdout (a full disk behind a redirection) is remembered and
//! makes a successful command exit 1.

use std::fmt;
use std::io::{self, Write};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// stdout's reader has gone: nothing more is written there.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);
/// stderr's reader has gone.
static STDERR_CLOSED: AtomicBool = AtomicBool::new(false);
/// The first failure to write stdout that was not a closed pipe.
static STDOUT_FAILED: Mutex<Option<String>> = Mutex::new(None);

/// Writes `args` (and a newline if `newline`) to stdout.
pub fn stdout(args: fmt::Arguments<'_>, newline: bool) {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return;
    }
    if let Err(e) = write(&mut io::stdout().lock(), args, newline) {
        STDOUT_CLOSED.store(true, Ordering::Relaxed);
        if e.kind() != io::ErrorKind::BrokenPipe
            && let Ok(mut first) = STDOUT_FAILED.lock()
        {
            first.get_or_insert(e.to_string());
        }
    }
}

/// Writes `args` and a newline to stderr (a failure there has nowhere to be reported).
pub fn stderr(args: fmt::Arguments<'_>) {
    if STDERR_CLOSED.load(Ordering::Relaxed) {
        return;
    }
    if write(&mut io::stderr().lock(), args, true).is_err() {
        STDERR_CLOSED.store(true, Ordering::Relaxed);
    }
}

fn write(w: &mut dyn Write, args: fmt::Arguments<'_>, newline: bool) -> io::Result<()> {
    w.write_fmt(args)?;
    if newline {
        w.write_all(b"\n")?;
    }
    w.flush()
}

/// Why stdout could not be written, if it failed other than by its reader going away.
pub fn stdout_failure() -> Option<String> {
    STDOUT_FAILED.lock().ok().and_then(|f| f.clone())
}

/// `println!` that survives a closed stdout.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::out::stdout(format_args!($($arg)*), true)
    };
}

/// `print!` that survives a closed stdout.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::out::stdout(format_args!($($arg)*), false)
    };
}

/// `eprintln!` that survives a closed stderr.
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::cli::out::stderr(format_args!($($arg)*))
    };
}
