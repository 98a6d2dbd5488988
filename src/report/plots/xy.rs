//! x-y line charts: lines, reference lines, legends placed where the data is not.

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::axis::{axis_range, equalise, Axis, Scale, Ticked};
use super::*;
use crate::report::stats::LogClamp;
use crate::report::ReportError;

/// A polyline of a chart.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend entry (`None`: not in the legend).
    pub label: Option<String>,
    /// Colour.
    pub color: RGBColor,
    /// Stroke width, pixels.
    pub width: u32,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// A dot at every point.
    pub markers: bool,
    /// Data points (untransformed).
    pub points: Vec<(f64, f64)>,
}

impl Line {
    /// A solid 2-pixel line.
    pub fn new(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self { label: Some(label.into()), color, width: 2, dashed: false, markers: false, points }
    }
    /// Dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
    /// With markers.
    pub fn with_markers(mut self) -> Self {
        self.markers = true;
        self
    }
    /// Stroke width.
    pub fn width(mut self, w: u32) -> Self {
        self.width = w;
        self
    }
}

/// A horizontal reference line across the whole chart.
#[derive(Debug, Clone)]
pub struct HLine {
    /// Data value.
    pub y: f64,
    /// Legend entry.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
}

/// A line chart.
#[derive(Debug, Clone)]
pub struct XyChart {
    /// Title (drawn as `<text>` above the chart).
    pub title: String,
    /// x axis.
    pub x: Axis,
    /// y axis.
    pub y: Axis,
    /// Lines, drawn in order.
    pub lines: Vec<Line>,
    /// Dashed horizontal reference lines.
    pub hlines: Vec<HLine>,
    /// Where the legend goes; `None`: the corner (or edge middle) with the least data.
    pub legend: Option<SeriesLabelPosition>,
    /// Same data scale on both axes (a plane plot).
    pub equal_aspect: bool,
}

impl XyChart {
    /// A chart with no lines yet, legend upper right.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Self { title: title.into(), x, y, lines: Vec::new(), hlines: Vec::new(), legend: None, equal_aspect: false }
    }
}

/// What a chart had to do to its data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clamps {
    /// On the x axis.
    pub x: LogClamp,
    /// On the y axis.
    pub y: LogClamp,
}

impl Clamps {
    /// Caption sentences for both axes.
    pub fn note(&self, x_what: &str, y_what: &str) -> String {
        format!("{}{}", self.x.note(x_what), self.y.note(y_what))
    }
}

/// Transformed runs of a line: split wherever a point cannot be drawn.
pub(crate) fn runs(points: &[(f64, f64)], xs: Scale, ys: Scale, clamps: &mut Clamps) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for &(x, y) in points {
        let tx = xs.forward(x, &mut clamps.x);
        let ty = ys.forward(y, &mut clamps.y);
        match (tx, ty) {
            (Some(a), Some(b)) => cur.push((a, b)),
            _ => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

pub(crate) fn legend_box<'a, 'b: 'a>(
    chart: &mut Chart2d<'a, 'b>,
    pos: SeriesLabelPosition,
    figure: &str,
) -> Result<(), ReportError> {
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.6))
        .label_font((FONT, 14))
        .draw()
        .map_err(plot_err(figure))
}

/// Draw one line (its runs) and its legend entry.
pub(crate) fn draw_line<'a, 'b: 'a>(
    chart: &mut Chart2d<'a, 'b>,
    runs: &[Vec<(f64, f64)>],
    line: &Line,
    figure: &str,
) -> Result<(), ReportError> {
    let style = line.color.stroke_width(line.width);
    let mut labelled = line.label.is_none();
    let label = line.label.clone().unwrap_or_default();
    let dashed = line.dashed;
    let legend = move |(x, y): (i32, i32)| -> DynElement<'static, SVGBackend<'b>, (i32, i32)> {
        if dashed {
            DashedPathElement::new(vec![(x, y), (x + 24, y)], 5, 3, style).into_dyn()
        } else {
            PathElement::new(vec![(x, y), (x + 24, y)], style).into_dyn()
        }
    };
    let empty: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    let all = if runs.is_empty() { &empty[..] } else { runs };
    for run in all {
        let anno = if line.dashed {
            chart.draw_series(DashedLineSeries::new(run.clone(), 6, 4, style)).map_err(plot_err(figure))?
        } else {
            chart.draw_series(LineSeries::new(run.clone(), style)).map_err(plot_err(figure))?
        };
        if !labelled {
            anno.label(label.clone()).legend(legend);
            labelled = true;
        }
        if line.markers {
            chart.draw_series(run.iter().map(|&p| Circle::new(p, 3, line.color.filled()))).map_err(plot_err(figure))?;
        }
    }
    Ok(())
}

