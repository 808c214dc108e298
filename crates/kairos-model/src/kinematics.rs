//! Forward kinematics and the end-effector Jacobian.

use crate::{Arm, JVec, Jacobian, MAX_JOINTS, Vec2};

/// Forward kinematics of one posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    pub(crate) n: usize,
    /// `cos θ_a` of the absolute link angles.
    pub(crate) cos: [f64; MAX_JOINTS],
    /// `sin θ_a` of the absolute link angles.
    pub(crate) sin: [f64; MAX_JOINTS],
    /// Joint positions `p_0 = base, p_1, …, p_n = x` \[m\].
    pub(crate) points: [Vec2; MAX_JOINTS + 1],
}

impl Kinematics {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// End-effector position `x` \[m\].
    #[inline]
    pub fn end_effector(&self) -> Vec2 {
        self.points[self.n]
    }

    /// Joint positions `p_0 … p_n` \[m\]; `p_0` is the base, `p_n` the end effector. Link `i`
    /// (from 1) is the capsule around the segment `p_{i−1} p_i`.
    pub fn points(&self) -> &[Vec2] {
        &self.points[..=self.n]
    }

    /// The end-effector Jacobian `J = ∂x/∂q` (2 × n): column `j` is `e_z × (x − p_{j−1})`.
    #[inline]
    pub fn jacobian(&self) -> Jacobian {
        let mut j = Jacobian::zeros();
        let x = self.end_effector();
        for col in 0..self.n {
            let r = x - self.points[col];
            j[(0, col)] = -r.y;
            j[(1, col)] = r.x;
        }
        j
    }

    /// The smallest singular value of `J` \[m\]: the end-effector speed per unit joint speed
    /// in the direction the arm moves worst; 0 at a kinematic singularity (the arm on one
    /// line through its base), the reach-sized scale at a well-conditioned posture.
    /// From the eigenvalues of the 2 × 2 `J Jᵀ`, `λ_min = (tr − √(tr² − 4 det)) / 2`,
    /// computed as `det / λ_max` to avoid cancellation.
    pub fn sigma_min(&self) -> f64 {
        let j = self.jacobian();
        let a = j * j.transpose();
        let tr = a[(0, 0)] + a[(1, 1)];
        let det = (a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)]).max(0.0);
        let disc = ((a[(0, 0)] - a[(1, 1)]).powi(2) + 4.0 * a[(0, 1)] * a[(1, 0)]).max(0.0);
        let l_max = 0.5 * (tr + disc.sqrt());
        if l_max > 0.0 {
            (det / l_max).sqrt()
        } else {
            0.0
        }
    }

    /// Absolute angle cosines and sines of link `a` (from 0).
    #[inline]
    pub fn direction(&self, a: usize) -> Vec2 {
        Vec2::new(self.cos[a], self.sin[a])
    }
}

impl Arm {
    /// Forward kinematics at posture `q` \[rad\].
    #[inline]
    pub fn kinematics(&self, q: &JVec) -> Kinematics {
        let mut cos = [0.0; MAX_JOINTS];
        let mut sin = [0.0; MAX_JOINTS];
        let mut points = [Vec2::zeros(); MAX_JOINTS + 1];
        points[0] = self.base;
        let mut theta = 0.0;
        for a in 0..self.n {
            theta += q[a];
            let (s, c) = theta.sin_cos();
            cos[a] = c;
            sin[a] = s;
            points[a + 1] = points[a] + self.length[a] * Vec2::new(c, s);
        }
        let tip = points[self.n];
        for p in points.iter_mut().skip(self.n + 1) {
            *p = tip;
        }
        Kinematics {
            n: self.n,
            cos,
            sin,
            points,
        }
    }

    /// End-effector position at posture `q` \[m\].
    #[inline]
    pub fn end_effector(&self, q: &JVec) -> Vec2 {
        self.kinematics(q).end_effector()
    }

    /// End-effector velocity `ẋ = J q̇` [m/s].
    pub fn end_effector_velocity(&self, q: &JVec, qd: &JVec) -> Vec2 {
        self.kinematics(q).jacobian() * qd
    }
}
