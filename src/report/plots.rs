//! Drawing: x-y line charts and grouped box plots as SVG strings (plotters' SVG backend,
//! which writes `<text>` elements and needs no fonts).
//!
//! Logarithmic axes are drawn by transforming the data (log10 or log2) onto a linear axis
//! whose tick labels show the untransformed values; values at or below the axis floor
//! (zero, negative) are clamped to it and counted ([`LogClamp`]), non-finite values are
//! dropped and break the line, so nothing panics on such data. Output is a pure function of
//! the input: no timestamps, no randomness.

use std::fmt::Display;

use plotters::chart::MeshStyle;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::stats::{fmt_sig, BoxStats, LogClamp};
use super::ReportError;

/// The drawing area of one SVG document (or a panel of it).
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart2d<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<Ticked, Ticked>>;

/// Font family of every text element.
pub(crate) const FONT: &str = "sans-serif";
const TITLE_SIZE: u32 = 22;
const MARGIN: u32 = 12;
const X_LABEL_AREA: u32 = 48;
const Y_LABEL_AREA: u32 = 76;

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

/// Fixed colours: the same solver has the same colour in every plot of a report. Known
/// solvers have fixed entries of the Okabe-Ito colour-blind-safe palette; other solvers get
/// the next free colour in the order they are first named.
#[derive(Debug, Clone)]
pub struct Palette {
    map: Vec<(String, RGBColor)>,
}

const KNOWN_SOLVERS: [(&str, RGBColor); 6] = [
    ("newton-ls", RGBColor(0, 114, 178)),
    ("newton-tr", RGBColor(213, 94, 0)),
    ("newton-flow", RGBColor(86, 180, 233)),
    ("clarabel-socp", RGBColor(0, 158, 115)),
    ("clarabel-margin", RGBColor(204, 121, 167)),
    ("osqp-qp", RGBColor(230, 159, 0)),
];
const EXTRA_COLOURS: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];
/// Colours of unnamed series (tendons, contacts), cycled: Tableau 10 and two darker hues, so
/// that the twelve connections of the paper's hand all differ.
const SERIES_COLOURS: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(57, 59, 121),
    RGBColor(140, 109, 49),
];

impl Palette {
    /// A palette for `solvers` (duplicates ignored).
    pub fn new<'s>(solvers: impl IntoIterator<Item = &'s str>) -> Self {
        let mut map: Vec<(String, RGBColor)> = Vec::new();
        let mut extra = 0usize;
        for s in solvers {
            if map.iter().any(|(n, _)| n == s) {
                continue;
            }
            let c = match KNOWN_SOLVERS.iter().find(|(n, _)| *n == s) {
                Some((_, c)) => *c,
                None => {
                    let c = EXTRA_COLOURS[extra % EXTRA_COLOURS.len()];
                    extra += 1;
                    c
                }
            };
            map.push((s.to_string(), c));
        }
        Self { map }
    }

    /// The colour of `solver` (grey if it was not named when the palette was built).
    pub fn color(&self, solver: &str) -> RGBColor {
        self.map.iter().find(|(n, _)| n == solver).map(|(_, c)| *c).unwrap_or(RGBColor(160, 160, 160))
    }

    /// The colour as `#rrggbb`, for HTML.
    pub fn hex(&self, solver: &str) -> String {
        let RGBColor(r, g, b) = self.color(solver);
        format!("#{r:02x}{g:02x}{b:02x}")
    }
}

/// The k-th colour of the cycle used for unnamed series.
pub(crate) fn series_colour(k: usize) -> RGBColor {
    SERIES_COLOURS[k % SERIES_COLOURS.len()]
}

/// How an axis maps data values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// log10, values at or below the floor drawn at the floor.
    Log10 {
        /// Clamp floor (> 0).
        floor: f64,
    },
    /// log2 (performance ratios), values at or below the floor drawn at the floor.
    Log2 {
        /// Clamp floor (> 0).
        floor: f64,
    },
}