/// Draw the dashed reference lines `hlines` across `xr` at their transformed heights `y`
/// (`None`: not drawable on this axis, skipped), each with its legend entry.
pub(crate) fn draw_hlines<'a, 'b: 'a>(
    chart: &mut Chart2d<'a, 'b>,
    hlines: &[HLine],
    y: &[Option<f64>],
    xr: (f64, f64),
    figure: &str,
) -> Result<(), ReportError> {
    for (h, y) in hlines.iter().zip(y) {
        let Some(y) = *y else { continue };
        let line = Line {
            label: Some(h.label.clone()),
            color: h.color,
            width: 1,
            dashed: true,
            markers: false,
            points: Vec::new(),
        };
        draw_line(chart, &[vec![(xr.0, y), (xr.1, y)]], &line, figure)?;
    }
    Ok(())
}

/// The legend position that covers the fewest data: each candidate's box (estimated from the
/// number of entries and the longest label) is tested against points sampled along every
/// polyline; ties go to the earlier candidate (upper right first).
pub(crate) fn auto_legend(
    polylines: &[Vec<(f64, f64)>],
    xr: (f64, f64),
    yr: (f64, f64),
    labels: &[&str],
    px: (f64, f64),
) -> SeriesLabelPosition {
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64;
    let fx = ((longest * 7.5 + 55.0) / px.0).min(1.0);
    let fy = ((labels.len() as f64 * 19.0 + 20.0) / px.1).min(1.0);
    let norm = |p: (f64, f64)| ((p.0 - xr.0) / (xr.1 - xr.0), (p.1 - yr.0) / (yr.1 - yr.0));
    let mut samples: Vec<(f64, f64)> = Vec::new();
    for line in polylines {
        if line.len() == 1 {
            samples.push(norm(line[0]));
        }
        for w in line.windows(2) {
            let (a, b) = (norm(w[0]), norm(w[1]));
            for k in 0..=16 {
                let t = k as f64 / 16.0;
                samples.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
            }
        }
    }
    use SeriesLabelPosition as P;
    let candidates = [
        (P::UpperRight, (1.0 - fx, 1.0), (1.0 - fy, 1.0)),
        (P::UpperLeft, (0.0, fx), (1.0 - fy, 1.0)),
        (P::LowerRight, (1.0 - fx, 1.0), (0.0, fy)),
        (P::LowerLeft, (0.0, fx), (0.0, fy)),
        (P::UpperMiddle, (0.5 - fx / 2.0, 0.5 + fx / 2.0), (1.0 - fy, 1.0)),
        (P::LowerMiddle, (0.5 - fx / 2.0, 0.5 + fx / 2.0), (0.0, fy)),
        (P::MiddleRight, (1.0 - fx, 1.0), (0.5 - fy / 2.0, 0.5 + fy / 2.0)),
        (P::MiddleLeft, (0.0, fx), (0.5 - fy / 2.0, 0.5 + fy / 2.0)),
    ];
    let mut best = (usize::MAX, P::UpperRight);
    for (pos, (x0, x1), (y0, y1)) in candidates {
        let n = samples.iter().filter(|p| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1).count();
        if n < best.0 {
            best = (n, pos);
        }
    }
    best.1
}

/// A chart with more legend entries than this (and no fixed legend position) gets its legend
/// in a column beside the plot: no corner of the plot can hold it without hiding data.
pub(crate) const SIDE_LEGEND_MIN: usize = 7;

/// One entry of a legend drawn beside the chart: label, colour, stroke width, dashed.
pub(crate) type LegendEntry<'c> = (&'c str, RGBColor, u32, bool);

/// The legend entries of `c` in the order plotters draws them (reference lines first).
pub(crate) fn legend_entries(c: &XyChart) -> Vec<LegendEntry<'_>> {
    c.hlines
        .iter()
        .map(|h| (h.label.as_str(), h.color, 1, true))
        .chain(c.lines.iter().filter_map(|l| l.label.as_deref().map(|t| (t, l.color, l.width, l.dashed))))
        .collect()
}

/// Width (px) of the side legend column for these entries.
pub(crate) fn side_legend_width(entries: &[LegendEntry]) -> u32 {
    let longest = entries.iter().map(|e| e.0.chars().count()).max().unwrap_or(0) as f64;
    (longest * 7.5 + 56.0).ceil() as u32
}

/// The legend as a column of samples and labels at the top of `area`.
pub(crate) fn side_legend(area: &Area, entries: &[LegendEntry], figure: &str) -> Result<(), ReportError> {
    for (k, &(label, color, width, dashed)) in entries.iter().enumerate() {
        let y = (MARGIN + 14) as i32 + 20 * k as i32;
        let style = color.stroke_width(width);
        let sample = vec![(6, y), (32, y)];
        if dashed {
            area.draw(&DashedPathElement::new(sample, 5, 3, style)).map_err(plot_err(figure))?;
        } else {
            area.draw(&PathElement::new(sample, style)).map_err(plot_err(figure))?;
        }
        area.draw(&Text::new(label.to_string(), (38, y - 8), (FONT, 14))).map_err(plot_err(figure))?;
    }
    Ok(())
}

