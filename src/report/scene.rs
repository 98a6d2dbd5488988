//! The hand and the object at a few instants of the motion (the paper's Fig. 3), drawn as an
//! orthographic (axonometric) projection: segments stay segments and spheres project to
//! circles of the same radius. Items are painted far to near.

use handforce_problems::number::fmt_num;
use nalgebra::Vector3;
use plotters::prelude::*;

use super::data::{SegmentKind, Snapshot, SphereKind, ViewAngles};
use super::plots::{equalise, house_mesh, plot_err, svg_document, titled, Scale, Ticked, FONT, PANEL_TITLE_SIZE};
use super::ReportError;

/// An orthographic projection onto the screen plane of a viewer at azimuth a and elevation e
/// (world z up): screen right r = (-sin a, cos a, 0), screen up
/// u = (-sin e cos a, -sin e sin a, cos e), towards the viewer w = r x u =
/// (cos e cos a, cos e sin a, sin e).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Screen right, unit.
    pub r: Vector3<f64>,
    /// Screen up, unit.
    pub u: Vector3<f64>,
    /// Towards the viewer, unit.
    pub w: Vector3<f64>,
}

impl Projection {
    /// The projection for `view`.
    pub fn new(view: ViewAngles) -> Self {
        let (sa, ca) = view.azimuth_deg.to_radians().sin_cos();
        let (se, ce) = view.elevation_deg.to_radians().sin_cos();
        Self {
            r: Vector3::new(-sa, ca, 0.0),
            u: Vector3::new(-se * ca, -se * sa, ce),
            w: Vector3::new(ce * ca, ce * sa, se),
        }
    }
    /// Screen coordinates of `p` (same units as `p`).
    pub fn project(&self, p: &[f64; 3]) -> (f64, f64) {
        let p = Vector3::from(*p);
        (self.r.dot(&p), self.u.dot(&p))
    }
    /// Distance towards the viewer (larger is nearer).
    pub fn depth(&self, p: &[f64; 3]) -> f64 {
        self.w.dot(&Vector3::from(*p))
    }
}

enum Item {
    Segment((f64, f64), (f64, f64), SegmentKind),
    Circle((f64, f64), f64, SphereKind),
}

const LINK: RGBColor = RGBColor(55, 55, 55);
const TENDON: RGBColor = RGBColor(200, 30, 30);
const OBJECT: RGBColor = RGBColor(70, 110, 200);
const PAD: RGBColor = RGBColor(230, 159, 0);

fn finite3(p: &[f64; 3]) -> bool {
    p.iter().all(|v| v.is_finite())
}

/// The items of one snapshot in millimetres, sorted far to near.
fn items(s: &Snapshot, proj: &Projection) -> Vec<Item> {
    let mm = |p: &[f64; 3]| {
        let (x, y) = proj.project(p);
        (1e3 * x, 1e3 * y)
    };
    let mut v: Vec<(f64, Item)> = Vec::new();
    for seg in s.segments.iter().filter(|g| finite3(&g.a_m) && finite3(&g.b_m)) {
        let d = 0.5 * (proj.depth(&seg.a_m) + proj.depth(&seg.b_m));
        v.push((d, Item::Segment(mm(&seg.a_m), mm(&seg.b_m), seg.kind)));
    }
    for sp in s.spheres.iter().filter(|p| finite3(&p.center_m) && p.radius_m.is_finite() && p.radius_m >= 0.0) {
        // a sphere's near surface is radius closer than its centre
        v.push((proj.depth(&sp.center_m) + sp.radius_m, Item::Circle(mm(&sp.center_m), 1e3 * sp.radius_m, sp.kind)));
    }
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v.into_iter().map(|(_, i)| i).collect()
}

fn circle_points(c: (f64, f64), r: f64) -> Vec<(f64, f64)> {
    (0..=48)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 48.0;
            (c.0 + r * t.cos(), c.1 + r * t.sin())
        })
        .collect()
}

/// Common screen bounds (mm) of all snapshots, padded by 6 %.
fn bounds(all: &[Vec<Item>]) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let mut add = |x: f64, y: f64, r: f64| {
        x0 = x0.min(x - r);
        x1 = x1.max(x + r);
        y0 = y0.min(y - r);
        y1 = y1.max(y + r);
    };
    for it in all.iter().flatten() {
        match *it {
            Item::Segment(a, b, _) => {
                add(a.0, a.1, 0.0);
                add(b.0, b.1, 0.0);
            }
            Item::Circle(c, r, _) => add(c.0, c.1, r),
        }
    }
    if !x0.is_finite() {
        return ((-1.0, 1.0), (-1.0, 1.0));
    }
    let pad = 0.06 * (x1 - x0).max(y1 - y0).max(1e-3);
    ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad))
}

