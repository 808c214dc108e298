//! The world's clock, injected: the system's monotonic clock in a run, a fake one in the
//! tests of the real-time policy ([`crate::world`]'s deadlines, misses, hangs and stalls).

use std::time::{Duration, Instant};

/// A monotonic clock the world reads and sleeps on.
pub trait Clock {
    /// Now.
    fn now(&self) -> Instant;

    /// Sleeps for `d` (at least).
    fn sleep(&self, d: Duration);
}

/// The operating system's monotonic clock ([`Instant::now`], [`std::thread::sleep`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SystemClock;

impl Clock for SystemClock {
    fn now(&self) -> Instant {
        Instant::now()
    }

    fn sleep(&self, d: Duration) {
        std::thread::sleep(d);
    }
}

/// A clock that only moves when told to: sleeping advances it at once.
#[cfg(test)]
#[derive(Debug)]
pub(crate) struct FakeClock(std::cell::Cell<Instant>);

#[cfg(test)]
impl FakeClock {
    pub fn new() -> Self {
        Self(std::cell::Cell::new(Instant::now()))
    }

    /// Moves the clock on by `d` (time passing while the world does something).
    pub fn advance(&self, d: Duration) {
        self.0.set(self.0.get() + d);
    }
}

#[cfg(test)]
impl Clock for FakeClock {
    fn now(&self) -> Instant {
        self.0.get()
    }

    fn sleep(&self, d: Duration) {
        self.advance(d);
    }
}
