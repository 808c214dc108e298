//! The runtime's figures of a run: latency histograms, per-arm counts, the world's stalls.

use kairos_contract::Latency;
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

    /// The upper edge of the bin holding quantile `p` \[µs\].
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