impl Scale {
    fn forward(self, v: f64, clamp: &mut LogClamp) -> Option<f64> {
        match self {
            Scale::Linear => {
                if v.is_finite() {
                    Some(v)
                } else {
                    clamp.dropped += 1;
                    None
                }
            }
            Scale::Log10 { .. } => clamp.apply(v).map(f64::log10),
            Scale::Log2 { .. } => clamp.apply(v).map(f64::log2),
        }
    }
    fn floor(self) -> f64 {
        match self {
            Scale::Linear => f64::MIN_POSITIVE,
            Scale::Log10 { floor } | Scale::Log2 { floor } => floor,
        }
    }
    fn is_log(self) -> bool {
        !matches!(self, Scale::Linear)
    }
    /// Tick label of a transformed value.
    pub(crate) fn label(self, t: f64) -> String {
        let near_int = (t - t.round()).abs() < 1e-9;
        match self {
            Scale::Linear => fmt_tick(t),
            Scale::Log10 { .. } => {
                let k = t.round() as i32;
                if near_int && (-3..=4).contains(&k) {
                    fmt_tick(10f64.powi(k))
                } else if near_int {
                    format!("1e{k}")
                } else {
                    fmt_sig(10f64.powf(t))
                }
            }
            Scale::Log2 { .. } => {
                if near_int && t.round() >= 0.0 && t.round() <= 40.0 {
                    format!("{}", 2u64.pow(t.round() as u32))
                } else {
                    fmt_sig(2f64.powf(t))
                }
            }
        }
    }
}

/// A tick label of a linear axis: at most 6 significant decimals, no float noise.
fn fmt_tick(v: f64) -> String {
    if v.abs() < 1e-12 {
        return "0".to_string();
    }
    if v.abs() >= 1e6 || v.abs() < 1e-3 {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// One axis of a chart.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Description with units, e.g. `solve time [us]`.
    pub label: String,
    /// Mapping.
    pub scale: Scale,
    /// Force the range to include these data values (e.g. 0, or 1 for a fraction).
    pub include: Vec<f64>,
    /// Use exactly this data range (overrides `include` and the data).
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: impl Into<String>) -> Self {
        Self { label: label.into(), scale: Scale::Linear, include: Vec::new(), range: None }
    }
    /// A log10 axis clamped at `floor`.
    pub fn log10(label: impl Into<String>, floor: f64) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Log10 { floor: LogClamp::new(floor).floor },
            include: Vec::new(),
            range: None,
        }
    }
    /// A log2 axis clamped at `floor`.
    pub fn log2(label: impl Into<String>, floor: f64) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Log2 { floor: LogClamp::new(floor).floor },
            include: Vec::new(),
            range: None,
        }
    }
    /// Include `v` in the range.
    pub fn including(mut self, v: f64) -> Self {
        self.include.push(v);
        self
    }
    /// Fix the range.
    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
}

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
fn runs(points: &[(f64, f64)], xs: Scale, ys: Scale, clamps: &mut Clamps) -> Vec<Vec<(f64, f64)>> {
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

/// Range of transformed values, widened to something drawable: 5 % padding (4 % on log
/// axes, at least half a decade wide), a unit interval around a single linear value.
fn axis_range(values: impl Iterator<Item = f64>, axis: &Axis) -> (f64, f64) {
    if let Some((lo, hi)) = axis.range {
        let mut c = LogClamp::new(axis.scale.floor());
        let a = axis.scale.forward(lo, &mut c);
        let b = axis.scale.forward(hi, &mut c);
        if let (Some(a), Some(b)) = (a, b) {
            if b > a {
                return (a, b);
            }
        }
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut c = LogClamp::new(axis.scale.floor());
    let include: Vec<f64> = axis.include.iter().filter_map(|&v| axis.scale.forward(v, &mut c)).collect();
    for v in values.chain(include) {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let d = hi - lo;
    if axis.scale.is_log() {
        let pad = 0.04 * d + if d < 0.5 { (0.5 - d) / 2.0 } else { 0.0 };
        (lo - pad, hi + pad)
    } else if d <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let w = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - w, hi + w)
    } else {
        (lo - 0.05 * d, hi + 0.05 * d)
    }
}

/// A linear coordinate over transformed values with chosen major ticks (grid lines with
/// labels) and minor ticks (light grid lines): decades and 2..9 subdivisions on log axes,
/// 1-2-2.5-5 steps on linear ones, category positions on box plots.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticked {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

/// A 1-2-2.5-5 step giving about `target` intervals over `span`, and its minor division.
fn nice_step(span: f64, target: usize) -> (f64, f64) {
    let raw = (span / target.max(1) as f64).max(f64::MIN_POSITIVE);
    let mag = 10f64.powf(raw.log10().floor());
    for (m, div) in [(1.0, 5.0), (2.0, 4.0), (2.5, 5.0), (5.0, 5.0)] {
        if m * mag >= raw * (1.0 - 1e-9) {
            return (m * mag, div);
        }
    }
    (10.0 * mag, 5.0)
}

/// Multiples of `step` in [lo, hi] (at most 2000).
fn multiples(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    if step.is_nan() || step <= 0.0 || !lo.is_finite() || !hi.is_finite() || (hi - lo) / step > 2000.0 {
        return Vec::new();
    }
    let (k0, k1) = ((lo / step - 1e-9).ceil() as i64, (hi / step + 1e-9).floor() as i64);
    (k0..=k1).map(|k| k as f64 * step).map(|v| if v.abs() < 1e-12 * step { 0.0 } else { v }).collect()
}

fn without(minor: Vec<f64>, major: &[f64], tol: f64) -> Vec<f64> {
    minor.into_iter().filter(|m| major.iter().all(|x| (x - m).abs() > tol)).collect()
}

fn linear_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, Vec<f64>) {
    let (step, div) = nice_step(hi - lo, target);
    let major = multiples(lo, hi, step);
    let minor = without(multiples(lo, hi, step / div), &major, 1e-6 * step);
    (major, minor)
}

