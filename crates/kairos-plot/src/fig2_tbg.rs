//! Fig. 2: the time-base generator `ξ(t)` and `ξ̇(t)` for `t_f = 1, 3, 5 s`.

use super::error::DrawError;
use super::style::{FAMILY, PALETTE, seconds};
use super::time_panel::{Curve, TimePanel, time_panel};
use super::{Area, Backend, Figure};
use kairos_control::{Controller, Tbg};
use kairos_scenario::Scenario;

/// β of the generator when no arm uses the TBG controller.
const DEFAULT_BETA: f64 = 0.5;
/// Motion durations shown \[s\].
const T_F: [f64; 3] = [1.0, 3.0, 5.0];
/// Time span of the figure \[s\].
const SPAN: f64 = 6.0;
/// Samples per curve.
const POINTS: usize = 1201;
/// Font size of the title \[px\]: the figure is wider than the per-arm ones.
const TITLE: i32 = 26;

/// The β to draw: the first TBG arm's, when it lies in `(0, 1)`, else [`DEFAULT_BETA`].
pub(super) fn beta(scenario: &Scenario) -> f64 {
    scenario
        .arms
        .iter()
        .find_map(|a| match &a.controller {
            Controller::Tbg(c) => Some(c.beta),
            Controller::Apf(_) => None,
        })
        .filter(|b| *b > 0.0 && *b < 1.0)
        .unwrap_or(DEFAULT_BETA)
}

/// Fig. 2 for a generator of this β.
pub(super) struct Fig2(pub(super) f64);

impl Figure for Fig2 {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError> {
        fig2(root, self.0)
    }
}

/// Fig. 2: the time-base generator for three durations.
fn fig2<DB: Backend>(root: &Area<DB>, beta: f64) -> Result<(), DrawError> {
    let root = root.titled(
        &format!("Time-base generator ξ(t), β = {beta}"),
        (FAMILY, TITLE),
    )?;
    let panels = root.split_evenly((2, 1));
    let (Some(top), Some(bottom)) = (panels.first(), panels.get(1)) else {
        return Err(DrawError::Split);
    };

    let mut xi = Vec::new();
    let mut xi_dot = Vec::new();
    let mut marks = Vec::new();
    for (k, t_f) in T_F.iter().enumerate() {
        let Ok(tbg) = Tbg::new(beta, *t_f) else {
            continue;
        };
        let colour = PALETTE[k % PALETTE.len()];
        let ts = (0..POINTS).map(|i| SPAN * i as f64 / (POINTS - 1) as f64);
        let points: Vec<_> = ts.map(|t| (t, tbg.eval(t))).collect();
        let label = format!("t_f = {}", seconds(*t_f));
        xi.push(Curve::new(
            label.clone(),
            colour,
            points.iter().map(|(t, p)| (*t, p.xi)).collect(),
        ));
        xi_dot.push(Curve::new(
            label,
            colour,
            points.iter().map(|(t, p)| (*t, p.xi_dot)).collect(),
        ));
        marks.push((*t_f, colour, String::new()));
    }
    // The marks at t_f share their curve's colour and stay out of the legend.
    time_panel(
        top,
        TimePanel {
            caption: "ξ(t): 1 at t = 0, 0 from t_f on",
            x_desc: "t [s]",
            y_desc: "ξ [-]",
            x_range: Some((0.0, SPAN)),
            y_range: Some((-0.05, 1.05)),
            curves: xi,
            marks: marks.clone(),
            note: None,
        },
    )?;
    time_panel(
        bottom,
        TimePanel {
            caption: "dξ/dt = −γ (ξ (1 − ξ))^β",
            x_desc: "t [s]",
            y_desc: "dξ/dt [1/s]",
            x_range: Some((0.0, SPAN)),
            y_range: None,
            curves: xi_dot,
            marks,
            note: None,
        },
    )
}