/// A chart's data on its axes: the drawable runs of every line, the heights of the reference
/// lines, the transformed ranges, and what was clamped on the way.
struct Prepared {
    line_runs: Vec<Vec<Vec<(f64, f64)>>>,
    hl: Vec<Option<f64>>,
    xr: (f64, f64),
    yr: (f64, f64),
    clamps: Clamps,
}

fn prepare(c: &XyChart) -> Prepared {
    let mut clamps = Clamps { x: LogClamp::new(c.x.scale.floor()), y: LogClamp::new(c.y.scale.floor()) };
    let line_runs: Vec<Vec<Vec<(f64, f64)>>> =
        c.lines.iter().map(|l| runs(&l.points, c.x.scale, c.y.scale, &mut clamps)).collect();
    let mut hl_clamp = LogClamp::new(c.y.scale.floor());
    let hl: Vec<Option<f64>> = c.hlines.iter().map(|h| c.y.scale.forward(h.y, &mut hl_clamp)).collect();
    let xr = axis_range(line_runs.iter().flatten().flatten().map(|p| p.0), &c.x);
    let yr = axis_range(line_runs.iter().flatten().flatten().map(|p| p.1).chain(hl.iter().flatten().copied()), &c.y);
    Prepared { line_runs, hl, xr, yr, clamps }
}

/// How an [`XyChart`] is drawn into its area.
#[derive(Debug, Clone, Copy)]
enum Style {
    /// A whole plot: the legend beside it when it is long ([`SIDE_LEGEND_MIN`]), else in the
    /// chart's position or the emptiest corner.
    Plot,
    /// One panel of a multi-panel figure: smaller title and labels, the legend in a column of
    /// this width beside the plot, the same in every panel so that the plots line up.
    Panel { legend_width: u32 },
}

/// Render an [`XyChart`] into `area` in `style`.
fn draw_xy(area: &Area, c: &XyChart, p: Prepared, style: Style, figure: &str) -> Result<Clamps, ReportError> {
    let Prepared { line_runs, hl, mut xr, mut yr, clamps } = p;
    let entries = legend_entries(c);
    let (title_size, small, legend_width) = match style {
        Style::Panel { legend_width } => (PANEL_TITLE_SIZE, true, Some(legend_width)),
        Style::Plot if c.legend.is_none() && entries.len() >= SIDE_LEGEND_MIN => {
            (TITLE_SIZE, false, Some(side_legend_width(&entries)))
        }
        Style::Plot => (TITLE_SIZE, false, None),
    };
    let inner = area.titled(&c.title, (FONT, title_size)).map_err(plot_err(figure))?;
    let (inner, beside) = match legend_width {
        Some(lw) if !entries.is_empty() => {
            let w = inner.dim_in_pixel().0;
            let (plot, legend) = inner.split_horizontally(w.saturating_sub(lw.min(w / 2)));
            (plot, Some(legend))
        }
        _ => (inner, None),
    };
    let (w, h) = inner.dim_in_pixel();
    let px = (w.saturating_sub(2 * MARGIN + Y_LABEL_AREA), h.saturating_sub(2 * MARGIN + X_LABEL_AREA));
    let plot_area = (px.0.max(1) as f64, px.1.max(1) as f64);
    if c.equal_aspect {
        equalise(&mut xr, &mut yr, px);
    }
    let mut chart = ChartBuilder::on(&inner)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(Ticked::new(c.x.scale, xr), Ticked::new(c.y.scale, yr))
        .map_err(plot_err(figure))?;
    let (xs, ys) = (c.x.scale, c.y.scale);
    let xf = move |v: &f64| xs.label(*v);
    let yf = move |v: &f64| ys.label(*v);
    house_mesh(&mut chart.configure_mesh(), &c.x.label, &c.y.label, small)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .draw()
        .map_err(plot_err(figure))?;
    draw_hlines(&mut chart, &c.hlines, &hl, xr, figure)?;
    for (line, r) in c.lines.iter().zip(&line_runs) {
        draw_line(&mut chart, r, line, figure)?;
    }
    if let Some(legend) = beside {
        side_legend(&legend, &entries, figure)?;
    } else if !entries.is_empty() {
        let pos = match &c.legend {
            Some(p) => p.clone(),
            None => {
                let mut polys: Vec<Vec<(f64, f64)>> = line_runs.iter().flatten().cloned().collect();
                polys.extend(hl.iter().flatten().map(|&y| vec![(xr.0, y), (xr.1, y)]));
                let labels: Vec<&str> = entries.iter().map(|e| e.0).collect();
                auto_legend(&polys, xr, yr, &labels, plot_area)
            }
        };
        legend_box(&mut chart, pos, figure)?;
    }
    Ok(clamps)
}

