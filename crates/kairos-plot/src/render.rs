//! One figure, drawn the same way on either backend: the file formats, the drawing trait
//! every figure implements, and the function that writes a figure to its file.

use super::error::{DrawError, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The file format of a figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Format {
    /// A bitmap (`.png`), the default.
    #[default]
    Png,
    /// Vector graphics (`.svg`): text stays text, and the figure scales without loss.
    Svg,
}

impl Format {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Png => "png",
            Self::Svg => "svg",
        }
    }
}

/// A plotters backend whose errors can be kept (PNG and SVG both qualify).
pub(crate) trait Backend: DrawingBackend<ErrorType: 'static> {}
impl<DB: DrawingBackend<ErrorType: 'static>> Backend for DB {}

/// The canvas a figure draws on.
pub(crate) type Area<DB> = DrawingArea<DB, Shift>;

/// A figure drawn the same way on any backend.
pub(crate) trait Figure {
    fn draw<DB: Backend>(&self, root: &Area<DB>) -> Result<(), DrawError>;
}

/// Draws `fig` on a white canvas of `size` pixels into `out/stem.<ext>`; returns the path.
pub(crate) fn render(
    out: &Path,
    stem: &str,
    size: (u32, u32),
    format: Format,
    fig: &impl Figure,
) -> Result<PathBuf, PlotError> {
    let path = out.join(format!("{stem}.{}", format.extension()));
    let drawn = match format {
        Format::Png => paint(&BitMapBackend::new(&path, size).into_drawing_area(), fig),
        Format::Svg => paint(&SVGBackend::new(&path, size).into_drawing_area(), fig),
    };
    drawn.map_err(|source| PlotError::Draw {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

fn paint<DB: Backend>(root: &Area<DB>, fig: &impl Figure) -> Result<(), DrawError> {
    root.fill(&WHITE)?;
    fig.draw(root)?;
    root.present()?;
    Ok(())
}
