//! The paper's figures for one recorded run and the schedule's Gantt chart, as PNG or SVG
//! files ([`Format`]); and a sweep's figures, PNG and SVG ([`sweep_figures`]: each metric
//! against each axis, a histogram per metric).
//!
//! [`figures`] writes (`.png` or `.svg`)
//!
//! - `fig_cell.png`, when the scenario has more than one arm or any obstacle: the whole
//!   cell at equal scale, with the obstacles, every arm at [`CELL_SNAPSHOTS`] instants
//!   spread over the run, the end-effector paths and the goals;
//! - `fig2_tbg.png`: the time-base generator `ξ(t)` and `ξ̇(t)` for `t_f = 1, 3, 5 s`;
//! - per arm, `fig3_<arm>.png`: the arm drawn every 0.5 s of simulated time, its
//!   end-effector path and goals, at equal scale on both axes;
//! - per arm, `fig4_<arm>.png`: the subtask objective `Q(q)` over time;
//! - per arm, `fig5_<arm>.png`: end-effector position, velocity and `Σ q̇ᵢ²` over time.
//!
//! [`gantt`] writes `gantt.png` (or `.svg`) from a [`Gantt`]: the schedule, one row per
//! arm, over the smallest clearance against the margin.
//!
//! Text is rendered with the DejaVu Sans font embedded in the binary (registered with
//! plotters as family `"sans-serif"`), so no system font is needed. Non-finite values are
//! left out of the plots (lines break there); empty or constant series get a non-empty
//! axis range; an arm without samples gets empty axes with a "no samples" note.
#![warn(missing_docs)]
#![warn(clippy::missing_errors_doc)]

mod axes;
mod cell;
mod error;
mod fig2_tbg;
mod fig3_arm;
mod fig4_subtask;
mod fig5_motion;
mod fig_retime;
mod gantt;
mod legend;
mod render;
mod style;
mod sweep;
mod time_panel;
mod view;

// The one place that names the run pipeline: the figure files reach the trace through
// `super::` (`crate::` from `gantt/`).
use kairos_sim::trace::{ArmTrace, Sample, Trace};

pub use cell::CELL_SNAPSHOTS;
pub use error::{DrawError, PlotError};
pub use fig_retime::FIG_RETIME_SIZE;
pub use fig3_arm::POSTURE_INTERVAL;
pub use gantt::{
    ClearanceCurve, Gantt, GanttAfter, GanttRow, GanttSync, GanttTask, gantt, gantt_of_run,
    gantt_of_schedule, gantt_size, smallest_clearance, smallest_self_clearance,
};
pub use render::Format;
pub use style::{FIG_CELL_SIZE, FIG2_SIZE, FIG3_SIZE, FIG4_SIZE, FIG5_SIZE};
pub use sweep::{SWEEP_FIG_SIZE, sweep_figures};

use kairos_scenario::{ArmSpec, Scenario};
use render::{Area, Backend, Figure, render};
use std::path::{Path, PathBuf};

/// Writes the paper's figures for one run into `out` (created if missing) in `format`;
/// returns the files written: `fig_cell` (only for a scenario with more than one arm or
/// with obstacles), `fig2_tbg`, then `fig3_`, `fig4_` and `fig5_<arm>` for each arm of the
/// trace in order.
///
/// Arms of the trace are matched to the scenario's by name, or by position when no name
/// matches. Characters of an arm name other than ASCII letters, digits, `-` and `_` are
/// replaced by `_` in file names.
///
/// # Errors
///
/// The first failure, in the order [`figures_each`] meets them: [`PlotError::Font`] when
/// the embedded font cannot be registered, [`PlotError::Io`] when `out` cannot be created,
/// [`PlotError::UnknownArm`] when an arm of the trace matches none of the scenario's, then
/// [`PlotError::Draw`] or [`PlotError::Write`] for a figure that cannot be drawn or written.
pub fn figures(
    scenario: &Scenario,
    trace: &Trace,
    out: &Path,
    format: Format,
) -> Result<Vec<PathBuf>, PlotError> {
    let (written, errors) = figures_each(scenario, trace, out, format);
    match errors.into_iter().next() {
        Some(e) => Err(e),
        None => Ok(written),
    }
}

