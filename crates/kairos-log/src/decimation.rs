//! When the writer writes and flushes in simulated time: the decimation grid of `/scene` and
//! `/clearance` ([`Decimator`]) and the flush schedule that bounds what a killed run loses
//! ([`FlushSchedule`]).

/// Tolerance of the decimation grid, s: `k / rate` computed from ticks may fall a few ulps
/// short.
const GRID_EPS: f64 = 1e-9;

/// Writes a message at the first time `t ≥ k / rate` (within [`GRID_EPS`]) for k = 0, 1, 2, …:
/// at most one per grid interval, never drifting. 0..=2 s at 1 kHz and 50 Hz gives 101.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Decimator {
    period: f64,
    next: u64,
}

impl Decimator {
    pub(crate) fn new(rate: f64) -> Self {
        Self {
            period: 1.0 / rate,
            next: 0,
        }
    }

    pub(crate) fn due(&self, t: f64) -> bool {
        t + GRID_EPS >= self.next as f64 * self.period
    }

    pub(crate) fn advance(&mut self, t: f64) {
        self.next = ((t + GRID_EPS) / self.period).floor() as u64 + 1;
    }
}

/// Flushes every half [`LogOptions::flush_interval`](crate::LogOptions::flush_interval) of
/// simulated time. Before each flush the caller waits until the previous one is on disk:
/// then a SIGKILL loses at most one interval, however far the writer thread lags. In real
/// time the previous flush (half an interval ago) is long written, so the loop does not wait.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FlushSchedule {
    interval: f64,
}

impl FlushSchedule {
    pub(crate) fn new(interval: f64) -> Self {
        Self { interval }
    }

    /// Whether a message at `t` triggers a flush, the last one having been at `last_t`.
    pub(crate) fn due(&self, t: f64, last_t: f64) -> bool {
        t >= last_t + 0.5 * self.interval
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimator_writes_on_the_grid_without_drift() {
        let mut d = Decimator::new(50.0);
        let mut n = 0;
        for tick in 0..=2000u64 {
            let t = tick as f64 * 0.001;
            if d.due(t) {
                d.advance(t);
                n += 1;
            }
        }
        assert_eq!(n, 101);
        // A coarse caller (every 30 ms) writes once per call, never twice per interval.
        let mut d = Decimator::new(50.0);
        let written = (0..10)
            .map(|k| k as f64 * 0.03)
            .filter(|&t| {
                let due = d.due(t);
                if due {
                    d.advance(t);
                }
                due
            })
            .count();
        assert_eq!(written, 10);
    }

    #[test]
    fn flushes_every_half_interval() {
        let f = FlushSchedule::new(0.5);
        assert!(!f.due(0.2, 0.0));
        assert!(f.due(0.25, 0.0));
        assert!(f.due(0.5, 0.25) && !f.due(0.499, 0.25));
    }
}
