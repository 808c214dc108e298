//! An arm's posture over absolute time: waiting at `q0`, moving along timed paths,
//! holding each arrival posture until its next motion (for ever after the last one).

use crate::Path;
use kairos_model::JVec;
use std::sync::Arc;

/// One timed motion.
#[derive(Debug, Clone)]
pub struct Motion {
    /// Start [s].
    pub start: f64,
    /// Duration [s].
    pub t_f: f64,
    /// The normalised path.
    pub path: Arc<Path>,
}

impl Motion {
    /// Arrival [s].
    pub fn arrival(&self) -> f64 {
        self.start + self.t_f
    }

    /// Bound on the speed of any link point during the motion [m/s].
    pub fn point_speed(&self) -> f64 {
        self.path.point_speed() / self.t_f
    }
}

/// An arm's timeline; motions are in time order and do not overlap.
#[derive(Debug, Clone)]
pub struct Timeline {
    q0: JVec,
    motions: Vec<Motion>,
}

impl Timeline {
    /// An arm that holds `q0`.
    pub fn new(q0: JVec) -> Self {
        Self {
            q0,
            motions: Vec::new(),
        }
    }

    /// Appends a motion that starts at or after the last arrival.
    pub fn push(&mut self, m: Motion) {
        debug_assert!(
            self.motions
                .last()
                .is_none_or(|l| m.start >= l.arrival() - 1e-12)
        );
        self.motions.push(m);
    }

    /// The motions.
    pub fn motions(&self) -> &[Motion] {
        &self.motions
    }

    /// Time after which the arm never moves again.
    pub fn settled(&self) -> f64 {
        self.motions.last().map_or(0.0, Motion::arrival)
    }

    /// Posture at time `t`.
    pub fn posture(&self, t: f64) -> JVec {
        let mut q = self.q0;
        for m in &self.motions {
            if t < m.start {
                break;
            }
            if t < m.arrival() {
                return m.path.posture((t - m.start) / m.t_f);
            }
            q = m.path.end();
        }
        q
    }

    /// Bound on link-point speed over `[t0, t1]` [m/s] (zero while holding).
    pub fn speed(&self, t0: f64, t1: f64) -> f64 {
        self.motions
            .iter()
            .filter(|m| m.start < t1 && m.arrival() > t0)
            .fold(0.0, |v, m| v.max(m.point_speed()))
    }

    /// The first motion boundary strictly after `t` (infinity if none).
    pub fn next_event(&self, t: f64) -> f64 {
        self.motions
            .iter()
            .flat_map(|m| [m.start, m.arrival()])
            .find(|&e| e > t)
            .unwrap_or(f64::INFINITY)
    }
}
