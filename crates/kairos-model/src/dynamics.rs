//! Joint-space dynamics `M(q) q̈ + h(q, q̇) + g(q) = τ` (Eq. 1), computed in absolute
//! link angles and mapped to relative joints by suffix sums (`θ = S q`, `S` lower
//! triangular of ones: `M_q = Sᵀ M_θ S`, `h_q = Sᵀ h_θ`, `g_q = Sᵀ g_θ`).

use crate::{Arm, JMat, JVec, Jacobian, Kinematics, MAX_JOINTS, MassFactor, Vec2, kernel};

/// Every dynamic term of one state `(q, q̇)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// Forward kinematics at `q`.
    pub kin: Kinematics,
    /// End-effector Jacobian `J` (2 × n).
    pub jacobian: Jacobian,
    /// Bias acceleration `J̇ q̇ = −Σ_a l_a θ̇_a² (cos θ_a, sin θ_a)` [m/s²].
    pub jdot_qdot: Vec2,
    /// End-effector velocity `ẋ = J q̇` [m/s].
    pub velocity: Vec2,
    /// Mass matrix `M(q)` [kg·m²], symmetric positive definite.
    pub mass: JMat,
    /// Coriolis and centrifugal torques `h = C(q, q̇) q̇` [N·m].
    pub bias: JVec,
    /// Gravity torques `g(q)` [N·m].
    pub gravity: JVec,
}

impl Dynamics {
    /// Cholesky factor of `M`; `None` only for non-finite input.
    #[inline]
    pub fn factor(&self) -> Option<MassFactor> {
        MassFactor::new(&self.mass, self.kin.n)
    }
}

/// Sums `v[a]` over `a ≥ j` in place: maps absolute-angle generalised forces to joint torques.
fn suffix_sum(v: &mut JVec, n: usize) {
    for a in (0..n.saturating_sub(1)).rev() {
        v[a] += v[a + 1];
    }
}

/// `Sᵀ A S` for a matrix in absolute angles: `B[j][k] = Σ_{a≥j} Σ_{b≥k} A[a][b]`.
fn congruence(a: &mut JMat, n: usize) {
    for r in 0..n {
        for c in (0..n.saturating_sub(1)).rev() {
            a[(r, c)] += a[(r, c + 1)];
        }
    }
    for c in 0..n {
        for r in (0..n.saturating_sub(1)).rev() {
            a[(r, c)] += a[(r + 1, c)];
        }
    }
}

