//! Grouped box plots (one box per solver within each group).

use plotters::prelude::*;

use super::axis::{axis_range, Axis, Ticked};
use super::xy::{auto_legend, draw_hlines, legend_box};
use super::*;
use crate::report::stats::{BoxStats, LogClamp};
use crate::report::ReportError;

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
