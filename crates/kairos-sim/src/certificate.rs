//! The schedule's certificate checked against what ran. The scheduler certifies the exact
//! plant's sampled execution (every pair's clearance ≥ the margin at every instant, an
//! arm's own links never overlapping, every joint torque within its limit); on another plant (rapier) the run can fall short of it
//! by the plant mismatch. Rather than re-certify on rapier (its steps cannot be rescaled
//! like the model's normalised paths), the run's measured clearances and torques are
//! checked against the certificate, and every shortfall is reported.

use crate::metrics::Summary;
use kairos_scenario::Scenario;
use serde::Serialize;

/// One place where a run fell short of its schedule's certificate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Shortfall {
    /// `clearance` or `torque`.
    pub kind: &'static str,
    /// The pair (`"left-right"`) or the joint (`"left joint 2"`).
    pub what: String,
    /// What the run measured: the pair's smallest clearance \[m\] or the joint's largest
    /// `|τ|` [N·m].
    pub measured: f64,
    /// What the certificate promised: the margin \[m\] or the torque limit [N·m].
    pub limit: f64,
    /// When it was measured \[s\] (clearance; `null` for a torque).
    pub time: Option<f64>,
}

/// Every shortfall of a scheduled run (none for a run without a schedule: nothing was
/// certified).
pub fn shortfalls(scenario: &Scenario, summary: &Summary) -> Vec<Shortfall> {
    if summary.schedule.is_none() {
        return Vec::new();
    }
    let mut out: Vec<Shortfall> = summary
        .clearance
        .iter()
        .filter_map(|c| {
            // an arm's own links are certified not to overlap; every other pair the margin
            let limit = if c.own { 0.0 } else { scenario.margin };
            (c.min < limit).then(|| Shortfall {
                kind: "clearance",
                what: c.pair.clone(),
                measured: c.min,
                limit,
                time: Some(c.time),
            })
        })
        .collect();
    for (spec, arm) in scenario.arms.iter().zip(&summary.arms) {
        let Some(limits) = spec.tau_max else { continue };
        for (j, &m) in arm.max_torque.iter().enumerate() {
            if m > limits[j] {
                out.push(Shortfall {
                    kind: "torque",
                    what: format!("{} joint {}", arm.name, j + 1),
                    measured: m,
                    limit: limits[j],
                    time: None,
                });
            }
        }
    }
    out
}
