//! Drawing: x-y line charts ([`xy`]) and grouped box plots ([`boxes`]) as SVG strings
//! (plotters' SVG backend, which writes `<text>` elements and needs no fonts), on the axes
//! of [`axis`] and in the colours of [`palette`].
//!
//! Logarithmic axes are drawn by transforming the data (log10 or log2) onto a linear axis
//! whose tick labels show the untransformed values; values at or below the axis floor
//! (zero, negative) are clamped to it and counted ([`LogClamp`](crate::report::stats::LogClamp)), non-finite values are
//! dropped and break the line, so nothing panics on such data. Output is a pure function of
//! the input: no timestamps, no randomness.

pub mod axis;
pub mod boxes;
pub mod palette;
pub mod xy;

pub(crate) use axis::equalise;
pub use axis::{Axis, Scale};
pub use boxes::{render_boxes, BoxChart, BoxGroup};
pub(crate) use palette::series_colour;
pub use palette::Palette;
pub use xy::{render_panels, render_xy, Clamps, HLine, Line, XyChart};

use std::fmt::Display;

use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::ReportError;
pub(crate) use axis::Ticked;

/// The drawing area of one SVG document (or a panel of it).
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

pub(crate) type Chart2d<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<Ticked, Ticked>>;

/// Font family of every text element.
pub(crate) const FONT: &str = "sans-serif";

pub(crate) const TITLE_SIZE: u32 = 22;

/// Title size of a panel of a multi-panel figure.
pub(crate) const PANEL_TITLE_SIZE: u32 = 16;

pub(crate) const MARGIN: u32 = 12;

pub(crate) const X_LABEL_AREA: u32 = 48;

pub(crate) const Y_LABEL_AREA: u32 = 76;

/// A plotters error with the figure it happened in.
pub(crate) fn plot_err<E: Display>(figure: &str) -> impl Fn(E) -> ReportError + '_ {
    move |e| ReportError::Plot { figure: figure.to_string(), message: e.to_string() }
}

/// Draw into a fresh white SVG document of `size` pixels and return its text.
pub(crate) fn svg_document(
    figure: &str,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), ReportError>,
) -> Result<String, ReportError> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err(figure))?;
        draw(&root)?;
        root.present().map_err(plot_err(figure))?;
    }
    Ok(buf)
}

/// Plot-area pixels of a chart drawn on `size` (title, margins and label areas removed).
pub(crate) fn plot_pixels(size: (u32, u32)) -> (f64, f64) {
    (
        size.0.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1) as f64,
        size.1.saturating_sub(2 * MARGIN + X_LABEL_AREA + TITLE_SIZE + 10).max(1) as f64,
    )
}

/// The house style of a chart's mesh: a tick label at each key point of the [`Ticked`] axes
/// (the caller sets the formatters), fonts, faint grid lines; `small` for the panels of a
/// multi-panel figure.
pub(crate) fn house_mesh<'m, 'a, 'b, X, Y, DB>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
    x_desc: &str,
    y_desc: &str,
    small: bool,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB>
where
    X: Ranged,
    Y: Ranged,
    DB: DrawingBackend,
{
    let (label, desc, light, bold) = if small { (12, 13, 0.03, 0.08) } else { (14, 16, 0.04, 0.12) };
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(100)
        .y_labels(100)
        .label_style((FONT, label))
        .axis_desc_style((FONT, desc))
        .light_line_style(BLACK.mix(light))
        .bold_line_style(BLACK.mix(bold))
}

/// Title on top of `root`; the chart area below it and its size.
pub(crate) fn titled<'a>(root: &Area<'a>, title: &str, figure: &str) -> Result<Area<'a>, ReportError> {
    root.titled(title, (FONT, TITLE_SIZE)).map_err(plot_err(figure))
}
