//! An arm's posture over absolute time: waiting at `q0`, moving along timed paths,
//! holding each arrival posture until its next motion (for ever after the last one).

use crate::Path;
use kairos_control::warp::TimeMap;
use kairos_model::JVec;
use std::sync::Arc;

/// One timed motion.
#[derive(Debug, Clone)]
pub struct Motion {
    /// Start \[s\].
    pub start: f64,
    /// Duration \[s\].
    pub t_f: f64,
    /// The normalised path.
    pub path: Arc<Path>,
    /// A re-timed motion's time map and actual arrival (`None`: as planned). The path is
    /// the same (`kairos_control::warp`), only the time it is walked at changes.
    pub warp: Option<Arc<(TimeMap, f64)>>,
}

impl Motion {
    /// A motion as planned.
    pub fn new(start: f64, t_f: f64, path: Arc<Path>) -> Self {
        Self {
            start,
            t_f,
            path,
            warp: None,
        }
    }

    /// Arrival \[s\].
    pub fn arrival(&self) -> f64 {
        self.warp.as_ref().map_or(self.start + self.t_f, |w| w.1)
    }

    /// Where along its path the motion is at `t`, `u ∈ [0, 1]`.
    pub fn u(&self, t: f64) -> f64 {
        match &self.warp {
            None => (t - self.start) / self.t_f,
            Some(w) => (w.0.eval(t).0 - self.start) / self.t_f,
        }
    }

    /// Bound on the speed of any link point during the motion [m/s].
    pub fn point_speed(&self) -> f64 {
        let rate = self
            .warp
            .as_ref()
            .map_or(1.0, |w| w.0.max_rate_from(f64::NEG_INFINITY));
        self.path.point_speed() * rate / self.t_f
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
                return m.path.posture(m.u(t));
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
