//! The start posture's geometry: inside the joint limits, the links apart (for an arm with
//! self-collision), and away from a kinematic singularity.

use super::check::{Check, Result, num};
use crate::limits::MIN_RELATIVE_MANIPULABILITY;
use kairos_model::{Arm, JVec};

/// Links whose capsules overlap in every posture: adjacent ones when the shorter is no
/// longer than their radii together (its far end never leaves the other capsule), links two
/// apart when the link between them is no longer than theirs (its ends join them).
fn links_apart(c: &Check<'_>, f: &str, model: &Arm) -> Result<()> {
    let links = model.links();
    let why = "their capsules overlap in every posture; thinner or longer links, or self_collision = false if the links move in parallel planes";
    for i in 0..links.len().saturating_sub(1) {
        let (a, b) = (&links[i], &links[i + 1]);
        let reach = a.length.min(b.length);
        if reach <= a.radius + b.radius {
            return Err(c.err(
                &format!("{f}[{}]", i + 1),
                format!(
                    "links {} and {} are {} m and {} m long with radii {} m and {} m: the shorter is no longer than their radii together, so {why}",
                    i + 1,
                    i + 2,
                    num(a.length),
                    num(b.length),
                    num(a.radius),
                    num(b.radius)
                ),
            ));
        }
        if let Some(n) = links.get(i + 2)
            && b.length <= a.radius + n.radius
        {
            return Err(c.err(
                &format!("{f}[{}]", i + 1),
                format!(
                    "link {} is {} m long, no longer than the radii of links {} and {} together ({} m): {why}",
                    i + 2,
                    num(b.length),
                    i + 1,
                    i + 3,
                    num(a.radius + n.radius)
                ),
            ));
        }
    }
    Ok(())
}

/// The start posture `q0` (at field `f`) lies inside the joint limits; for an arm with
/// self-collision, its links do not overlap; and its manipulability is at least
/// [`MIN_RELATIVE_MANIPULABILITY`] times the reach squared.
pub(super) fn start_posture(c: &Check<'_>, f: &str, model: &Arm, q0: &JVec) -> Result<()> {
    if model.self_collision() {
        links_apart(c, &f.replace(".q0", ".links"), model)?;
    }
    if let Some(v) = model.limits().violation(q0, model.dof()) {
        let (lo, hi) = model.limits().get(v.joint);
        return Err(c.err(
            &format!("{f}[{}]", v.joint),
            format!(
                "joint {} starts at {} rad, outside its joint_limits [{}, {}]",
                v.joint + 1,
                num(v.value),
                num(lo),
                num(hi)
            ),
        ));
    }
    if let Some(s) = kairos_geometry::arm_self(&kairos_geometry::ArmShape::new(model, q0))
        && s.distance < 0.0
    {
        return Err(c.err(
            f,
            format!(
                "the start posture folds the arm through itself: links {} and {} overlap by {:.4} m; change q0, or set self_collision = false if the links move in parallel planes",
                s.link + 1,
                s.other + 1,
                -s.distance
            ),
        ));
    }
    let w0 = model.kinematics(q0).manipulability().value;
    let reach = model.reach();
    if w0 < MIN_RELATIVE_MANIPULABILITY * reach * reach {
        return Err(c.err(
            f,
            format!(
                "the initial posture is at a kinematic singularity (manipulability {w0:.3e} m^2): the end effector cannot move in every direction there; bend a joint"
            ),
        ));
    }
    Ok(())
}