/// Render an [`XyChart`] as a whole SVG document of `size` pixels.
pub fn render_xy(c: &XyChart, size: (u32, u32), figure: &str) -> Result<(String, Clamps), ReportError> {
    let mut clamps = None;
    let svg = svg_document(figure, size, |root| {
        clamps = Some(draw_xy(root, c, prepare(c), Style::Plot, figure)?);
        Ok(())
    })?;
    let clamps = clamps.unwrap_or(Clamps { x: LogClamp::new(1.0), y: LogClamp::new(1.0) });
    Ok((svg, clamps))
}

/// Small multiples: one [`XyChart`] per panel, row by row in a grid of `cols` columns of
/// `panel` pixels each under one `title`, every panel on the same x and y ranges (the union
/// of the panels' data, the first panel's scales) so that heights compare across panels;
/// each panel keeps its own title, axis labels and legend, the legends in columns of one
/// width beside the plots so that the plots line up. Returns the SVG and each panel's
/// clamps.
pub fn render_panels(
    title: &str,
    panels: &[XyChart],
    cols: usize,
    panel: (u32, u32),
    figure: &str,
) -> Result<(String, Vec<Clamps>), ReportError> {
    let cols = cols.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let mut prepared: Vec<Prepared> = panels.iter().map(prepare).collect();
    let union = |a: (f64, f64), b: (f64, f64)| (a.0.min(b.0), a.1.max(b.1));
    if let Some(first) = prepared.first() {
        let (xr, yr) = prepared.iter().fold((first.xr, first.yr), |(x, y), p| (union(x, p.xr), union(y, p.yr)));
        for p in &mut prepared {
            (p.xr, p.yr) = (xr, yr);
        }
    }
    let legend_width = panels.iter().map(|c| side_legend_width(&legend_entries(c))).max().unwrap_or(0);
    let size = (cols as u32 * panel.0, rows as u32 * panel.1 + TITLE_SIZE + 2 * MARGIN);
    let mut clamps = Vec::new();
    let svg = svg_document(figure, size, |root| {
        let inner = titled(root, title, figure)?;
        for ((area, c), p) in inner.split_evenly((rows, cols)).iter().zip(panels).zip(prepared) {
            clamps.push(draw_xy(area, c, p, Style::Panel { legend_width }, figure)?);
        }
        Ok(())
    })?;
    Ok((svg, clamps))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::plots::series_colour;

    #[test]
    fn a_long_legend_goes_beside_the_plot() {
        let mut c = XyChart::new("many", Axis::linear("x"), Axis::linear("y"));
        for k in 0..8 {
            c.lines.push(Line::new(format!("series {k}"), series_colour(k), vec![(0.0, k as f64), (1.0, 1.0)]));
        }
        c.hlines.push(HLine { y: 0.0, label: "zero".into(), color: BLACK });
        assert_eq!(legend_entries(&c).len(), 9);
        let (svg, _) = render_xy(&c, (700, 400), "many").unwrap();
        for k in 0..8 {
            assert!(svg.contains(&format!("series {k}")), "label {k} missing");
        }
        // the labels start right of the plot: 700 px wide less the legend column
        let column = 700 - side_legend_width(&legend_entries(&c));
        let x_of = |label: &str| -> u32 {
            let at = svg.find(label).expect(label);
            let tag = &svg[svg[..at].rfind("<text").unwrap()..at];
            let x = tag.split("x=\"").nth(1).unwrap().split('"').next().unwrap();
            x.parse::<f64>().unwrap() as u32
        };
        assert!(x_of("series 0") > column, "{} <= {column}", x_of("series 0"));
        // a short legend stays inside
        c.lines.truncate(2);
        let (svg, _) = render_xy(&c, (700, 400), "few").unwrap();
        assert!(svg.contains("series 1"));
    }

    #[test]
    fn legend_avoids_the_data() {
        // a line along the top: the legend goes below it
        let top = vec![vec![(0.0, 0.95), (1.0, 0.95)]];
        let p = auto_legend(&top, (0.0, 1.0), (0.0, 1.0), &["a", "b"], (700.0, 400.0));
        assert!(matches!(p, SeriesLabelPosition::LowerRight), "{p:?}");
        // a rising diagonal: the upper left corner is empty
        let diag = vec![vec![(0.0, 0.0), (1.0, 1.0)]];
        let p = auto_legend(&diag, (0.0, 1.0), (0.0, 1.0), &["a"], (700.0, 400.0));
        assert!(matches!(p, SeriesLabelPosition::UpperLeft), "{p:?}");
    }
}
