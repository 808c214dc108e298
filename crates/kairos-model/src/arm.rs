//! The arm's parameters and the constants derived from them once.

use crate::{JointLimits, MAX_JOINTS, MIN_JOINTS, Vec2};

/// One rigid link: a uniform capsule around the segment from its proximal joint to its
/// distal joint (or the end effector).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// Joint-to-joint length `l_i` \[m\].
    pub length: f64,
    /// Mass `m_i` \[kg\].
    pub mass: f64,
    /// Distance `c_i` of the centre of mass from the proximal joint, along the link \[m\].
    pub com: f64,
    /// Moment of inertia `I_i` about the centre of mass [kg·m²].
    pub inertia: f64,
    /// Capsule radius of the link's collision geometry \[m\].
    pub radius: f64,
}

/// Why an arm model cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The number of links is outside `[MIN_JOINTS, MAX_JOINTS]`.
    #[error("an arm needs {MIN_JOINTS} to {MAX_JOINTS} links, got {0}")]
    LinkCount(usize),
    /// A link parameter is not finite or outside its range.
    #[error("link {link}: {field} = {value}: {reason}")]
    LinkParameter {
        /// Link index, counted from 1.
        link: usize,
        /// Parameter name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// Base or gravity is not finite.
    #[error("{0} must be finite")]
    NotFinite(&'static str),
}

/// A planar serial arm of `n` revolute joints.
///
/// Besides the parameters it keeps the constants of the absolute-angle form of the
/// dynamics (EQUATIONS.md §1): with `θ` the absolute link angles,
/// `M_θ[a][b] = H_ab cos(θ_a − θ_b)` where
/// `H_aa = I_a + m_a c_a² + l_a² Σ_{i>a} m_i` and `H_ab = l_min(a,b) μ_max(a,b)` for `a ≠ b`,
/// with the first moments `μ_a = m_a c_a + l_a Σ_{i>a} m_i`.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    pub(crate) n: usize,
    pub(crate) base: Vec2,
    pub(crate) gravity: Vec2,
    pub(crate) links: [Link; MAX_JOINTS],
    pub(crate) length: [f64; MAX_JOINTS],
    pub(crate) mu: [f64; MAX_JOINTS],
    pub(crate) h: [[f64; MAX_JOINTS]; MAX_JOINTS],
    pub(crate) limits: JointLimits,
    pub(crate) self_collision: bool,
}

impl Arm {
    /// Builds an arm with its base at `base` \[m\] under the gravity acceleration `gravity`
    /// [m/s²] (world frame; `(0, −9.81)` for a vertical cell, zero for a horizontal one).
    ///
    /// # Errors
    /// [`ModelError::LinkCount`] for fewer than [`MIN_JOINTS`] or more than [`MAX_JOINTS`]
    /// links, [`ModelError::NotFinite`] for a non-finite `base` or `gravity`, and
    /// [`ModelError::LinkParameter`] for the first link parameter out of range: length, mass
    /// or inertia not positive and finite, `com` outside `[0, length]`, radius negative or
    /// not finite.
    pub fn new(base: Vec2, links: &[Link], gravity: Vec2) -> Result<Self, ModelError> {
        let n = links.len();
        if !(MIN_JOINTS..=MAX_JOINTS).contains(&n) {
            return Err(ModelError::LinkCount(n));
        }
        if !(base.x.is_finite() && base.y.is_finite()) {
            return Err(ModelError::NotFinite("base"));
        }
        if !(gravity.x.is_finite() && gravity.y.is_finite()) {
            return Err(ModelError::NotFinite("gravity"));
        }
        for (i, link) in links.iter().enumerate() {
            check_link(i + 1, link)?;
        }
        let zero = Link {
            length: 0.0,
            mass: 0.0,
            com: 0.0,
            inertia: 0.0,
            radius: 0.0,
        };
        let mut stored = [zero; MAX_JOINTS];
        stored[..n].copy_from_slice(links);
        let mut length = [0.0; MAX_JOINTS];
        let mut mu = [0.0; MAX_JOINTS];
        let mut mass_beyond = [0.0; MAX_JOINTS];
        let mut beyond = 0.0;
        for a in (0..n).rev() {
            mass_beyond[a] = beyond;
            beyond += links[a].mass;
        }
        for a in 0..n {
            let l = &links[a];
            length[a] = l.length;
            mu[a] = l.mass * l.com + l.length * mass_beyond[a];
        }
        let mut h = [[0.0; MAX_JOINTS]; MAX_JOINTS];
        for a in 0..n {
            let l = &links[a];
            h[a][a] = l.inertia + l.mass * l.com * l.com + l.length * l.length * mass_beyond[a];
            for b in a + 1..n {
                h[a][b] = l.length * mu[b];
                h[b][a] = h[a][b];
            }
        }
        Ok(Self {
            n,
            base,
            gravity,
            links: stored,
            length,
            mu,
            h,
            limits: JointLimits::none(),
            self_collision: false,
        })
    }

    /// The arm with these joint position limits (relative angles).
    #[must_use]
    pub fn with_limits(mut self, limits: JointLimits) -> Self {
        self.limits = limits;
        self
    }

    /// The arm whose links collide with each other (`true`: they move in one plane, the
    /// scenario's default) or pass each other (`false`: links in parallel planes, as on a
    /// SCARA arm or the paper's arm, whose start posture folds link 2 over link 1).
    /// [`Arm::new`] builds an arm without self-collision.
    #[must_use]
    pub fn with_self_collision(mut self, on: bool) -> Self {
        self.self_collision = on;
        self
    }

    /// The joint position limits.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// Whether the links of this arm collide with each other.
    pub fn self_collision(&self) -> bool {
        self.self_collision
    }

    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Base position (the first joint) in the world frame \[m\].
    pub fn base(&self) -> Vec2 {
        self.base
    }

    /// Gravity acceleration [m/s²].
    pub fn gravity(&self) -> Vec2 {
        self.gravity
    }

    /// The links, proximal first.
    pub fn links(&self) -> &[Link] {
        &self.links[..self.n]
    }

    /// Sum of the link lengths: the largest distance from the base the end effector can reach \[m\].
    pub fn reach(&self) -> f64 {
        self.length[..self.n].iter().sum()
    }

    /// Smallest distance from the base the end effector can reach \[m\]: positive only when
    /// one link is longer than all the others together.
    pub fn inner_reach(&self) -> f64 {
        let total = self.reach();
        let longest = self.length[..self.n].iter().fold(0.0_f64, |m, &l| m.max(l));
        (2.0 * longest - total).max(0.0)
    }
}

fn check_link(link: usize, l: &Link) -> Result<(), ModelError> {
    let bad = |field, value, reason| ModelError::LinkParameter {
        link,
        field,
        value,
        reason,
    };
    for (field, value) in [
        ("length", l.length),
        ("mass", l.mass),
        ("inertia", l.inertia),
    ] {
        if !value.is_finite() || value <= 0.0 {
            return Err(bad(field, value, "must be positive and finite"));
        }
    }
    if !l.com.is_finite() || l.com < 0.0 || l.com > l.length {
        return Err(bad("com", l.com, "must lie in [0, length]"));
    }
    if !l.radius.is_finite() || l.radius < 0.0 {
        return Err(bad("radius", l.radius, "must be non-negative and finite"));
    }
    Ok(())
}
