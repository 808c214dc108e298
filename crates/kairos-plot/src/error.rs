//! Why figures could not be written: [`PlotError`] for the whole call, [`DrawError`] for
//! drawing one figure.

use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::{BitMapBackend, DrawingBackend, SVGBackend};
use std::path::PathBuf;

/// An error of the bitmap backend, as plotters reports it.
pub type BackendError = DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;

/// An error of the SVG backend (a sweep's figures), as plotters reports it.
pub type SvgError = DrawingAreaErrorKind<<SVGBackend<'static> as DrawingBackend>::ErrorType>;

/// Why one figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum DrawError {
    /// The bitmap backend failed: drawing, laying out the chart, encoding or writing the
    /// file.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// The SVG backend failed: drawing, laying out the chart or writing the file.
    #[error(transparent)]
    Svg(SvgError),
    /// The canvas could not be split into the figure's panels.
    #[error("cannot split the figure")]
    Split,
}

/// Why figures could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output directory could not be created.
    #[error("{}: {source}", path.display())]
    Io {
        /// The directory.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The embedded font could not be loaded.
    #[error("the embedded font could not be loaded")]
    Font,
    /// Drawing or encoding one figure failed (this includes failing to write the file).
    #[error("{}: {source}", path.display())]
    Draw {
        /// The figure's file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: DrawError,
    },
    /// An arm of the trace has no counterpart in the scenario.
    #[error("arm `{name}` of the trace is not in scenario `{scenario}`")]
    UnknownArm {
        /// The arm's name in the trace.
        name: String,
        /// The scenario's name.
        scenario: String,
    },
}