/// [`figures`], every figure attempted whatever failed before it: the files written and
/// each failure.
pub fn figures_each(
    scenario: &Scenario,
    trace: &Trace,
    out: &Path,
    format: Format,
) -> (Vec<PathBuf>, Vec<PlotError>) {
    let setup = || -> Result<Vec<&ArmSpec>, PlotError> {
        style::register_font()?;
        std::fs::create_dir_all(out).map_err(|source| PlotError::Io {
            path: out.to_path_buf(),
            source,
        })?;
        trace
            .arms
            .iter()
            .enumerate()
            .map(|(i, arm)| {
                scenario
                    .arms
                    .iter()
                    .find(|s| s.name == arm.name)
                    .or_else(|| scenario.arms.get(i))
                    .ok_or_else(|| PlotError::UnknownArm {
                        name: arm.name.clone(),
                        scenario: scenario.name.clone(),
                    })
            })
            .collect()
    };
    let specs = match setup() {
        Ok(s) => s,
        Err(e) => return (Vec::new(), vec![e]),
    };
    let beta = fig2_tbg::beta(scenario);
    let (mut written, mut errors) = (Vec::new(), Vec::new());
    let mut keep = |r: Result<PathBuf, PlotError>| match r {
        Ok(p) => written.push(p),
        Err(e) => errors.push(e),
    };
    if scenario.arms.len() > 1 || !scenario.obstacles.is_empty() {
        let cell = cell::CellView::new(scenario, trace, &specs);
        keep(render(out, "fig_cell", FIG_CELL_SIZE, format, &cell));
    }
    keep(render(
        out,
        "fig2_tbg",
        FIG2_SIZE,
        format,
        &fig2_tbg::Fig2(beta),
    ));
    let stems = arm_stems(trace.arms.iter().map(|a| a.name.as_str()));
    for ((arm, spec), stem) in trace.arms.iter().zip(specs).zip(stems) {
        let view = view::ArmView::new(spec, arm, trace.dt);
        keep(render(
            out,
            &format!("fig3_{stem}"),
            FIG3_SIZE,
            format,
            &fig3_arm::Fig3(&view),
        ));
        keep(render(
            out,
            &format!("fig4_{stem}"),
            FIG4_SIZE,
            format,
            &fig4_subtask::Fig4(&view),
        ));
        keep(render(
            out,
            &format!("fig5_{stem}"),
            FIG5_SIZE,
            format,
            &fig5_motion::Fig5(&view),
        ));
    }
    (written, errors)
}

/// Writes `fig_retime.<format>` into `out`: every arm's end-effector speed over a disturbed
/// run with online re-timing (`on`) and without (`off`), dashed marks at the arrivals each
/// ran to (per arm, per task). Returns the file.
///
/// # Errors
///
/// [`PlotError::Font`] when the embedded font cannot be registered, [`PlotError::Io`] when
/// `out` cannot be created, [`PlotError::Draw`] or [`PlotError::Write`] when the figure
/// cannot be drawn or written.
pub fn retime_figure(
    scenario: &Scenario,
    on: (&Trace, &[Vec<f64>]),
    off: (&Trace, &[Vec<f64>]),
    out: &Path,
    format: Format,
) -> Result<PathBuf, PlotError> {
    style::register_font()?;
    std::fs::create_dir_all(out).map_err(|source| PlotError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let title = format!(
        "“{}”: end-effector speeds with and without re-timing",
        scenario.name
    );
    let fig = fig_retime::FigRetime { title, on, off };
    render(out, "fig_retime", FIG_RETIME_SIZE, format, &fig)
}

/// The files a run's figures take in their directory, in the order they are written: the
/// cell figure (several arms or obstacles), Fig. 2, each arm's Fig. 3–5, the Gantt chart,
/// and the re-timing figure when `retime` (a disturbed run). Planned before the run, so
/// no other output can take their place.
pub fn run_figure_files(scenario: &Scenario, format: Format, retime: bool) -> Vec<String> {
    let ext = format.extension();
    let mut stems = Vec::new();
    if scenario.arms.len() > 1 || !scenario.obstacles.is_empty() {
        stems.push("fig_cell".to_owned());
    }
    stems.push("fig2_tbg".to_owned());
    for stem in arm_stems(scenario.arms.iter().map(|a| a.name.as_str())) {
        for k in 3..=5 {
            stems.push(format!("fig{k}_{stem}"));
        }
    }
    stems.push("gantt".to_owned());
    if retime {
        stems.push("fig_retime".to_owned());
    }
    stems.into_iter().map(|s| format!("{s}.{ext}")).collect()
}

/// Each arm's file stem, unique: an arm whose name maps to an earlier arm's stem ("a b"
/// and "a_b", or two names of non-ASCII letters) gets its index appended, so no figure
/// replaces another's.
fn arm_stems<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut stems: Vec<String> = Vec::new();
    for (i, n) in names.enumerate() {
        let stem = file_stem(n);
        if stems.contains(&stem) {
            stems.push(format!("{stem}-{i}"));
        } else {
            stems.push(stem);
        }
    }
    stems
}

/// A file-name-safe form of an arm name.
fn file_stem(name: &str) -> String {
    let stem = kairos_scenario::file_safe(name);
    if stem.is_empty() {
        "arm".to_string()
    } else {
        stem
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_are_file_safe() {
        assert_eq!(file_stem("left arm/2"), "left_arm_2");
        assert_eq!(file_stem(""), "arm");
    }
}
