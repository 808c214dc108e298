//! The real-time rules, decided from the times they are given (never read from a clock):
//! the absolute schedule and each tick's deadline, what a miss applies, when silence is a
//! hang, and which ticks the machine stalled.
//!
//! - Tick `k` starts at `t0 + k·period`, `t0` being the world's first tick; its deadline is
//!   the next tick's start, or half a period after the world woke if that is later (a world
//!   that woke late still gives its arms half a period, and so catches up by half a period
//!   per tick).
//! - A miss applies the arm's last command for up to `hold_last` misses in a row, then the
//!   hold law.
//! - An arm is hung when it has been silent for more than `hang_timeout` by the wall clock
//!   *and* over misses in a row that add up to `hang_timeout` of served ticks: a world the
//!   machine stalled does not make its arms look hung.
//! - A world stall: the world woke more than a period late, or its own wait loop stood
//!   still for more than half a period. The misses of such a tick are counted apart.
//! - **Behind**: the run cannot hold its rate when, over the last second
//!   ([`BEHIND_WINDOW`] of ticks), more than [`BEHIND_SHARE`] of the ticks were short — at
//!   least two arms (every arm, for a one-arm cell) missed their deadline outside a world
//!   stall — or when the world woke later than `hang_timeout`. One arm's misses are that
//!   arm's business (held, re-timed around, or hung); many arms missing together is the
//!   machine, and the world ends the run saying so.

use std::time::{Duration, Instant};

/// The span over which the share of short ticks is counted \[s\].
pub const BEHIND_WINDOW: f64 = 1.0;

/// The share of short ticks over [`BEHIND_WINDOW`] at which a run is behind.
pub const BEHIND_SHARE: f64 = 0.1;

/// Why a real-time run cannot hold its rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Behind {
    /// `short` of the last `window` ticks had several arms missing.
    Misses {
        /// Short ticks in the window.
        short: usize,
        /// Ticks in the window.
        window: usize,
    },
    /// The world woke this late (past the hang timeout).
    Late {
        /// How late.
        late: Duration,
    },
}

/// The real-time policy of one run.
#[derive(Debug, Clone)]
pub(crate) struct RealTime {
    /// Ticks per second of wall time, as given.
    rate_hz: f64,
    period: Duration,
    hold_last: u32,
    hang_timeout: Duration,
    /// Tick 0's start: the world's first real-time tick.
    t0: Option<Instant>,
    arms: Vec<Silence>,
    world_stalls: u64,
    /// The last [`BEHIND_WINDOW`] of ticks: whether each was short (a ring).
    window: Vec<bool>,
    /// Ticks recorded so far (the ring is full from `window.len()` on).
    seen: usize,
    /// Short ticks in the ring.
    short: usize,
}

/// One arm's silence and misses.
#[derive(Debug, Clone, Copy)]
struct Silence {
    /// Misses in a row.
    in_row: u32,
    /// When it last answered (or the run's start).
    last_answer: Instant,
    misses: u64,
    misses_in_world_stalls: u64,
}

/// The times of one tick, once the world woke for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Wake {
    /// How late the world woke.
    pub late: Duration,
    /// More than a period late: the machine stalled the world.
    pub late_by_a_period: bool,
    /// The commands of the tick are due by then.
    pub deadline: Instant,
}

/// What the world does for an arm that missed a tick's deadline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Miss {
    /// Apply its last command again.
    Last,
    /// Apply the hold law.
    Hold,
    /// It is hung (silent this long): a fault.
    Hung {
        /// Its silence by the wall clock.
        silent: Duration,
    },
}

impl RealTime {
    /// The policy for `arms` arms at `rate_hz` ticks per second; `now` stands in for the
    /// arms' last answer until the first tick.
    pub fn new(
        rate_hz: f64,
        hold_last: u32,
        hang_timeout: Duration,
        arms: usize,
        now: Instant,
    ) -> Self {
        let silence = Silence {
            in_row: 0,
            last_answer: now,
            misses: 0,
            misses_in_world_stalls: 0,
        };
        Self {
            rate_hz,
            period: Duration::from_secs_f64(1.0 / rate_hz),
            hold_last,
            hang_timeout,
            t0: None,
            arms: vec![silence; arms],
            world_stalls: 0,
            window: vec![false; ((BEHIND_WINDOW * rate_hz).round() as usize).max(1)],
            seen: 0,
            short: 0,
        }
    }

