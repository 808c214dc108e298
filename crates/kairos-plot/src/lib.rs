//! The paper's figures for one recorded run, as PNG files; and a sweep's figures, PNG
//! and SVG ([`sweep_figures`]: each metric against each axis, a histogram per metric).
//!
//! [`figures`] writes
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
//! Text is rendered with the DejaVu Sans font embedded in the binary (registered with
//! plotters as family `"sans-serif"`), so no system font is needed. Non-finite values are
//! left out of the plots (lines break there); empty or constant series get a non-empty
//! axis range; an arm without samples gets empty axes with a "no samples" note.
#![warn(missing_docs)]

mod axes;
mod cell;
mod error;
mod fig2_tbg;
mod fig3_arm;
mod fig4_subtask;
mod fig5_motion;
mod fig_retime;
mod legend;
mod style;
mod sweep;
mod time_panel;
mod view;

// The one place that names the run pipeline: the figure files reach the trace through
// `super::`.
use kairos_sim::trace::{ArmTrace, Sample, Trace};

pub use cell::CELL_SNAPSHOTS;
pub use error::{BackendError, DrawError, PlotError, SvgError};
pub use fig_retime::FIG_RETIME_SIZE;
pub use fig3_arm::POSTURE_INTERVAL;
pub use style::{FIG_CELL_SIZE, FIG2_SIZE, FIG3_SIZE, FIG4_SIZE, FIG5_SIZE};
pub use sweep::{SWEEP_FIG_SIZE, SweepAxis, SweepMetric, sweep_figures};

use kairos_scenario::{ArmSpec, Scenario};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Writes the paper's figures for one run into `out` (created if missing); returns the
/// files written: `fig_cell.png` (only for a scenario with more than one arm or with
/// obstacles), `fig2_tbg.png`, then `fig3_`, `fig4_` and `fig5_<arm>.png` for each arm of
/// the trace in order.
///
/// Arms of the trace are matched to the scenario's by name, or by position when no name
/// matches. Characters of an arm name other than ASCII letters, digits, `-` and `_` are
/// replaced by `_` in file names.
pub fn figures(scenario: &Scenario, trace: &Trace, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    style::register_font()?;
    std::fs::create_dir_all(out).map_err(|source| PlotError::Io {
        path: out.to_path_buf(),
        source,
    })?;

    let beta = fig2_tbg::beta(scenario);
    let specs = trace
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
        .collect::<Result<Vec<&ArmSpec>, PlotError>>()?;

    let mut written = Vec::new();
    if scenario.arms.len() > 1 || !scenario.obstacles.is_empty() {
        let cell = cell::CellView::new(scenario, trace, &specs);
        let path = out.join("fig_cell.png");
        render(&path, FIG_CELL_SIZE, |root| cell::fig_cell(root, &cell))?;
        written.push(path);
    }

    let path = out.join("fig2_tbg.png");
    render(&path, FIG2_SIZE, |root| fig2_tbg::fig2(root, beta))?;
    written.push(path);

    for (arm, spec) in trace.arms.iter().zip(specs) {
        let view = view::ArmView::new(spec, arm, trace.dt);
        let stem = file_stem(&arm.name);

        let path = out.join(format!("fig3_{stem}.png"));
        render(&path, FIG3_SIZE, |root| fig3_arm::fig3(root, &view))?;
        written.push(path);

        let path = out.join(format!("fig4_{stem}.png"));
        render(&path, FIG4_SIZE, |root| fig4_subtask::fig4(root, &view))?;
        written.push(path);

        let path = out.join(format!("fig5_{stem}.png"));
        render(&path, FIG5_SIZE, |root| fig5_motion::fig5(root, &view))?;
        written.push(path);
    }
    Ok(written)
}

/// Writes `fig_retime.png` into `out`: every arm's end-effector speed over a disturbed
/// run with online re-timing (`on`) and without (`off`), dashed marks at the arrivals each
/// ran to (per arm, per task). Returns the file.
pub fn retime_figure(
    scenario: &Scenario,
    on: (&Trace, &[Vec<f64>]),
    off: (&Trace, &[Vec<f64>]),
    out: &Path,
) -> Result<PathBuf, PlotError> {
    style::register_font()?;
    std::fs::create_dir_all(out).map_err(|source| PlotError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let path = out.join("fig_retime.png");
    let title = format!(
        "“{}”: end-effector speeds with and without re-timing",
        scenario.name
    );
    render(&path, FIG_RETIME_SIZE, |root| {
        fig_retime::fig_retime(root, &title, on, off)
    })?;
    Ok(path)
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

/// The canvas a figure draws on.
type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Draws one figure on a white canvas and writes it to `path`.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<(), DrawError>,
) -> Result<(), PlotError> {
    let fail = |source: DrawError| PlotError::Draw {
        path: path.to_path_buf(),
        source,
    };
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.into()))?;
    draw(&root).map_err(fail)?;
    root.present().map_err(|e| fail(e.into()))?;
    Ok(())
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
