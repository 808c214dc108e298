//! The runtime's figures of a run: latency histograms, per-arm counts, the world's stalls.

use super::Fault;
use serde::Serialize;
use std::time::Duration;

/// A latency histogram with 1 µs bins up to 20 ms (beyond: counted at 20 ms, max exact).
#[derive(Debug, Clone)]
pub(crate) struct Histogram {
    bins: Vec<u32>,
    count: u64,
    max_ns: u64,
}

const HIST_BINS: usize = 20_000;

impl Histogram {
    pub(crate) fn new() -> Self {
        Self {
            bins: vec![0; HIST_BINS],
            count: 0,
            max_ns: 0,
        }
    }

    pub(crate) fn add(&mut self, d: Duration) {
        let ns = d.as_nanos().min(u64::MAX as u128) as u64;
        let bin = ((ns / 1000) as usize).min(HIST_BINS - 1);
        self.bins[bin] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    /// The upper edge of the bin holding quantile `p` [µs].
    fn quantile_us(&self, p: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let rank = ((p * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0;
        for (i, &n) in self.bins.iter().enumerate() {
            seen += u64::from(n);
            if seen >= rank {
                return ((i + 1) as f64).min(self.max_ns as f64 / 1000.0);
            }
        }
        self.max_ns as f64 / 1000.0
    }

    pub(crate) fn summary(&self) -> Latency {
        Latency {
            samples: self.count,
            p50_us: self.quantile_us(0.5),
            p99_us: self.quantile_us(0.99),
            max_us: self.max_ns as f64 / 1000.0,
        }
    }
}

/// Latency percentiles (1 µs resolution).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Latency {
    /// Samples.
    pub samples: u64,
    /// Median [µs].
    pub p50_us: f64,
    /// 99th percentile [µs].
    pub p99_us: f64,
    /// Maximum [µs].
    pub max_us: f64,
}

/// One arm's runtime figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmStats {
    /// Arm name.
    pub name: String,
    /// Its process id.
    pub pid: u32,
    /// Requests answered in time.
    pub answered: u64,
    /// Ticks whose command was not in by the deadline (real time).
    pub misses: u64,
    /// Of those, in ticks where the machine stalled the world too (see `world_stalls`).
    pub misses_in_world_stalls: u64,
    /// Samples discarded as stale (a past request) or foreign.
    pub stale: u64,
    /// Ticks the hold law was applied.
    pub held_ticks: u64,
    /// From sending the state to having the command.
    pub latency: Latency,
}

/// The runtime's figures of a run (not part of the deterministic results).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuntimeStats {
    /// `lock-step` or `realtime`.
    pub mode: String,
    /// Wait strategy.
    pub wait: String,
    /// The world's scheduling class: `normal`, `SCHED_FIFO 10`, or `normal (SCHED_FIFO 10
    /// refused: …)` where the kernel did not permit it (the arms ask for the same).
    pub scheduling: String,
    /// Real-time rate [Hz] (`null` in lock-step).
    pub rate_hz: Option<f64>,
    /// Ticks run.
    pub ticks: u64,
    /// Wall time from tick 0 to the end [s].
    pub wall_s: f64,
    /// Ticks per second of wall time.
    pub ticks_per_s: f64,
    /// How late the world woke for its ticks (real time).
    pub world_lateness: Latency,
    /// Ticks where the machine stalled the world: it woke more than a period late, or its
    /// own wait loop stood still for more than half a period.
    pub world_stalls: u64,
    /// The longest standstill of the world's wait loop [µs].
    pub world_max_gap_us: f64,
    /// Per arm.
    pub arms: Vec<ArmStats>,
    /// Faults, in order.
    pub faults: Vec<Fault>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_quantiles() {
        let mut h = Histogram::new();
        for us in 1..=100u64 {
            h.add(Duration::from_micros(us) - Duration::from_nanos(500));
        }
        let s = h.summary();
        assert_eq!(s.samples, 100);
        assert_eq!(s.p50_us, 50.0);
        assert_eq!(s.p99_us, 99.0);
        assert!((s.max_us - 99.5).abs() < 1e-9);
        h.add(Duration::from_secs(1));
        assert_eq!(h.summary().max_us, 1e6);
    }
}