/// Ticks of a log axis over transformed values [a, b] with the given base.
fn log_ticks(a: f64, b: f64, base: f64) -> (Vec<f64>, Vec<f64>) {
    let d = b - a;
    let lg = |v: f64| v.ln() / base.ln();
    if d < 1.0 {
        // less than one power of the base: ordinary ticks of the untransformed values
        let (va, vb) = (base.powf(a), base.powf(b));
        let (major, minor) = linear_ticks(va, vb, 5);
        let t = |v: Vec<f64>| v.into_iter().filter(|x| *x > 0.0).map(lg).collect::<Vec<_>>();
        return (t(major), t(minor));
    }
    let powers: Vec<i64> = ((a - 1e-9).ceil() as i64..=(b + 1e-9).floor() as i64).collect();
    let within = |v: f64| v >= a - 1e-9 && v <= b + 1e-9;
    let sub = |ms: &[f64]| -> Vec<f64> {
        ((a.floor() as i64)..=(b.floor() as i64))
            .flat_map(|j| ms.iter().map(move |m| lg(*m) + j as f64))
            .filter(|v| within(*v))
            .collect()
    };
    if base == 10.0 && d < 3.0 {
        let major = sub(&[1.0, 2.0, 5.0]);
        let minor = sub(&[3.0, 4.0, 6.0, 7.0, 8.0, 9.0]);
        return (major, minor);
    }
    let k = ((d / 10.0).ceil() as i64).max(1);
    let major: Vec<f64> = powers.iter().filter(|j| j.rem_euclid(k) == 0).map(|&j| j as f64).collect();
    let minor: Vec<f64> = if k > 1 {
        powers.iter().filter(|j| j.rem_euclid(k) != 0).map(|&j| j as f64).collect()
    } else if base == 10.0 {
        sub(&[2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    } else {
        Vec::new()
    };
    (major, minor)
}

impl Ticked {
    /// Ticks for `scale` over the transformed range.
    pub(crate) fn new(scale: Scale, (lo, hi): (f64, f64)) -> Self {
        let (major, minor) = match scale {
            Scale::Linear => linear_ticks(lo, hi, 8),
            Scale::Log10 { .. } => log_ticks(lo, hi, 10.0),
            Scale::Log2 { .. } => log_ticks(lo, hi, 2.0),
        };
        Self { lo, hi, major, minor }
    }
    /// Categories 0..n at integer positions, range -0.5..n-0.5.
    pub(crate) fn categories(n: usize) -> Self {
        Self { lo: -0.5, hi: n.max(1) as f64 - 0.5, major: (0..n).map(|k| k as f64).collect(), minor: Vec::new() }
    }
}

impl ValueFormatter<f64> for Ticked {
    /// The linear tick label (every chart sets its own formatter on top).
    fn format(value: &f64) -> String {
        fmt_tick(*value)
    }
}

impl Ranged for Ticked {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let p = limit.0 as f64 + t * (limit.1 - limit.0) as f64;
        if p.is_finite() {
            p.round().clamp(-1e6, 1e6) as i32
        } else {
            limit.0
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.max_num_points() == 0 {
            Vec::new()
        } else if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Widen the narrower range so that one data unit spans the same pixels on both axes.
/// Widen `xr` or `yr` about its centre so that one data unit spans as many pixels on both
/// axes of a plot area of `px` pixels (a plane plot).
pub(crate) fn equalise(xr: &mut (f64, f64), yr: &mut (f64, f64), px: (u32, u32)) {
    let (w, h) = (px.0.max(1) as f64, px.1.max(1) as f64);
    let (dx, dy) = (xr.1 - xr.0, yr.1 - yr.0);
    let sx = dx / w;
    let sy = dy / h;
    if sx > sy {
        let extra = sx * h - dy;
        *yr = (yr.0 - extra / 2.0, yr.1 + extra / 2.0);
    } else {
        let extra = sy * w - dx;
        *xr = (xr.0 - extra / 2.0, xr.1 + extra / 2.0);
    }
}

fn legend_box<'a, 'b: 'a>(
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
fn draw_line<'a, 'b: 'a>(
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
fn draw_hlines<'a, 'b: 'a>(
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

/// Plot-area pixels of a chart drawn on `size` (title, margins and label areas removed).
fn plot_pixels(size: (u32, u32)) -> (f64, f64) {
    (
        size.0.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1) as f64,
        size.1.saturating_sub(2 * MARGIN + X_LABEL_AREA + TITLE_SIZE + 10).max(1) as f64,
    )
}

/// The legend position that covers the fewest data: each candidate's box (estimated from the
/// number of entries and the longest label) is tested against points sampled along every
/// polyline; ties go to the earlier candidate (upper right first).
fn auto_legend(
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
fn titled<'a>(root: &Area<'a>, title: &str, figure: &str) -> Result<Area<'a>, ReportError> {
    root.titled(title, (FONT, TITLE_SIZE)).map_err(plot_err(figure))
}

/// A chart with more legend entries than this (and no fixed legend position) gets its legend
/// in a column beside the plot: no corner of the plot can hold it without hiding data.
const SIDE_LEGEND_MIN: usize = 7;

/// One entry of a legend drawn beside the chart: label, colour, stroke width, dashed.
type LegendEntry<'c> = (&'c str, RGBColor, u32, bool);

/// The legend entries of `c` in the order plotters draws them (reference lines first).
fn legend_entries(c: &XyChart) -> Vec<LegendEntry<'_>> {
    c.hlines
        .iter()
        .map(|h| (h.label.as_str(), h.color, 1, true))
        .chain(c.lines.iter().filter_map(|l| l.label.as_deref().map(|t| (t, l.color, l.width, l.dashed))))
        .collect()
}

