//! The collision monitor: every tick, the signed clearance of every pair of bodies
//! (arm–arm, arm–obstacle, and an arm with itself where its links collide:
//! [`kairos_geometry::arm_self`]), with its minimum, when it happened, and the ticks in
//! contact.

use crate::trace::Trace;
use kairos_geometry::{ArmShape, Obstacle, arm_arm, arm_obstacle, arm_self};
use kairos_model::JVec;
use kairos_scenario::Scenario;
use kairos_schedule::Schedule;
use serde::Serialize;

/// One pair's record over a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairClearance {
    /// `"left-right"`, `"left-obstacle 0"` or `"left-self"` (its links with each other).
    pub pair: String,
    /// Smallest clearance over the run \[m\] (negative: overlap).
    pub min: f64,
    /// When it occurred \[s\].
    pub time: f64,
    /// Ticks with negative clearance.
    pub contacts: u64,
    /// Whether the pair is an arm with itself (certified against overlap, not the margin).
    #[serde(skip)]
    pub own: bool,
}

#[derive(Debug, Clone, Copy)]
enum Other {
    Arm(usize),
    Obstacle(usize),
    /// The arm's own links.
    Own,
}

/// Accumulates every pair's clearance.
#[derive(Debug, Clone)]
pub struct ClearanceMonitor {
    pairs: Vec<(usize, Other, PairClearance)>,
    obstacles: Vec<Obstacle>,
    /// Every pair's clearance at the last tick observed.
    last: Vec<f64>,
    /// Per arm, the index of its pair with itself (arms whose links collide).
    own: Vec<Option<usize>>,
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
            own: false,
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
            if a.arm.self_collision() {
                let own = PairClearance {
                    own: true,
                    ..blank(format!("{}-self", a.name))
                };
                pairs.push((i, Other::Own, own));
            }
        }
        let mut own = vec![None; s.arms.len()];
        for (k, (a, other, _)) in pairs.iter().enumerate() {
            if matches!(other, Other::Own) {
                own[*a] = Some(k);
            }
        }
        Self {
            last: vec![f64::INFINITY; pairs.len()],
            pairs,
            obstacles: s.obstacles.clone(),
            own,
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
                Other::Own => arm_self(&shapes[*a]).map_or(f64::INFINITY, |p| p.distance),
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

    /// The names of the arm–arm pairs (`true`) or of the arm–obstacle pairs (`false`), in
    /// record order (an arm with itself is neither).
    pub fn names_of(&self, arm_arm: bool) -> impl Iterator<Item = &str> {
        self.pairs
            .iter()
            .filter(move |(_, o, _)| match o {
                Other::Arm(_) => arm_arm,
                Other::Obstacle(_) => !arm_arm,
                Other::Own => false,
            })
            .map(|(_, _, r)| r.pair.as_str())
    }

    /// Arm `arm`'s clearance with itself at the last tick \[m\] (infinite for an arm whose
    /// links do not collide).
    pub fn last_own(&self, arm: usize) -> f64 {
        self.own
            .get(arm)
            .copied()
            .flatten()
            .map_or(f64::INFINITY, |k| self.last[k])
    }

    /// The smallest clearance at the last tick between the links of one arm, over the arms
    /// with self-collision \[m\] (infinite without any).
    pub fn last_within_arms(&self) -> f64 {
        self.pairs
            .iter()
            .zip(&self.last)
            .filter(|((_, o, _), _)| matches!(o, Other::Own))
            .fold(f64::INFINITY, |m, (_, d)| m.min(*d))
    }

    /// The smallest clearance at the last tick between two bodies (arm–arm, arm–obstacle:
    /// what the margin is for; an arm with itself is left out) \[m\].
    pub fn last_between_bodies(&self) -> f64 {
        self.pairs
            .iter()
            .zip(&self.last)
            .filter(|((_, o, _), _)| !matches!(o, Other::Own))
            .fold(f64::INFINITY, |m, (_, d)| m.min(*d))
    }

    /// Every pair's clearance at the last tick observed \[m\], in record order.
    pub fn last(&self) -> &[f64] {
        &self.last
    }

    /// The records: per arm its arm–arm pairs, its obstacles, itself.
    pub fn finish(self) -> Vec<PairClearance> {
        self.pairs.into_iter().map(|(_, _, r)| r).collect()
    }
}

/// Which clearance a curve follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Between {
    /// Between two bodies (arm–arm, arm–obstacle): what the margin is for.
    Bodies,
    /// Between the links of one arm (every arm with self-collision): what must stay ≥ 0.
    OwnLinks,
}

/// The smallest clearance of `which` pairs at each instant `(t, postures)` \[m\]: the
/// monitor's own distances, so its minimum over a run is the summary's smallest minimum of
/// those pairs. Empty when the scenario has no such pair to watch.
fn smallest_over(
    scenario: &Scenario,
    which: Between,
    instants: impl Iterator<Item = (f64, Vec<JVec>)>,
) -> Vec<(f64, f64)> {
    let mut monitor = ClearanceMonitor::new(scenario);
    let own = |o: &Other| matches!(o, Other::Own);
    let any = monitor
        .pairs
        .iter()
        .any(|(_, o, _)| own(o) == (which == Between::OwnLinks));
    if !any {
        return Vec::new();
    }
    let mut shapes = Vec::with_capacity(scenario.arms.len());
    instants
        .map(|(t, postures)| {
            shapes.clear();
            shapes.extend(
                scenario
                    .arms
                    .iter()
                    .zip(&postures)
                    .map(|(a, q)| ArmShape::new(&a.arm, q)),
            );
            monitor.observe(t, &shapes);
            let d = match which {
                Between::Bodies => monitor.last_between_bodies(),
                Between::OwnLinks => monitor.last_within_arms(),
            };
            (t, d)
        })
        .collect()
}

/// The smallest clearance of `which` pairs at every tick of a recorded run: `(t, d)`
/// [s, m]; the ticks every arm of the trace has (scenario order). Empty without such a pair.
pub fn smallest_clearance(scenario: &Scenario, trace: &Trace, which: Between) -> Vec<(f64, f64)> {
    let ticks = trace
        .arms
        .iter()
        .map(|a| a.samples.len())
        .min()
        .unwrap_or(0);
    if trace.arms.len() != scenario.arms.len() {
        return Vec::new();
    }
    smallest_over(
        scenario,
        which,
        (0..ticks).map(|k| {
            let t = trace.arms[0].samples[k].t;
            (t, trace.arms.iter().map(|a| a.samples[k].state.q).collect())
        }),
    )
}

/// The smallest clearance of `which` pairs the schedule predicts, from its planned postures
/// (the timed normalised paths) every `step` from 0 to `end` inclusive \[s\]: `(t, d)`
/// [s, m]. Empty without such a pair, or for a step that is not positive and finite.
pub fn predicted_clearance(
    scenario: &Scenario,
    schedule: &Schedule,
    end: f64,
    step: f64,
    which: Between,
) -> Vec<(f64, f64)> {
    if !(step > 0.0 && step.is_finite() && end.is_finite())
        || schedule.timelines.len() != scenario.arms.len()
    {
        return Vec::new();
    }
    let n = (end.max(0.0) / step).round() as usize;
    smallest_over(
        scenario,
        which,
        (0..=n).map(|k| {
            let t = k as f64 * step;
            (t, schedule.timelines.iter().map(|l| l.posture(t)).collect())
        }),
    )
}
