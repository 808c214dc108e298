//! Step 2 — the torque-limited minimal duration of a path.
//!
//! `τ_i(u; t_f) = A_i(u) / t_f² + g_i(u)` must stay in `[−τmax_i, τmax_i]` at every sample:
//! `A_i > 0` needs `t_f² ≥ A_i / (τmax_i − g_i)`, `A_i < 0` needs `t_f² ≥ −A_i / (τmax_i + g_i)`,
//! both only possible when `|g_i| < τmax_i`. The smallest `t_f` is the largest of these
//! bounds: exact on the samples, closed form.

use crate::Path;
use kairos_model::JVec;

/// Why no duration satisfies the torque limits.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueInfeasible {
    /// Joint (from 1).
    pub joint: usize,
    /// Where along the path, `u ∈ [0, 1]`.
    pub u: f64,
    /// Gravity torque there [N·m].
    pub gravity: f64,
    /// The limit [N·m].
    pub limit: f64,
}

/// The smallest `t_f` \[s\] at which the path keeps every joint torque within `tau_max`.
///
/// # Errors
///
/// [`TorqueInfeasible`] when gravity alone reaches a joint's limit at some sample
/// (`|g_i| ≥ τmax_i`): no duration is slow enough.
pub fn min_duration(path: &Path, tau_max: &JVec) -> Result<f64, TorqueInfeasible> {
    min_duration_at(path, tau_max).map(|(t, _, _)| t)
}

/// [`min_duration`], with the joint (from 1) and the `u` that set it.
///
/// # Errors
///
/// As [`min_duration`]: [`TorqueInfeasible`] at the first sample where gravity alone
/// reaches a joint's limit.
pub fn min_duration_at(path: &Path, tau_max: &JVec) -> Result<(f64, usize, f64), TorqueInfeasible> {
    let n = path.dof();
    let mut t2 = 0.0_f64;
    let mut at = (1, 0.0);
    for (u, _, _, a, g) in path.samples() {
        for i in 0..n {
            let (a, g, lim) = (a[i], g[i], tau_max[i]);
            if g.abs() >= lim {
                return Err(TorqueInfeasible {
                    joint: i + 1,
                    u,
                    gravity: g,
                    limit: lim,
                });
            }
            let need = if a > 0.0 {
                a / (lim - g)
            } else if a < 0.0 {
                -a / (lim + g)
            } else {
                0.0
            };
            if need > t2 {
                t2 = need;
                at = (i + 1, u);
            }
        }
    }
    Ok((t2.sqrt(), at.0, at.1))
}

/// The largest `|τ_i| / τmax_i` along the path at duration `t_f` (1 = at the limit).
pub fn torque_ratio(path: &Path, tau_max: &JVec, t_f: f64) -> f64 {
    let n = path.dof();
    let mut worst = 0.0_f64;
    for k in 0..=path.intervals() {
        let tau = path.torque(k, t_f);
        for i in 0..n {
            worst = worst.max(tau[i].abs() / tau_max[i]);
        }
    }
    worst
}
