//! Fig. 5: one arm's end-effector position and velocity, and `Σ q̇ᵢ²`, over time.

use super::Area;
use super::error::DrawError;
use super::style::{FAMILY, PALETTE, TITLE};
use super::time_panel::{Curve, TimePanel, arrival_marks, no_samples, time_panel};
use super::view::ArmView;
use plotters::style::BLACK;

/// Fig. 5: end-effector position and velocity, and the joint-speed measure, over time.
pub(super) fn fig5(root: &Area<'_>, view: &ArmView<'_>) -> Result<(), DrawError> {
    let root = root.titled(
        &format!("Arm “{}”: end-effector and joint motion", view.name()),
        (FAMILY, TITLE),
    )?;
    let panels = root.split_evenly((3, 1));
    let (Some(a), Some(b), Some(c)) = (panels.first(), panels.get(1), panels.get(2)) else {
        return Err(DrawError::Split);
    };
    let t_range = Some(view.time_range());
    let dof = view.trace.dof.min(kairos_model::MAX_JOINTS);

    time_panel(
        a,
        TimePanel {
            caption: "(a) end-effector position",
            x_desc: "t [s]",
            y_desc: "position [m]",
            x_range: t_range,
            y_range: None,
            curves: vec![
                Curve::new("x", PALETTE[0], view.series(|s| s.x.x)),
                Curve::new("y", PALETTE[1], view.series(|s| s.x.y)),
            ],
            marks: arrival_marks(view),
            note: no_samples(view),
        },
    )?;
    time_panel(
        b,
        TimePanel {
            caption: "(b) end-effector velocity",
            x_desc: "t [s]",
            y_desc: "velocity [m/s]",
            x_range: t_range,
            y_range: None,
            curves: vec![
                Curve::new("vx", PALETTE[0], view.series(|s| s.v.x)),
                Curve::new("vy", PALETTE[1], view.series(|s| s.v.y)),
                Curve::new("|v|", BLACK, view.series(|s| s.v.x.hypot(s.v.y))),
            ],
            marks: arrival_marks(view),
            note: no_samples(view),
        },
    )?;
    time_panel(
        c,
        TimePanel {
            caption: "(c) sum of squared joint velocities",
            x_desc: "t [s]",
            y_desc: "Σ (dqᵢ/dt)²  [rad²/s²]",
            x_range: t_range,
            y_range: None,
            curves: vec![Curve::new(
                "Σ (dqᵢ/dt)²",
                PALETTE[2],
                view.series(|s| s.state.qd.iter().take(dof).map(|v| v * v).sum()),
            )],
            marks: arrival_marks(view),
            note: no_samples(view),
        },
    )
}
