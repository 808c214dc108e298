//! How a process waits for the sample it needs next.
//!
//! Measured on the 2-core target (see docs/performance.md): busy-polling five processes on two cores
//! collapses to ~100 ticks/s (the spinners starve the process they wait for); blocking on an
//! iceoryx2 event costs one wake-up (~15 µs on a VM) per sample; yielding keeps the cores
//! busy but hands them over at once. `Hybrid` — yield for a short spin budget, then block —
//! is the default: ~yield latency when the answer is quick, no burnt core when it is not.

use crate::error::IpcError;
use crate::ipc::Ipc;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use std::time::{Duration, Instant};

/// Blocks on `listener` for at most `d`. A signal ending the wait early (`EINTR`: Ctrl-C
/// reaches the whole process group) is a spurious wake, not an error: the caller checks
/// its stop flag and its condition again.
pub(crate) fn block_on(listener: &Listener<Ipc>, d: Duration, what: &str) -> Result<(), IpcError> {
    match listener.timed_wait(|_| {}, d) {
        Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(IpcError::new(what, e)),
    }
}

/// Waiting strategy (`--wait`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WaitStrategy {
    /// Spin on the sample (`spin_loop`); only sensible with a core per process.
    Poll,
    /// Spin with `sched_yield` between checks.
    Yield,
    /// Block on the iceoryx2 event (one wake-up per sample).
    Block,
    /// Yield for [`SPIN_BUDGET`], then block.
    Hybrid,
}

/// How long `Hybrid` yields before it blocks.
pub const SPIN_BUDGET: Duration = Duration::from_micros(50);

impl WaitStrategy {
    /// Every strategy, in the order of the benchmark tables.
    pub const ALL: [WaitStrategy; 4] = [Self::Poll, Self::Yield, Self::Block, Self::Hybrid];

    /// Its command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Poll => "poll",
            Self::Yield => "yield",
            Self::Block => "block",
            Self::Hybrid => "hybrid",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|w| w.name() == s)
    }

    /// Whether senders must notify the event (a waiter may be blocked on it).
    pub fn notifies(self) -> bool {
        matches!(self, Self::Block | Self::Hybrid)
    }
}

/// The strategy a run takes when `--wait` is not given, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WaitChoice {
    /// The strategy.
    pub strategy: WaitStrategy,
    /// Why, in words (printed by `kairos run`, kept in the log's `run` metadata).
    pub reason: String,
}

/// Cores this process may use (`std::thread::available_parallelism`; 1 if unknown).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The default strategy for a run in real time or lock-step with `arms` arm processes on
/// `cores` cores: the one that missed least where it was measured (docs/performance.md, "Real time under
/// load"), a missed 1 ms deadline weighing far more than a few µs of median latency.
///
/// - Lock-step has no deadline to miss: `hybrid`, within a few per cent of the fastest
///   (`yield`) and the only fast one that frees its core while an answer takes long.
/// - Real time with a core for every process and one to spare (`arms + 1 < cores`):
///   `yield`, the lowest latency, and no spinner waits for another's core.
/// - Real time with more processes than that: `block`. A spinning arm stays runnable, so
///   the scheduler gives the waiting processes (and any other load) their slices in turn and
///   a state can wait for its arm a whole slice; a blocked arm is woken by the kernel at
///   once, ahead of the spinners and the builds beside it.
pub fn default_wait(realtime: bool, arms: usize, cores: usize) -> WaitChoice {
    let processes = arms + 1;
    if !realtime {
        return WaitChoice {
            strategy: WaitStrategy::Hybrid,
            reason: "lock-step: no deadline to miss; hybrid is within a few per cent of the fastest and frees its core while an answer takes long".into(),
        };
    }
    if processes < cores {
        WaitChoice {
            strategy: WaitStrategy::Yield,
            reason: format!(
                "real time, {arms} arm(s) + world = {processes} processes < {cores} cores: every spinner has its own core"
            ),
        }
    } else {
        WaitChoice {
            strategy: WaitStrategy::Block,
            reason: format!(
                "real time, {arms} arm(s) + world = {processes} processes on {cores} cores: spinners would share cores, blocked arms are woken at once"
            ),
        }
    }
}

