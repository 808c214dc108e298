//! Contacts as data: which bodies of a cell touched during a step, and how hard.

/// A body that can take part in a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ContactBody {
    /// Link `link` (from 0, proximal first) of arm `arm`.
    Link {
        /// Arm index.
        arm: usize,
        /// Link index, from 0.
        link: usize,
    },
    /// Obstacle `index` of the cell, in the order the plant was given them.
    Obstacle(usize),
}

/// Two bodies that touched during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The first body; `a < b` in [`ContactBody`]'s order, so a pair has one spelling.
    pub a: ContactBody,
    /// The second body.
    pub b: ContactBody,
    /// The largest penetration depth of the pair's contact points at the end of the step,
    /// `≥ 0` \[m\] (0 for bodies held just apart by the solver's speculative contacts). This
    /// is rapier's own figure, which may lag by up to its contact-recycling distance while a
    /// pair barely moves; the signed clearance of `kairos-geometry` is the measurement.
    pub penetration: f64,
    /// The normal impulse the contact transmitted over the whole step, summed over its
    /// points and the solver's substeps [N·s]; divided by `dt` it is the mean contact force.
    pub impulse: f64,
}
