//! Fig. 4: one arm's subtask objective `Q(q)` over time, with its task arrivals.

use super::error::DrawError;
use super::style::{FAMILY, PALETTE, TITLE};
use super::time_panel::{Curve, arm_panel, time_panel};
use super::view::ArmView;
use super::{Area, Backend, Figure};
use kairos_control::Subtask;

/// Fig. 4 of one arm.
pub(super) struct Fig4<'a>(pub(super) &'a ArmView<'a>);

impl Figure for Fig4<'_> {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError> {
        fig4(root, self.0)
    }
}

/// Fig. 4: the subtask objective over time.
fn fig4<DB: Backend>(root: &Area<DB>, view: &ArmView<'_>) -> Result<(), DrawError> {
    let (name, label) = subtask_words(&view.spec.subtask);
    let root = root.titled(
        &format!("Arm “{}”: subtask objective ({name})", view.name()),
        (FAMILY, TITLE),
    )?;
    let q = Curve::new("Q(q)", PALETTE[0], view.series(|s| s.command.subtask));
    time_panel(&root, arm_panel(view, "", label, vec![q]))
}

/// The title's words for the subtask and its direction, and the value axis: the
/// objective's formula and unit.
fn subtask_words(subtask: &Subtask) -> (&'static str, &'static str) {
    match subtask {
        Subtask::None => ("none", "Q = 0 (no subtask)"),
        Subtask::JointTarget { .. } => {
            ("joint target, minimised", "Q = ½ Σ wᵢ (qᵢ* − qᵢ)²  [rad²]")
        }
        Subtask::Manipulability => ("manipulability, maximised", "Q = √det(J J^T)  [m²]"),
        Subtask::JointLimits(_) => ("joint limits, minimised", "Q (joint-limit objective)"),
        Subtask::Clearance(_) => ("obstacle clearance, minimised", "Q (obstacle potential)"),
    }
}
