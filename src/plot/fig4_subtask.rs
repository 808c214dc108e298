//! Fig. 4: one arm's subtask objective `Q(q)` over time, with its task arrivals.

use super::Area;
use super::error::DrawError;
use super::style::{FAMILY, PALETTE, TITLE};
use super::time_panel::{Curve, TimePanel, arrival_marks, no_samples, time_panel};
use super::view::ArmView;
use kairos_control::Subtask;

/// Fig. 4: the subtask objective over time.
pub(super) fn fig4(root: &Area<'_>, view: &ArmView<'_>) -> Result<(), DrawError> {
    let root = root.titled(
        &format!(
            "Arm “{}”: subtask objective ({})",
            view.name(),
            subtask_name(&view.spec.subtask)
        ),
        (FAMILY, TITLE),
    )?;
    time_panel(
        &root,
        TimePanel {
            caption: "",
            x_desc: "t [s]",
            y_desc: subtask_label(&view.spec.subtask),
            x_range: Some(view.time_range()),
            y_range: None,
            curves: vec![Curve::new(
                "Q(q)",
                PALETTE[0],
                view.series(|s| s.command.subtask),
            )],
            marks: arrival_marks(view),
            note: no_samples(view),
        },
    )
}

/// The value axis: the objective's formula and unit.
fn subtask_label(subtask: &Subtask) -> &'static str {
    match subtask {
        Subtask::None => "Q = 0 (no subtask)",
        Subtask::JointTarget { .. } => "Q = ½ Σ wᵢ (qᵢ* − qᵢ)²  [rad²]",
        Subtask::Manipulability => "Q = √det(J J^T)  [m²]",
        Subtask::JointLimits(_) => "Q (joint-limit objective)",
        Subtask::Clearance(_) => "Q (obstacle potential)",
    }
}

/// The title's words for the subtask and its direction.
fn subtask_name(subtask: &Subtask) -> &'static str {
    match subtask {
        Subtask::None => "none",
        Subtask::JointTarget { .. } => "joint target, minimised",
        Subtask::Manipulability => "manipulability, maximised",
        Subtask::JointLimits(_) => "joint limits, minimised",
        Subtask::Clearance(_) => "obstacle clearance, minimised",
    }
}
