//! Why figures could not be written: [`PlotError`] for the whole call, [`DrawError`] for
//! drawing one figure.

use plotters::drawing::DrawingAreaErrorKind;
use std::path::PathBuf;

/// Why one figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum DrawError {
    /// The backend (PNG or SVG) failed: drawing, laying out the chart, encoding or writing
    /// the file. The source is plotters' error of that backend.
    #[error(transparent)]
    Backend(Box<dyn std::error::Error + Send + Sync>),
    /// The canvas could not be split into the figure's panels.
    #[error("cannot split the figure")]
    Split,
}

impl<E: std::error::Error + Send + Sync + 'static> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Self::Backend(Box::new(e))
    }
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
    /// A figure's file could not be written.
    #[error(transparent)]
    Write(kairos_files::Failure),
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
