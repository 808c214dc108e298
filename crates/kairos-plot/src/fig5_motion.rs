//! Fig. 5: one arm's end-effector position and velocity, and `Σ q̇ᵢ²`, over time.

use super::error::DrawError;
use super::style::{FAMILY, PALETTE, TITLE};
use super::time_panel::{Curve, arm_panel, time_panel};
use super::view::ArmView;
use super::{Area, Backend, Figure};
use plotters::style::BLACK;

/// Fig. 5 of one arm.
pub(super) struct Fig5<'a>(pub(super) &'a ArmView<'a>);

impl Figure for Fig5<'_> {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError> {
        fig5(root, self.0)
    }
}

/// Fig. 5: end-effector position and velocity, and the joint-speed measure, over time.
fn fig5<DB: Backend>(root: &Area<DB>, view: &ArmView<'_>) -> Result<(), DrawError> {
    let root = root.titled(
        &format!("Arm “{}”: end-effector and joint motion", view.name()),
        (FAMILY, TITLE),
    )?;
    let panels = root.split_evenly((3, 1));
    let (Some(a), Some(b), Some(c)) = (panels.first(), panels.get(1), panels.get(2)) else {
        return Err(DrawError::Split);
    };
    let dof = view.trace.dof.min(kairos_model::MAX_JOINTS);

    let position = vec![
        Curve::new("x", PALETTE[0], view.series(|s| s.x.x)),
        Curve::new("y", PALETTE[1], view.series(|s| s.x.y)),
    ];
    time_panel(
        a,
        arm_panel(view, "(a) end-effector position", "position [m]", position),
    )?;
    let velocity = vec![
        Curve::new("vx", PALETTE[0], view.series(|s| s.v.x)),
        Curve::new("vy", PALETTE[1], view.series(|s| s.v.y)),
        Curve::new("|v|", BLACK, view.series(|s| s.v.x.hypot(s.v.y))),
    ];
    time_panel(
        b,
        arm_panel(
            view,
            "(b) end-effector velocity",
            "velocity [m/s]",
            velocity,
        ),
    )?;
    let joint_speed = vec![Curve::new(
        "Σ (dqᵢ/dt)²",
        PALETTE[2],
        view.series(|s| s.state.qd.iter().take(dof).map(|v| v * v).sum()),
    )];
    time_panel(
        c,
        arm_panel(
            view,
            "(c) sum of squared joint velocities",
            "Σ (dqᵢ/dt)²  [rad²/s²]",
            joint_speed,
        ),
    )
}