/// Width (px) of the side legend column for these entries.
fn side_legend_width(entries: &[LegendEntry]) -> u32 {
    let longest = entries.iter().map(|e| e.0.chars().count()).max().unwrap_or(0) as f64;
    (longest * 7.5 + 56.0).ceil() as u32
}

/// The legend as a column of samples and labels at the top of `area`.
fn side_legend(area: &Area, entries: &[LegendEntry], figure: &str) -> Result<(), ReportError> {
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

/// Render an [`XyChart`] into `area`.
pub(crate) fn draw_xy(area: &Area, c: &XyChart, figure: &str) -> Result<Clamps, ReportError> {
    let mut clamps = Clamps { x: LogClamp::new(c.x.scale.floor()), y: LogClamp::new(c.y.scale.floor()) };
    let line_runs: Vec<Vec<Vec<(f64, f64)>>> =
        c.lines.iter().map(|l| runs(&l.points, c.x.scale, c.y.scale, &mut clamps)).collect();
    let mut hl_clamp = LogClamp::new(c.y.scale.floor());
    let hl: Vec<Option<f64>> = c.hlines.iter().map(|h| c.y.scale.forward(h.y, &mut hl_clamp)).collect();
    let mut xr = axis_range(line_runs.iter().flatten().flatten().map(|p| p.0), &c.x);
    let mut yr =
        axis_range(line_runs.iter().flatten().flatten().map(|p| p.1).chain(hl.iter().flatten().copied()), &c.y);
    let inner = titled(area, &c.title, figure)?;
    let entries = legend_entries(c);
    let (inner, beside) = if c.legend.is_none() && entries.len() >= SIDE_LEGEND_MIN {
        let w = inner.dim_in_pixel().0;
        let (plot, legend) = inner.split_horizontally(w.saturating_sub(side_legend_width(&entries).min(w / 2)));
        (plot, Some(legend))
    } else {
        (inner, None)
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
    house_mesh(&mut chart.configure_mesh(), &c.x.label, &c.y.label, false)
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
        clamps = Some(draw_xy(root, c, figure)?);
        Ok(())
    })?;
    let clamps = clamps.unwrap_or(Clamps { x: LogClamp::new(1.0), y: LogClamp::new(1.0) });
    Ok((svg, clamps))
}

