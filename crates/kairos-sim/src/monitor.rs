//! The collision monitor: every tick, the signed clearance of every pair of bodies
//! (arm–arm, arm–obstacle), with its minimum, when it happened, and the ticks in contact.

use kairos_geometry::{ArmShape, Obstacle, arm_arm, arm_obstacle};
use kairos_scenario::Scenario;
use serde::Serialize;

/// One pair's record over a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairClearance {
    /// `"left-right"` or `"left-obstacle 0"`.
    pub pair: String,
    /// Smallest clearance over the run [m] (negative: overlap).
    pub min: f64,
    /// When it occurred [s].
    pub time: f64,
    /// Ticks with negative clearance.
    pub contacts: u64,
}

#[derive(Debug, Clone, Copy)]
enum Other {
    Arm(usize),
    Obstacle(usize),
}

/// Accumulates every pair's clearance.
#[derive(Debug, Clone)]
pub struct ClearanceMonitor {
    pairs: Vec<(usize, Other, PairClearance)>,
    obstacles: Vec<Obstacle>,
    /// Every pair's clearance at the last tick observed.
    last: Vec<f64>,
}

impl ClearanceMonitor {
    /// Every arm–arm pair and every arm–obstacle pair of the scenario.
    pub fn new(s: &Scenario) -> Self {
        let mut pairs = Vec::new();
        let blank = |pair: String| PairClearance {
            pair,
            min: f64::INFINITY,
            time: 0.0,
            contacts: 0,
        };
        for (i, a) in s.arms.iter().enumerate() {
            for (j, b) in s.arms.iter().enumerate().skip(i + 1) {
                pairs.push((i, Other::Arm(j), blank(format!("{}-{}", a.name, b.name))));
            }
            for o in 0..s.obstacles.len() {
                pairs.push((
                    i,
                    Other::Obstacle(o),
                    blank(format!("{}-obstacle {o}", a.name)),
                ));
            }
        }
        Self {
            last: vec![f64::INFINITY; pairs.len()],
            pairs,
            obstacles: s.obstacles.clone(),
        }
    }

    /// Whether there is any pair to watch (a lone arm without obstacles has none).
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Takes one tick: the arms' shapes in scenario order.
    pub fn observe(&mut self, t: f64, shapes: &[ArmShape]) {
        for ((a, other, rec), last) in self.pairs.iter_mut().zip(&mut self.last) {
            let d = match other {
                Other::Arm(b) => arm_arm(&shapes[*a], &shapes[*b]).distance,
                Other::Obstacle(o) => arm_obstacle(&shapes[*a], &self.obstacles[*o]).distance,
            };
            if d < rec.min {
                rec.min = d;
                rec.time = t;
            }
            if d < 0.0 {
                rec.contacts += 1;
            }
            *last = d;
        }
    }

    /// The pairs' names, in record order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.pairs.iter().map(|(_, _, r)| r.pair.as_str())
    }

    /// Every pair's clearance at the last tick observed [m], in record order.
    pub fn last(&self) -> &[f64] {
        &self.last
    }

    /// The records, arm–arm pairs first per arm.
    pub fn finish(self) -> Vec<PairClearance> {
        self.pairs.into_iter().map(|(_, _, r)| r).collect()
    }
}
