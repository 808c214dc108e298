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
    let draw_error = |source| PlotError::Draw {
        path: path.clone(),
        source,
    };
    // Drawn in memory, then written whole (`.partial`, renamed): a figure under its final
    // name is never half a file.
    let bytes = match format {
        Format::Png => {
            let mut rgb = vec![0_u8; size.0 as usize * size.1 as usize * 3];
            paint(
                &BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
                fig,
            )
            .map_err(draw_error)?;
            let mut png = Vec::new();
            image::ImageEncoder::write_image(
                image::codecs::png::PngEncoder::new(&mut png),
                &rgb,
                size.0,
                size.1,
                image::ColorType::Rgb8,
            )
            .map_err(|e| draw_error(DrawError::Backend(Box::new(e))))?;
            png
        }
        Format::Svg => {
            let mut svg = String::new();
            paint(
                &SVGBackend::with_string(&mut svg, size).into_drawing_area(),
                fig,
            )
            .map_err(draw_error)?;
            svg.into_bytes()
        }
    };
    kairos_files::write_atomic(&path, &bytes).map_err(PlotError::Write)?;
    Ok(path)
}

fn paint<DB: Backend>(root: &Area<DB>, fig: &impl Figure) -> Result<(), DrawError> {
    root.fill(&WHITE)?;
    fig.draw(root)?;
    root.present()?;
    Ok(())
}
