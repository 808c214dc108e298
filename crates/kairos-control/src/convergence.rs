//! The convergence condition of the TBG controller (Eq. 40, 41 and EQUATIONS.md §5).

/// Parameters that break the convergence condition, with the bound they break.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ConvergenceError {
    /// The controller parameter to change: `"p"`, `"k3"` or `"zeta_rate"`.
    pub parameter: &'static str,
    /// What is violated, with the bound.
    pub message: String,
}

/// Checks that `x`, `ẋ`, `ẍ` and the joint motion converge exactly at `t_f`.
///
/// - Task axis `i` (Eq. 41): with `D = 4 k1 k2 − 1`, `p > 4 k2 (1 − β)` if `D ≥ 0`, else
///   `p > 4 k2 (1 − β) / (1 − √(1 − 4 k1 k2))`.
/// - Joint damping `k3_i` and subtask rate `c`: a virtual-time decay `e^(−r s)` becomes
///   `(t_f − t)^(r p / (1 − β))`; the joint acceleration vanishes at `t_f` only if
///   `r p > 2 (1 − β)`.
///
/// `zeta_rate` is `None` when the arm has no subtask (then `ζ` plays no part).
///
/// # Errors
/// A [`ConvergenceError`] for the first bound broken, naming the parameter to change: `"p"`
/// for Eq. 41 on a task axis, `"k3"` or `"zeta_rate"` for `r p > 2 (1 − β)` (a NaN breaks
/// every bound it enters).
pub fn check_convergence(
    p: f64,
    beta: f64,
    k1: [f64; 2],
    k2: [f64; 2],
    k3: &[f64],
    zeta_rate: Option<f64>,
) -> Result<(), ConvergenceError> {
    for axis in 0..2 {
        let (a, b) = (k1[axis], k2[axis]);
        let d = 4.0 * a * b - 1.0;
        let bound = if d >= 0.0 {
            4.0 * b * (1.0 - beta)
        } else {
            4.0 * b * (1.0 - beta) / (1.0 - (1.0 - 4.0 * a * b).sqrt())
        };
        if !(p > bound) {
            let case = if d >= 0.0 {
                format!("D = 4 k1 k2 - 1 = {d} >= 0, so p > 4 k2 (1 - beta) = {bound}")
            } else {
                format!(
                    "D = 4 k1 k2 - 1 = {d} < 0, so p > 4 k2 (1 - beta) / (1 - sqrt(1 - 4 k1 k2)) = {bound}"
                )
            };
            return Err(ConvergenceError {
                parameter: "p",
                message: format!(
                    "p = {p} breaks the convergence condition (Eq. 41) on task axis {} (k1 = {a}, k2 = {b}): {case} is required",
                    axis + 1
                ),
            });
        }
    }
    let joint_bound = 2.0 * (1.0 - beta);
    for (i, &r) in k3.iter().enumerate() {
        if !(r * p > joint_bound) {
            return Err(ConvergenceError {
                parameter: "k3",
                message: format!(
                    "k3[{i}] = {r} with p = {p}: joint motion does not stop at t_f unless k3 p > 2 (1 - beta) = {joint_bound}, i.e. k3 > {}",
                    joint_bound / p
                ),
            });
        }
    }
    if let Some(c) = zeta_rate
        && !(c * p > joint_bound)
    {
        return Err(ConvergenceError {
            parameter: "zeta_rate",
            message: format!(
                "zeta_rate = {c} with p = {p}: the subtask torque does not vanish at t_f unless zeta_rate p > 2 (1 - beta) = {joint_bound}, i.e. zeta_rate > {}",
                joint_bound / p
            ),
        });
    }
    Ok(())
}