    /// The end of a tick: `missed` arms missed its deadline, the world woke `wake.late`
    /// (`stalled` from [`Self::stalled`]); `Some` once the run is behind (see the module).
    pub fn behind(&mut self, missed: usize, stalled: bool, wake: &Wake) -> Option<Behind> {
        if wake.late > self.hang_timeout {
            return Some(Behind::Late { late: wake.late });
        }
        let short = !stalled && missed >= self.arms.len().min(2);
        let n = self.window.len();
        let slot = self.seen % n;
        self.short -= usize::from(self.window[slot]);
        self.window[slot] = short;
        self.short += usize::from(short);
        self.seen += 1;
        (self.seen >= n && self.short as f64 > BEHIND_SHARE * n as f64).then_some(Behind::Misses {
            short: self.short,
            window: n,
        })
    }

    /// Ticks per second of wall time.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Tick 0's start, once the first tick began.
    pub fn t0(&self) -> Option<Instant> {
        self.t0
    }

    /// When `tick` starts by the wall clock. The first call, at `now`, sets the schedule's
    /// origin: silence is counted from the first tick, not from the spawn.
    pub fn start(&mut self, tick: u64, now: Instant) -> Instant {
        let t0 = match self.t0 {
            Some(t0) => t0,
            None => {
                for a in &mut self.arms {
                    a.last_answer = now;
                }
                self.t0 = Some(now);
                now
            }
        };
        t0 + self.period.mul_f64(tick as f64)
    }

    /// The world woke at `woke` for the tick that starts at `start`.
    pub fn woke(&self, start: Instant, woke: Instant) -> Wake {
        let late = woke.saturating_duration_since(start);
        Wake {
            late,
            late_by_a_period: late > self.period,
            deadline: (start + self.period).max(woke + self.period / 2),
        }
    }

    /// Arm `arm` answered the current request at `now`.
    pub fn answered(&mut self, arm: usize, now: Instant) {
        let a = &mut self.arms[arm];
        a.in_row = 0;
        a.last_answer = now;
    }

    /// Whether the machine stalled the world in this tick (`wake` from [`Self::woke`]; `gap`
    /// the longest standstill of its wait loop), and counts it.
    pub fn stalled(&mut self, wake: &Wake, gap: Duration) -> bool {
        let stalled = wake.late_by_a_period || gap > self.period / 2;
        if stalled {
            self.world_stalls += 1;
        }
        stalled
    }

    /// Arm `arm` missed the deadline of a tick (`stalled` from [`Self::stalled`]), seen at
    /// `now`; `has_last` says whether it ever gave a command.
    pub fn miss(&mut self, arm: usize, now: Instant, stalled: bool, has_last: bool) -> Miss {
        let a = &mut self.arms[arm];
        a.misses += 1;
        if stalled {
            a.misses_in_world_stalls += 1;
        }
        a.in_row += 1;
        let silent = now.saturating_duration_since(a.last_answer);
        // Each missed tick the world served gave the arm at least half a period to answer.
        let ticks_silent = f64::from(a.in_row) * self.period.as_secs_f64();
        if silent > self.hang_timeout && ticks_silent >= self.hang_timeout.as_secs_f64() {
            Miss::Hung { silent }
        } else if has_last && a.in_row <= self.hold_last {
            Miss::Last
        } else {
            Miss::Hold
        }
    }

    /// Ticks the machine stalled the world.
    pub fn world_stalls(&self) -> u64 {
        self.world_stalls
    }

