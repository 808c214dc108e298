//! Joint position limits: per joint an interval `[lo, hi]` of the relative joint angle
//! `q_j` \[rad\], or none (`(−∞, ∞)`), as in MoveIt's `joint_limits.yaml` or a URDF `<limit>`.

use crate::{JVec, MAX_JOINTS};

/// The position limits of an arm's joints (relative angles, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    lo: [f64; MAX_JOINTS],
    hi: [f64; MAX_JOINTS],
}

/// A joint outside its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitViolation {
    /// The joint, from 0.
    pub joint: usize,
    /// Its angle \[rad\].
    pub value: f64,
    /// The limit it passed \[rad\] (`lo` or `hi`).
    pub limit: f64,
    /// How far beyond it \[rad\] (> 0).
    pub excess: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self::none()
    }
}

impl JointLimits {
    /// No joint limited.
    pub const fn none() -> Self {
        Self {
            lo: [f64::NEG_INFINITY; MAX_JOINTS],
            hi: [f64::INFINITY; MAX_JOINTS],
        }
    }

    /// Limits per joint, `None` for an unlimited joint; the caller checks `lo < hi`.
    pub fn new(limits: &[Option<(f64, f64)>]) -> Self {
        let mut out = Self::none();
        for (j, l) in limits.iter().enumerate().take(MAX_JOINTS) {
            if let Some((lo, hi)) = *l {
                out.lo[j] = lo;
                out.hi[j] = hi;
            }
        }
        out
    }

    /// Whether any joint is limited.
    pub fn any(&self) -> bool {
        self.lo.iter().any(|v| v.is_finite()) || self.hi.iter().any(|v| v.is_finite())
    }

    /// Joint `j`'s interval (`(−∞, ∞)` when unlimited).
    pub fn get(&self, j: usize) -> (f64, f64) {
        (self.lo[j], self.hi[j])
    }

    /// The joint furthest outside its limits among the first `n`, if any.
    pub fn violation(&self, q: &JVec, n: usize) -> Option<LimitViolation> {
        let mut worst: Option<LimitViolation> = None;
        for j in 0..n.min(MAX_JOINTS) {
            let v = q[j];
            let (excess, limit) = if v < self.lo[j] {
                (self.lo[j] - v, self.lo[j])
            } else if v > self.hi[j] {
                (v - self.hi[j], self.hi[j])
            } else {
                continue;
            };
            if worst.is_none_or(|w| excess > w.excess) {
                worst = Some(LimitViolation {
                    joint: j,
                    value: v,
                    limit,
                    excess,
                });
            }
        }
        worst
    }

    /// How far joint `j` is beyond its limits \[rad\] (0 inside).
    pub fn excess(&self, j: usize, v: f64) -> f64 {
        (self.lo[j] - v).max(v - self.hi[j]).max(0.0)
    }
}