/// One step of a wait loop: what to do before checking the condition again.
#[derive(Debug)]
pub(crate) enum Step {
    /// Spin or yield, then check again.
    Spin,
    /// Block on the event for at most this long, then check again.
    Block(Duration),
    /// Sleep this long, then check again: a wait too short to block on the event, whose
    /// timeout is a socket timeout (`SO_RCVTIMEO`), rounded up to the kernel's tick (4–10 ms).
    Sleep(Duration),
}

/// Shortest wait worth blocking on an event (a socket timeout rounds up to a kernel tick).
pub const BLOCK_MIN: Duration = Duration::from_millis(12);

/// Sleep step of a wait shorter than [`BLOCK_MIN`] (timer precision: high-resolution).
pub const SLEEP_STEP: Duration = Duration::from_micros(50);

/// The wait loop's pacing: which [`Step`] comes next, given when the wait began (times are
/// the caller's: read off its clock).
#[derive(Debug)]
pub(crate) struct Pacer {
    strategy: WaitStrategy,
    begun: Instant,
    /// Longest single block, so the caller can check liveness in between.
    slice: Duration,
}

impl Pacer {
    /// A wait that begins at `now`.
    pub fn new(strategy: WaitStrategy, slice: Duration, now: Instant) -> Self {
        Self {
            strategy,
            begun: now,
            slice,
        }
    }

    fn block(left: Duration) -> Step {
        if left >= BLOCK_MIN {
            Step::Block(left)
        } else {
            Step::Sleep(left.min(SLEEP_STEP))
        }
    }

    /// The next step before `deadline`.
    pub fn step(&self, now: Instant, deadline: Instant) -> Step {
        let left = deadline.saturating_duration_since(now).min(self.slice);
        match self.strategy {
            WaitStrategy::Poll => {
                std::hint::spin_loop();
                Step::Spin
            }
            WaitStrategy::Yield => {
                std::thread::yield_now();
                Step::Spin
            }
            WaitStrategy::Block => Self::block(left),
            WaitStrategy::Hybrid => {
                if now.duration_since(self.begun) < SPIN_BUDGET {
                    std::thread::yield_now();
                    Step::Spin
                } else {
                    Self::block(left)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_blocks_in_real_time_unless_every_process_has_a_core_to_spare() {
        assert_eq!(default_wait(false, 8, 2).strategy, WaitStrategy::Hybrid);
        assert_eq!(default_wait(false, 1, 64).strategy, WaitStrategy::Hybrid);
        assert_eq!(default_wait(true, 4, 2).strategy, WaitStrategy::Block);
        assert_eq!(default_wait(true, 8, 2).strategy, WaitStrategy::Block);
        assert_eq!(default_wait(true, 1, 2).strategy, WaitStrategy::Block);
        assert_eq!(default_wait(true, 4, 6).strategy, WaitStrategy::Yield);
        assert_eq!(default_wait(true, 4, 5).strategy, WaitStrategy::Block);
        assert!(
            default_wait(true, 8, 2)
                .reason
                .contains("9 processes on 2 cores")
        );
    }

    #[test]
    fn names_round_trip() {
        for w in WaitStrategy::ALL {
            assert_eq!(WaitStrategy::parse(w.name()), Some(w));
        }
        assert_eq!(WaitStrategy::parse("busy"), None);
    }

    #[test]
    fn hybrid_spins_first_then_blocks_within_the_deadline() {
        let now = Instant::now();
        let p = Pacer::new(WaitStrategy::Hybrid, Duration::from_millis(100), now);
        assert!(matches!(
            p.step(now, now + Duration::from_secs(1)),
            Step::Spin
        ));
        let later = now + Duration::from_millis(1);
        match p.step(later, later + Duration::from_millis(30)) {
            Step::Block(d) => assert_eq!(d, Duration::from_millis(30)),
            s => panic!("expected a block, got {s:?}"),
        }
        match p.step(later, later + Duration::from_secs(3)) {
            Step::Block(d) => assert_eq!(d, Duration::from_millis(100), "capped by the slice"),
            s => panic!("expected a block, got {s:?}"),
        }
        // Too short for a socket timeout: fine-grained sleeps instead.
        match p.step(later, later + Duration::from_millis(1)) {
            Step::Sleep(d) => assert_eq!(d, SLEEP_STEP),
            s => panic!("expected a sleep, got {s:?}"),
        }
    }
}