    /// Arm `arm`'s misses, and those in ticks the machine stalled the world.
    pub fn misses(&self, arm: usize) -> (u64, u64) {
        let a = &self.arms[arm];
        (a.misses, a.misses_in_world_stalls)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::{Clock, FakeClock};

    #[test]
    fn a_run_is_behind_when_many_arms_miss_for_a_tenth_of_a_second_not_when_one_does() {
        let now = Instant::now();
        let wake = |late_ms: u64| Wake {
            late: Duration::from_millis(late_ms),
            late_by_a_period: late_ms > 1,
            deadline: now,
        };
        let mut rt = RealTime::new(1000.0, 3, Duration::from_millis(100), 4, now);
        // one arm missing every tick: its own business
        for _ in 0..3000 {
            assert_eq!(rt.behind(1, false, &wake(0)), None);
        }
        // two arms missing, 10 % of a second: not yet; one more tick: behind
        let mut rt = RealTime::new(1000.0, 3, Duration::from_millis(100), 4, now);
        for k in 0..1000 {
            let missed = if k % 10 == 1 { 2 } else { 0 };
            assert_eq!(rt.behind(missed, false, &wake(0)), None, "tick {k}");
        }
        assert_eq!(
            rt.behind(3, false, &wake(0)),
            Some(Behind::Misses {
                short: 101,
                window: 1000
            })
        );
        // misses in world stalls are the machine stalling the world, counted apart
        let mut rt = RealTime::new(1000.0, 3, Duration::from_millis(100), 4, now);
        for _ in 0..2000 {
            assert_eq!(rt.behind(4, true, &wake(50)), None);
        }
        // a world later than the hang timeout: behind at once
        assert_eq!(
            rt.behind(0, true, &wake(150)),
            Some(Behind::Late {
                late: Duration::from_millis(150)
            })
        );
        // a one-arm cell: its arm missing is every arm missing
        let mut rt = RealTime::new(1000.0, 3, Duration::from_millis(100), 1, now);
        let fired = (0..1000).position(|_| rt.behind(1, false, &wake(0)).is_some());
        assert_eq!(fired, Some(999));
    }

    const MS: Duration = Duration::from_millis(1);

    /// A 1 kHz run of one arm, driven as the world drives it.
    struct World {
        clock: FakeClock,
        rt: RealTime,
        tick: u64,
    }

    impl World {
        fn new(hold_last: u32, hang_timeout: Duration) -> Self {
            let clock = FakeClock::new();
            let rt = RealTime::new(1000.0, hold_last, hang_timeout, 1, clock.now());
            Self { clock, rt, tick: 0 }
        }

        /// Sleeps until the next tick's start (after `busy` of other work), then runs it:
        /// the arm answers `answer` after 0.1 ms, or else misses.
        fn tick(&mut self, busy: Duration, answer: bool, has_last: bool) -> Option<Miss> {
            self.clock.advance(busy);
            let now = self.clock.now();
            let start = self.rt.start(self.tick, now);
            if now < start {
                self.clock.sleep(start - now);
            }
            let wake = self.rt.woke(start, self.clock.now());
            self.tick += 1;
            if answer {
                self.clock.advance(MS / 10);
                self.rt.answered(0, self.clock.now());
                return None;
            }
            self.clock.sleep(wake.deadline - self.clock.now());
            let stalled = self.rt.stalled(&wake, Duration::ZERO);
            Some(self.rt.miss(0, self.clock.now(), stalled, has_last))
        }
    }

    #[test]
    fn the_schedule_is_absolute_and_the_deadline_the_next_start() {
        let w = World::new(3, 100 * MS);
        let mut rt = w.rt;
        let now = w.clock.now();
        assert_eq!(rt.start(0, now), now);
        assert_eq!(rt.start(5, now + 3 * MS), now + 5 * MS);
        let on_time = rt.woke(now + 5 * MS, now + 5 * MS);
        assert_eq!(on_time.deadline, now + 6 * MS);
        assert!(!on_time.late_by_a_period);
        // Woke 3 periods late: still half a period to answer.
        let late = rt.woke(now + 5 * MS, now + 8 * MS);
        assert_eq!(late.late, 3 * MS);
        assert!(late.late_by_a_period);
        assert_eq!(late.deadline, now + 8 * MS + MS / 2);
    }

    #[test]
    fn a_miss_applies_the_last_command_for_hold_last_ticks_then_the_hold_law() {
        let mut w = World::new(3, 100 * MS);
        // Never answered: nothing to repeat, the hold law at once.
        assert_eq!(w.tick(Duration::ZERO, false, false), Some(Miss::Hold));
        assert_eq!(w.tick(Duration::ZERO, true, true), None);
        let misses: Vec<_> = (0..6)
            .map(|_| w.tick(Duration::ZERO, false, true))
            .collect();
        let (last, hold) = (Some(Miss::Last), Some(Miss::Hold));
        assert_eq!(misses, [last, last, last, hold, hold, hold]);
        // A fresh command resets the count.
        assert_eq!(w.tick(Duration::ZERO, true, true), None);
        assert_eq!(w.tick(Duration::ZERO, false, true), last);
        assert_eq!(w.rt.misses(0), (8, 0));
        assert_eq!(w.rt.world_stalls(), 0);
    }

    #[test]
    fn silence_over_the_hang_timeout_counted_over_served_ticks_is_a_hang() {
        let mut w = World::new(3, 100 * MS);
        assert_eq!(w.tick(Duration::ZERO, true, true), None);
        let mut hung = None;
        for k in 1..=200u32 {
            if let Some(Miss::Hung { silent }) = w.tick(Duration::ZERO, false, true) {
                hung = Some((k, silent));
                break;
            }
        }
        // 100 missed ticks of 1 ms served, seen at tick 100's deadline; silent since the
        // answer 0.1 ms into tick 0.
        let (k, silent) = hung.expect("a silent arm is hung");
        assert_eq!(k, 100);
        assert_eq!(silent, 101 * MS - MS / 10);
    }

    #[test]
    fn a_stalled_world_does_not_make_an_arm_look_hung() {
        let mut w = World::new(3, 100 * MS);
        assert_eq!(w.tick(Duration::ZERO, true, true), None);
        // The machine froze the world for half a second: the arm is silent that long by
        // the wall clock, but only a few ticks were served.
        let after_stall = w.tick(500 * MS, false, true);
        assert_eq!(after_stall, Some(Miss::Last));
        for _ in 0..2 {
            assert_eq!(w.tick(Duration::ZERO, false, true), Some(Miss::Last));
        }
        assert_eq!(w.tick(Duration::ZERO, false, true), Some(Miss::Hold));
        // Its answer ends the silence.
        assert_eq!(w.tick(Duration::ZERO, true, true), None);
        assert_eq!(w.tick(Duration::ZERO, false, true), Some(Miss::Last));
    }

    #[test]
    fn a_late_worlds_ticks_count_as_world_stalls() {
        let mut w = World::new(3, 100 * MS);
        assert_eq!(w.tick(Duration::ZERO, true, true), None);
        // On time, missed: a miss, not a stall.
        w.tick(Duration::ZERO, false, true);
        assert_eq!((w.rt.world_stalls(), w.rt.misses(0)), (0, (1, 0)));
        // Woke 5 periods late, missed: a stall, and a miss in a stall.
        w.tick(5 * MS, false, true);
        assert_eq!((w.rt.world_stalls(), w.rt.misses(0)), (1, (2, 1)));
        // Late again, but the arm answered: a stall without a miss.
        w.clock.advance(5 * MS);
        let now = w.clock.now();
        let start = w.rt.start(w.tick, now);
        let wake = w.rt.woke(start, now);
        w.rt.answered(0, now);
        assert!(w.rt.stalled(&wake, Duration::ZERO));
        assert_eq!((w.rt.world_stalls(), w.rt.misses(0)), (2, (2, 1)));
        // On time but its wait loop stood still for more than half a period: a stall.
        let start = w.rt.start(w.tick + 100, now);
        let wake = w.rt.woke(start, start);
        assert!(!w.rt.stalled(&wake, MS / 2));
        assert!(w.rt.stalled(&wake, MS / 2 + Duration::from_nanos(1)));
        assert_eq!(w.rt.world_stalls(), 3);
    }
}
