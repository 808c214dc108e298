//! The look every figure shares: canvas sizes, the embedded font and its sizes, the
//! colours, and the number formats of titles and labels.

use super::error::PlotError;
use plotters::style::RGBColor;
use std::sync::OnceLock;

/// Pixel size of `fig_cell.png`.
pub const FIG_CELL_SIZE: (u32, u32) = (1200, 700);
/// Pixel size of `fig2_tbg.png`.
pub const FIG2_SIZE: (u32, u32) = (1200, 800);
/// Pixel size of `fig3_<arm>.png`.
pub const FIG3_SIZE: (u32, u32) = (1000, 800);
/// Pixel size of `fig4_<arm>.png`.
pub const FIG4_SIZE: (u32, u32) = (900, 600);
/// Pixel size of `fig5_<arm>.png`.
pub const FIG5_SIZE: (u32, u32) = (1200, 900);

/// The font family every text uses; the embedded font is registered under this name.
pub(super) const FAMILY: &str = "sans-serif";
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Font size of a figure's title \[px\].
pub(super) const TITLE: i32 = 24;
/// Font size of a panel's caption \[px\].
pub(super) const CAPTION: i32 = 20;
/// Font size of tick labels and legend entries \[px\]; the legend's placement assumes it.
pub(super) const LABEL: i32 = 15;
/// Font size of axis descriptions \[px\].
pub(super) const AXIS_DESC: i32 = 17;
/// Font size of a note in the middle of a panel, such as "no samples" \[px\].
pub(super) const NOTE: i32 = 22;

/// Curve and arm colours, in order of use.
pub(super) const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
pub(super) const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
/// The bold grid lines, also the legend's border.
pub(super) const GRID_BOLD: RGBColor = RGBColor(205, 205, 205);
/// Secondary marks: task arrivals, notes, the cell legend's generic keys.
pub(super) const MARK: RGBColor = RGBColor(120, 120, 120);
pub(super) const GOAL: RGBColor = RGBColor(214, 39, 40);
pub(super) const OBSTACLE_FILL: RGBColor = RGBColor(208, 208, 208);
pub(super) const OBSTACLE_EDGE: RGBColor = RGBColor(140, 140, 140);
/// The end-effector path of `fig3_<arm>.png`.
pub(super) const PATH: RGBColor = RGBColor(255, 127, 14);
/// Posture colour at the start and at the end of the run.
const EARLY: (f64, f64, f64) = (175.0, 198.0, 232.0);
const LATE: (f64, f64, f64) = (8.0, 38.0, 110.0);

/// Registers the embedded font once per process.
pub(super) fn register_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, FONT).is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// Colour of a posture at fraction `f ∈ [0, 1]` of the run.
pub(super) fn time_colour(f: f64) -> RGBColor {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let mix = |a: f64, b: f64| (a + (b - a) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(
        mix(EARLY.0, LATE.0),
        mix(EARLY.1, LATE.1),
        mix(EARLY.2, LATE.2),
    )
}

/// An arm's colour at fraction `f ∈ [0, 1]` of the run: pale at the start, full at the end
/// (opaque, so later postures cover earlier ones cleanly).
pub(super) fn shade(colour: RGBColor, f: f64) -> RGBColor {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let amount = 0.22 + 0.78 * f;
    let mix = |c: u8| {
        (255.0 + (f64::from(c) - 255.0) * amount)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    RGBColor(mix(colour.0), mix(colour.1), mix(colour.2))
}

/// Formats a time for labels: `1.5 s`, `2 s`.
pub(super) fn seconds(t: f64) -> String {
    format!("{} s", number(t))
}

/// A value with at most two decimals and no trailing zeros: `1.5`, `2`, never `-0`.
pub(super) fn number(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_drop_trailing_zeros_and_negative_zero() {
        assert_eq!(number(1.5), "1.5");
        assert_eq!(number(2.0), "2");
        assert_eq!(number(-0.001), "0");
        assert_eq!(seconds(0.25), "0.25 s");
    }

    #[test]
    fn shades_run_from_pale_to_full() {
        let c = RGBColor(0, 100, 255);
        assert_eq!(shade(c, 1.0), c);
        assert_eq!(shade(c, f64::NAN), c);
        let pale = shade(c, 0.0);
        assert!(pale.0 > 150 && pale.1 > 150 && pale.2 == 255);
        assert_eq!(time_colour(0.0), RGBColor(175, 198, 232));
        assert_eq!(time_colour(2.0), RGBColor(8, 38, 110));
    }
}