/// One group of boxes (one solver): a sample per category.
#[derive(Debug, Clone)]
pub struct BoxGroup {
    /// Legend entry.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// `values[c]` is the sample of category c (may be empty).
    pub values: Vec<Vec<f64>>,
}

/// A grouped box plot: categories along x (sets), one box per group (solver) in each.
#[derive(Debug, Clone)]
pub struct BoxChart {
    /// Title.
    pub title: String,
    /// Category names along x.
    pub categories: Vec<String>,
    /// Description of the x axis.
    pub x_label: String,
    /// y axis.
    pub y: Axis,
    /// Groups.
    pub groups: Vec<BoxGroup>,
    /// Dashed horizontal reference lines (a budget, a limit), in the legend.
    pub hlines: Vec<HLine>,
}

/// Render a [`BoxChart`]: box from the first to the third quartile, a thick line at the
/// median, whiskers to the smallest and largest value. Returns the SVG and the y clamps.
pub fn render_boxes(c: &BoxChart, size: (u32, u32), figure: &str) -> Result<(String, LogClamp), ReportError> {
    let ys = c.y.scale;
    let mut clamp = LogClamp::new(ys.floor());
    // transformed samples, then their five numbers
    let stats: Vec<Vec<Option<BoxStats>>> = c
        .groups
        .iter()
        .map(|g| {
            (0..c.categories.len())
                .map(|k| {
                    let t: Vec<f64> = g
                        .values
                        .get(k)
                        .map(|v| v.iter().filter_map(|&x| ys.forward(x, &mut clamp)).collect())
                        .unwrap_or_default();
                    BoxStats::of(&t)
                })
                .collect()
        })
        .collect();
    let mut hl_clamp = LogClamp::new(ys.floor());
    let hl: Vec<Option<f64>> = c.hlines.iter().map(|h| ys.forward(h.y, &mut hl_clamp)).collect();
    let yr = axis_range(
        stats.iter().flatten().flatten().flat_map(|b| [b.min, b.max]).chain(hl.iter().flatten().copied()),
        &c.y,
    );
    let n = c.categories.len().max(1);
    let svg = svg_document(figure, size, |root| {
        let inner = titled(root, &c.title, figure)?;
        let mut chart = ChartBuilder::on(&inner)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(Ticked::categories(n), Ticked::new(ys, yr))
            .map_err(plot_err(figure))?;
        let cats = c.categories.clone();
        let xf = move |v: &f64| {
            let k = v.round();
            if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < cats.len() {
                cats[k as usize].clone()
            } else {
                String::new()
            }
        };
        let yf = move |v: &f64| ys.label(*v);
        house_mesh(chart.configure_mesh().disable_x_mesh(), &c.x_label, &c.y.label, false)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .draw()
            .map_err(plot_err(figure))?;
        let g_count = c.groups.len().max(1) as f64;
        let slot = 0.8 / g_count;
        for (g, group) in c.groups.iter().enumerate() {
            let color = group.color;
            let anno = chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>()).map_err(plot_err(figure))?;
            anno.label(group.label.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], color.mix(0.5).filled()));
            for (k, b) in stats[g].iter().enumerate() {
                let Some(b) = b else { continue };
                let cx = k as f64 - 0.4 + (g as f64 + 0.5) * slot;
                let hw = 0.35 * slot;
                let outline = color.stroke_width(1);
                chart
                    .draw_series([
                        PathElement::new(vec![(cx, b.min), (cx, b.q1)], outline),
                        PathElement::new(vec![(cx, b.q3), (cx, b.max)], outline),
                        PathElement::new(vec![(cx - hw / 2.0, b.min), (cx + hw / 2.0, b.min)], outline),
                        PathElement::new(vec![(cx - hw / 2.0, b.max), (cx + hw / 2.0, b.max)], outline),
                    ])
                    .map_err(plot_err(figure))?;
                chart
                    .draw_series([
                        Rectangle::new([(cx - hw, b.q1), (cx + hw, b.q3)], color.mix(0.35).filled()),
                        Rectangle::new([(cx - hw, b.q1), (cx + hw, b.q3)], outline),
                    ])
                    .map_err(plot_err(figure))?;
                chart
                    .draw_series([PathElement::new(
                        vec![(cx - hw, b.median), (cx + hw, b.median)],
                        color.stroke_width(3),
                    )])
                    .map_err(plot_err(figure))?;
            }
        }
        let xr = (-0.5, n as f64 - 0.5);
        let mut polys: Vec<Vec<(f64, f64)>> = Vec::new();
        draw_hlines(&mut chart, &c.hlines, &hl, xr, figure)?;
        polys.extend(hl.iter().flatten().map(|&y| vec![(xr.0, y), (xr.1, y)]));
        for (g, st) in stats.iter().enumerate() {
            for (k, b) in st.iter().enumerate() {
                if let Some(b) = b {
                    let cx = k as f64 - 0.4 + (g as f64 + 0.5) * slot;
                    polys.push(vec![(cx, b.min), (cx, b.max)]);
                    polys.push(vec![(cx - 0.35 * slot, b.q1), (cx + 0.35 * slot, b.q1)]);
                    polys.push(vec![(cx - 0.35 * slot, b.q3), (cx + 0.35 * slot, b.q3)]);
                }
            }
        }
        let labels: Vec<&str> =
            c.hlines.iter().map(|h| h.label.as_str()).chain(c.groups.iter().map(|g| g.label.as_str())).collect();
        let pos = auto_legend(&polys, xr, yr, &labels, plot_pixels(size));
        legend_box(&mut chart, pos, figure)
    })?;
    Ok((svg, clamp))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_labels() {
        let s = Scale::Log10 { floor: 1e-16 };
        assert_eq!(s.label(2.0), "100");
        assert_eq!(s.label(-3.0), "0.001");
        assert_eq!(s.label(-16.0), "1e-16");
        assert_eq!(Scale::Log2 { floor: 1.0 }.label(3.0), "8");
        assert_eq!(fmt_tick(0.30000000000000004), "0.3");
    }

    #[test]
    fn ranges_are_drawable() {
        assert_eq!(axis_range([5.0, 5.0].into_iter(), &Axis::linear("a")), (4.5, 5.5));
        assert_eq!(axis_range(std::iter::empty(), &Axis::linear("a")), (0.0, 1.0));
        let (a, b) = axis_range([-1.0, 2.0].into_iter(), &Axis::log10("a", 1e-3));
        assert!((a + 1.12).abs() < 1e-12 && (b - 2.12).abs() < 1e-12);
        // a single value on a log axis spans half a decade
        let (a, b) = axis_range([1.0].into_iter(), &Axis::log10("a", 1e-3));
        assert!((b - a - 0.5).abs() < 1e-12);
    }

    #[test]
    fn ticks() {
        let close = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
        // linear: 0..10 in steps of 2 (1-2-2.5-5 with about 8 intervals -> 2), minors at 0.5
        let t = Ticked::new(Scale::Linear, (-0.3, 10.2));
        assert!(close(&t.major, &[0.0, 2.0, 4.0, 6.0, 8.0, 10.0]), "{:?}", t.major);
        assert_eq!(t.minor.len(), 21 - 6);
        // log10 over 5 decades: majors at decades, minors at 2..9
        let t = Ticked::new(Scale::Log10 { floor: 1e-9 }, (-0.1, 4.1));
        assert!(close(&t.major, &[0.0, 1.0, 2.0, 3.0, 4.0]), "{:?}", t.major);
        assert!(t.minor.iter().any(|m| (m - 2f64.log10()).abs() < 1e-12));
        // log10 over 2 decades: 1, 2, 5 per decade
        let t = Ticked::new(Scale::Log10 { floor: 1e-9 }, (0.0, 2.0));
        let want: Vec<f64> = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0].iter().map(|v: &f64| v.log10()).collect();
        assert!(close(&t.major, &want), "{:?}", t.major);
        // log10 over 30 decades: every third decade
        let t = Ticked::new(Scale::Log10 { floor: 1e-30 }, (-20.0, 10.0));
        assert!(t.major.iter().all(|m| (m.rem_euclid(3.0)).abs() < 1e-9) && t.major.len() == 10, "{:?}", t.major);
        // less than a decade: ticks of the values themselves
        let t = Ticked::new(Scale::Log10 { floor: 1e-9 }, (6f64.log10(), 13f64.log10()));
        for v in &t.major {
            let x = 10f64.powf(*v);
            assert!((x - x.round()).abs() < 1e-9, "{x}");
        }
        // log2 performance ratios
        let t = Ticked::new(Scale::Log2 { floor: 1.0 }, (0.0, 3.1));
        assert!(close(&t.major, &[0.0, 1.0, 2.0, 3.0]), "{:?}", t.major);
        assert!(Ticked::new(Scale::Linear, (f64::NAN, 1.0)).major.is_empty());
    }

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

    #[test]
    fn equal_aspect() {
        let (mut x, mut y) = ((0.0, 1.0), (0.0, 1.0));
        equalise(&mut x, &mut y, (200, 100));
        assert!(((x.1 - x.0) / 200.0 - (y.1 - y.0) / 100.0).abs() < 1e-12);
    }

    #[test]
    fn palette_is_fixed() {
        let a = Palette::new(["clarabel-socp", "mine", "newton-ls"]);
        let b = Palette::new(["newton-ls", "clarabel-socp"]);
        assert_eq!(a.color("newton-ls"), b.color("newton-ls"));
        assert_eq!(a.color("clarabel-socp"), b.color("clarabel-socp"));
        assert_ne!(a.color("mine"), a.color("newton-ls"));
        assert_eq!(a.hex("newton-ls"), "#0072b2");
    }
}
