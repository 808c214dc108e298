//! The re-timing figure: every arm's end-effector speed over time in a disturbed run, with
//! online re-timing (top) and without (bottom); dashed marks at each task's arrival.

use super::error::DrawError;
use super::style::{FAMILY, PALETTE, TITLE};
use super::time_panel::{Curve, TimePanel, time_panel};
use super::{Area, Backend, Figure, Trace};

/// Size of `fig_retime.png` \[px\].
pub const FIG_RETIME_SIZE: (u32, u32) = (1200, 800);

fn panel<'a>(caption: &'a str, trace: &Trace, arrivals: &[Vec<f64>], t_end: f64) -> TimePanel<'a> {
    let curves = trace
        .arms
        .iter()
        .enumerate()
        .map(|(i, a)| {
            Curve::new(
                format!("{} |v|", a.name),
                PALETTE[i % PALETTE.len()],
                a.samples.iter().map(|s| (s.t, s.v.norm())).collect(),
            )
        })
        .collect();
    let marks = arrivals
        .iter()
        .enumerate()
        .flat_map(|(i, ts)| {
            ts.iter()
                .map(move |&t| (t, PALETTE[i % PALETTE.len()], String::new()))
        })
        .collect();
    TimePanel {
        caption,
        x_desc: "t [s]",
        y_desc: "end-effector speed [m/s]",
        x_range: Some((0.0, t_end)),
        y_range: None,
        curves,
        marks,
        note: None,
    }
}

/// The figure: `on` / `off` are the traces with and without re-timing, each with per arm
/// the arrivals it ran to.
pub(super) struct FigRetime<'a> {
    pub title: String,
    pub on: (&'a Trace, &'a [Vec<f64>]),
    pub off: (&'a Trace, &'a [Vec<f64>]),
}

impl Figure for FigRetime<'_> {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError> {
        fig_retime(root, &self.title, self.on, self.off)
    }
}

fn fig_retime<DB: Backend>(
    root: &Area<DB>,
    title: &str,
    on: (&Trace, &[Vec<f64>]),
    off: (&Trace, &[Vec<f64>]),
) -> Result<(), DrawError> {
    let root = root.titled(title, (FAMILY, TITLE))?;
    let panels = root.split_evenly((2, 1));
    let (Some(a), Some(b)) = (panels.first(), panels.get(1)) else {
        return Err(DrawError::Split);
    };
    let end = |t: &Trace| {
        t.arms
            .first()
            .and_then(|a| a.samples.last())
            .map_or(1.0, |s| s.t)
    };
    let t_end = end(on.0).max(end(off.0));
    time_panel(
        a,
        panel("(a) with online re-timing (--retime on)", on.0, on.1, t_end),
    )?;
    time_panel(b, panel("(b) without (--retime off)", off.0, off.1, t_end))
}