/// `q̈ = M⁻¹ (τ − h − g)` for an arm of exactly `N` joints.
#[inline]
fn forward<const N: usize>(arm: &Arm, q: &JVec, qd: &JVec, tau: &JVec) -> Option<JVec> {
    let mut cos = [0.0; N];
    let mut sin = [0.0; N];
    let mut theta = 0.0;
    for a in 0..N {
        theta += q[a];
        let (s, c) = theta.sin_cos();
        cos[a] = c;
        sin[a] = s;
    }
    let thd = kernel::absolute_rates::<N>(qd);
    let (mut m, hg) = kernel::mass_and_bias::<N>(arm, &cos, &sin, &thd);
    let mut rhs = [0.0; N];
    for a in 0..N {
        rhs[a] = tau[a] - hg[a];
    }
    if !kernel::cholesky::<N, N>(&mut m) {
        return None;
    }
    kernel::solve::<N, N>(&m, &mut rhs);
    let mut out = JVec::zeros();
    for a in 0..N {
        out[a] = rhs[a];
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

impl Arm {
    /// All dynamic terms at `(q, q̇)`.
    #[inline]
    pub fn dynamics(&self, q: &JVec, qd: &JVec) -> Dynamics {
        let n = self.n;
        let kin = self.kinematics(q);
        let (c, s) = (&kin.cos, &kin.sin);
        let mut thd = [0.0; MAX_JOINTS];
        let mut acc = 0.0;
        for a in 0..n {
            acc += qd[a];
            thd[a] = acc;
        }
        let mut mass = JMat::zeros();
        let mut bias = JVec::zeros();
        let mut gravity = JVec::zeros();
        let mut jdot_qdot = Vec2::zeros();
        let g = self.gravity;
        for a in 0..n {
            let mut ha = 0.0;
            for b in 0..n {
                let hab = self.h[a][b];
                mass[(a, b)] = hab * (c[a] * c[b] + s[a] * s[b]);
                ha += hab * (s[a] * c[b] - c[a] * s[b]) * thd[b] * thd[b];
            }
            bias[a] = ha;
            gravity[a] = self.mu[a] * (g.x * s[a] - g.y * c[a]);
            jdot_qdot -= self.length[a] * thd[a] * thd[a] * Vec2::new(c[a], s[a]);
        }
        congruence(&mut mass, n);
        suffix_sum(&mut bias, n);
        suffix_sum(&mut gravity, n);
        let jacobian = kin.jacobian();
        let velocity = jacobian * qd;
        Dynamics {
            kin,
            jacobian,
            jdot_qdot,
            velocity,
            mass,
            bias,
            gravity,
        }
    }

    /// Mass matrix `M(q)`.
    pub fn mass_matrix(&self, q: &JVec) -> JMat {
        self.dynamics(q, &JVec::zeros()).mass
    }

    /// A Coriolis matrix `C(q, q̇)` with `C q̇ = h` and `Ṁ − 2C` skew-symmetric:
    /// `C_θ[a][b] = H_ab sin(θ_a − θ_b) θ̇_b`, mapped by `Sᵀ C_θ S`.
    pub fn coriolis_matrix(&self, q: &JVec, qd: &JVec) -> JMat {
        let n = self.n;
        let kin = self.kinematics(q);
        let (c, s) = (&kin.cos, &kin.sin);
        let mut thd = [0.0; MAX_JOINTS];
        let mut acc = 0.0;
        for a in 0..n {
            acc += qd[a];
            thd[a] = acc;
        }
        let mut cm = JMat::zeros();
        for a in 0..n {
            for b in 0..n {
                cm[(a, b)] = self.h[a][b] * (s[a] * c[b] - c[a] * s[b]) * thd[b];
            }
        }
        congruence(&mut cm, n);
        cm
    }

    /// Joint acceleration `q̈ = M⁻¹ (τ − h − g)` under torque `τ`; `None` for non-finite
    /// state. The plant's hot path: it builds only `M`, `h` and `g`, in arrays sized for
    /// this arm's joint count (one monomorphised kernel per `n`), and factorises `M` in place.
    #[inline]
    pub fn forward_dynamics(&self, q: &JVec, qd: &JVec, tau: &JVec) -> Option<JVec> {
        match self.n {
            2 => forward::<2>(self, q, qd, tau),
            3 => forward::<3>(self, q, qd, tau),
            4 => forward::<4>(self, q, qd, tau),
            5 => forward::<5>(self, q, qd, tau),
            6 => forward::<6>(self, q, qd, tau),
            7 => forward::<7>(self, q, qd, tau),
            8 => forward::<8>(self, q, qd, tau),
            _ => None,
        }
    }

    /// Total mechanical energy `½ q̇ᵀ M q̇ + V(q)` \[J\], with `V = −Σ m_i (g · r_ci)`.
    pub fn energy(&self, q: &JVec, qd: &JVec) -> f64 {
        let kin = self.kinematics(q);
        let m = self.mass_matrix(q);
        let kinetic = 0.5 * qd.dot(&(m * qd));
        let mut potential = 0.0;
        for a in 0..self.n {
            let com = kin.points[a] + self.links[a].com * kin.direction(a);
            potential -= self.links[a].mass * self.gravity.dot(&com);
        }
        kinetic + potential
    }
}