/// Render the snapshots as panels of one SVG (2 columns for up to 4, 3 beyond), all at the
/// same scale, with a legend and the world axes (x, y, z) in the first panel.
pub fn render_snapshots(
    title: &str,
    snaps: &[Snapshot],
    view: ViewAngles,
    figure: &str,
) -> Result<String, ReportError> {
    let proj = Projection::new(view);
    let all: Vec<Vec<Item>> = snaps.iter().map(|s| items(s, &proj)).collect();
    let n = snaps.len().max(1);
    let cols = if n == 1 {
        1
    } else if n <= 4 {
        2
    } else {
        3
    };
    let rows = n.div_ceil(cols);
    let size = (cols as u32 * 450, rows as u32 * 380 + 40);
    let (bx, by) = bounds(&all);
    svg_document(figure, size, |root| {
        let inner = titled(root, title, figure)?;
        let panels = inner.split_evenly((rows, cols));
        for (k, (panel, its)) in panels.iter().zip(&all).enumerate() {
            let area = panel
                .titled(&format!("t = {} s", fmt_num(snaps[k].time_s, Some(3))), (FONT, PANEL_TITLE_SIZE))
                .map_err(plot_err(figure))?;
            let (w, h) = area.dim_in_pixel();
            let (mut xr, mut yr) = (bx, by);
            equalise(&mut xr, &mut yr, (w.saturating_sub(8 * 2 + 56), h.saturating_sub(8 * 2 + 40)));
            let mut chart = ChartBuilder::on(&area)
                .margin(8)
                .x_label_area_size(40)
                .y_label_area_size(56)
                .build_cartesian_2d(Ticked::new(Scale::Linear, xr), Ticked::new(Scale::Linear, yr))
                .map_err(plot_err(figure))?;
            let fmt = |v: &f64| Scale::Linear.label(*v);
            house_mesh(&mut chart.configure_mesh(), "screen x [mm]", "screen y [mm]", true)
                .x_label_formatter(&fmt)
                .y_label_formatter(&fmt)
                .draw()
                .map_err(plot_err(figure))?;
            for it in its {
                match *it {
                    Item::Segment(a, b, kind) => {
                        let style = match kind {
                            SegmentKind::Link => LINK.stroke_width(4),
                            SegmentKind::Tendon => TENDON.stroke_width(1),
                        };
                        chart.draw_series([PathElement::new(vec![a, b], style)]).map_err(plot_err(figure))?;
                    }
                    Item::Circle(c, r, kind) => {
                        let col = match kind {
                            SphereKind::Object => OBJECT,
                            SphereKind::Fingerpad => PAD,
                        };
                        let pts = circle_points(c, r);
                        chart
                            .draw_series([Polygon::new(pts.clone(), col.mix(0.35).filled())])
                            .map_err(plot_err(figure))?;
                        chart.draw_series([PathElement::new(pts, col.stroke_width(1))]).map_err(plot_err(figure))?;
                    }
                }
            }
            if k == 0 {
                // world axes triad, lower left
                let len = 0.09 * (xr.1 - xr.0).min(yr.1 - yr.0);
                let o = (xr.0 + 0.12 * (xr.1 - xr.0), yr.0 + 0.14 * (yr.1 - yr.0));
                for (name, e) in [("x", [1.0, 0.0, 0.0]), ("y", [0.0, 1.0, 0.0]), ("z", [0.0, 0.0, 1.0])] {
                    let (dx, dy) = proj.project(&e);
                    let tip = (o.0 + len * dx, o.1 + len * dy);
                    chart
                        .draw_series([PathElement::new(vec![o, tip], BLACK.stroke_width(1))])
                        .map_err(plot_err(figure))?;
                    let at = (o.0 + 1.25 * len * dx, o.1 + 1.25 * len * dy);
                    chart.draw_series([Text::new(name, at, (FONT, 12))]).map_err(plot_err(figure))?;
                }
                let entries: [(&str, RGBColor, bool); 4] = [
                    ("phalanx", LINK, false),
                    ("tendon", TENDON, false),
                    ("object", OBJECT, true),
                    ("fingerpad", PAD, true),
                ];
                for (label, col, filled) in entries {
                    let anno =
                        chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>()).map_err(plot_err(figure))?;
                    anno.label(label).legend(move |(x, y)| -> DynElement<'static, SVGBackend, (i32, i32)> {
                        if filled {
                            Circle::new((x + 8, y), 6, col.mix(0.5).filled()).into_dyn()
                        } else {
                            PathElement::new(
                                vec![(x, y), (x + 20, y)],
                                col.stroke_width(if label == "phalanx" { 4 } else { 1 }),
                            )
                            .into_dyn()
                        }
                    });
                }
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.6))
                    .label_font((FONT, 12))
                    .draw()
                    .map_err(plot_err(figure))?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_is_orthonormal_and_right_handed() {
        let p = Projection::new(ViewAngles { azimuth_deg: 35.0, elevation_deg: 25.0 });
        for a in [&p.r, &p.u, &p.w] {
            assert!((a.norm() - 1.0).abs() < 1e-12);
        }
        assert!(p.r.dot(&p.u).abs() < 1e-12 && p.r.dot(&p.w).abs() < 1e-12 && p.u.dot(&p.w).abs() < 1e-12);
        assert!((p.r.cross(&p.u) - p.w).amax() < 1e-12);
        // looking from the front (azimuth 0, elevation 0): y to the right, z up
        let f = Projection::new(ViewAngles { azimuth_deg: 0.0, elevation_deg: 0.0 });
        assert_eq!(f.project(&[5.0, 2.0, 3.0]), (2.0, 3.0));
    }
}
