//! The motion (the paper's Figs. 3-6): the hand at a few instants, the barycenter in the
//! ellipse plane and its tracking error, the tensions and the contact margins of every
//! finger (small multiples, one panel per finger).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::{figure, skip, FigureSet};
use indexmap::{IndexMap, IndexSet};

use crate::report::data::{NamedSeries, Plane, TrajectoryData};
use crate::report::plots::{render_panels, render_xy, series_colour, Axis, HLine, Line, XyChart};
use crate::report::scene::render_snapshots;
use crate::report::stats::first_min;
use crate::report::{ReportError, Section};
use handforce_problems::number::fmt_num;

/// Check that every per-tick series of `t` has one value per tick.
pub(crate) fn validate(t: &TrajectoryData) -> Result<(), ReportError> {
    let n = t.time_s.len();
    let bad = |field: String, len: usize| ReportError::Input {
        field,
        reason: format!("has {len} entries but time_s has {n}"),
    };
    if let Some(i) = t.time_s.iter().position(|v| !v.is_finite()) {
        return Err(ReportError::Input { field: format!("trajectory.time_s[{i}]"), reason: "is not finite".into() });
    }
    for (name, v) in [("reference_m", &t.reference_m), ("actual_m", &t.actual_m)] {
        if !v.is_empty() && v.len() != n {
            return Err(bad(format!("trajectory.{name}"), v.len()));
        }
    }
    for (field, series) in [("tensions", &t.tensions), ("contact_margins_n", &t.contact_margins_n)] {
        if let Some((k, s)) = series.iter().enumerate().find(|(_, s)| s.values.len() != n) {
            return Err(bad(format!("trajectory.{field}[{k}] ({})", s.full_name()), s.values.len()));
        }
    }
    if !t.reference_margin_n.is_empty() && t.reference_margin_n.len() != n {
        return Err(bad("trajectory.reference_margin_n".into(), t.reference_margin_n.len()));
    }
    if !t.reference_limit.is_empty() && t.reference_limit.len() != t.reference_margin_n.len() {
        return Err(bad("trajectory.reference_limit".into(), t.reference_limit.len()));
    }
    if let Some(p) = &t.plane {
        let (u, v) = (Vector3::from(p.u), Vector3::from(p.v));
        if (u.norm() - 1.0).abs() > 1e-6 || (v.norm() - 1.0).abs() > 1e-6 || u.dot(&v).abs() > 1e-6 {
            return Err(ReportError::Input {
                field: "trajectory.plane".into(),
                reason: "u and v must be orthonormal".into(),
            });
        }
    }
    Ok(())
}

/// The best-fit plane of `pts`: through the centroid, spanned by the two principal axes of
/// largest spread. Orientation is fixed deterministically: v points up (z >= 0) when it has a
/// vertical component, and each axis' largest component is positive otherwise.
pub(crate) fn fit_plane(pts: &[[f64; 3]]) -> Plane {
    let finite: Vec<Vector3<f64>> =
        pts.iter().map(|p| Vector3::from(*p)).filter(|p| p.iter().all(|v| v.is_finite())).collect();
    let n = finite.len().max(1) as f64;
    let c = finite.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
    let mut cov = Matrix3::zeros();
    for p in &finite {
        let d = p - c;
        cov += d * d.transpose();
    }
    let eig = SymmetricEigen::new(cov / n);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let orient = |v: Vector3<f64>, prefer_up: bool| -> [f64; 3] {
        let k = if prefer_up && v[2].abs() > 1e-9 { 2 } else { v.iamax() };
        let v = if v[k] < 0.0 { -v } else { v };
        v.into()
    };
    let u = orient(eig.eigenvectors.column(idx[0]).into_owned(), false);
    let v = orient(eig.eigenvectors.column(idx[1]).into_owned(), true);
    Plane { origin_m: c.into(), u, v, u_label: "in-plane axis 1".into(), v_label: "in-plane axis 2".into() }
}

pub(super) fn in_plane(p: &[f64; 3], plane: &Plane) -> (f64, f64) {
    let d = Vector3::from(*p) - Vector3::from(plane.origin_m);
    (1e3 * d.dot(&Vector3::from(plane.u)), 1e3 * d.dot(&Vector3::from(plane.v)))
}

pub(super) fn dist_mm(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    1e3 * (Vector3::from(*a) - Vector3::from(*b)).norm()
}

pub(super) const T_SNAP: &str = "Hand and object at four instants (paper Fig. 3)";

pub(super) const T_PLANE: &str = "Object barycenter in the ellipse plane (paper Fig. 4)";

pub(super) const T_ERR: &str = "Tracking error of the object barycenter";

pub(super) const T_TENSIONS: &str = "Tendon tensions, one panel per finger (paper Figs. 5-6)";

pub(super) const T_CONTACT: &str = "Contact margins along the motion, one panel per finger";

/// The panels of a figure of `series` over `time`: one chart per group in the order the
/// groups first appear (titled by the group, `no_group` for the series without one), each
/// series a line labelled by its name and coloured by it (the same name has the same colour
/// in every panel), every panel with the `common` lines and the reference lines `hlines`.
fn group_panels(
    series: &[NamedSeries],
    time: &[f64],
    no_group: &str,
    y: &Axis,
    common: &[Line],
    hlines: &[HLine],
) -> Vec<XyChart> {
    let names: IndexSet<&str> = series.iter().map(|s| s.name.as_str()).collect();
    by_group(series)
        .into_iter()
        .map(|(group, members)| {
            let title = if group.is_empty() { no_group } else { group };
            let mut c = XyChart::new(title, Axis::linear("time [s]"), y.clone());
            for s in members {
                let colour = series_colour(names.get_index_of(s.name.as_str()).unwrap_or(0));
                c.lines.push(Line::new(
                    s.name.clone(),
                    colour,
                    time.iter().copied().zip(s.values.iter().copied()).collect(),
                ));
            }
            c.lines.extend(common.iter().cloned());
            c.hlines.extend(hlines.iter().cloned());
            c
        })
        .collect()
}

/// Draw `panels` as small multiples: one column of plots as wide as `size` for up to three
/// panels, two columns beyond, each panel three fifths as tall as a single plot.
pub(super) fn render_small_multiples(
    title: &str,
    panels: &[XyChart],
    size: (u32, u32),
    figure: &str,
) -> Result<String, ReportError> {
    let (cols, width) = if panels.len() <= 3 { (1, size.0) } else { (2, size.0 * 3 / 4) };
    Ok(render_panels(title, panels, cols, (width, size.1 * 3 / 5), figure)?.0)
}

/// `series` by group, the groups in order of appearance.
fn by_group(series: &[NamedSeries]) -> IndexMap<&str, Vec<&NamedSeries>> {
    let mut groups: IndexMap<&str, Vec<&NamedSeries>> = IndexMap::new();
    for s in series {
        groups.entry(s.group.as_str()).or_default().push(s);
    }
    groups
}

/// The groups of `series` in order of appearance, as text: `finger1, finger2`.
fn group_list(series: &[NamedSeries]) -> String {
    by_group(series).keys().filter(|g| !g.is_empty()).copied().collect::<Vec<_>>().join(", ")
}

pub(super) fn trajectory_figures(
    t: Option<&TrajectoryData>,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let S = Section::Trajectory;
    let Some(t) = t else {
        for title in [T_SNAP, T_PLANE, T_ERR, T_TENSIONS] {
            out.skipped.push(skip(S, title, "no trajectory was simulated for this report"));
        }
        out.skipped.push(skip(Section::Feasibility, T_CONTACT, "no trajectory was simulated for this report"));
        return Ok(());
    };
    validate(t)?;
    let time = &t.time_s;

    // Fig. 3: snapshots
    if t.snapshots.is_empty() {
        out.skipped.push(skip(S, T_SNAP, "the trajectory has no snapshots"));
    } else {
        let title = format!("Hand and object at {} instants", t.snapshots.len());
        let svg = render_snapshots(&title, &t.snapshots, t.view, "snapshots")?;
        let times: Vec<String> = t.snapshots.iter().map(|s| format!("{} s", fmt_num(s.time_s, Some(3)))).collect();
        let caption = format!(
            "The hand (phalanges as thick segments, tendons thin red) and the object (blue) with the \
             fingerpads (orange) at t = {}, as in the paper's Fig. 3. Orthographic projection seen from \
             azimuth {} deg and elevation {} deg (world z up), the same scale in every panel; the small \
             triad in the first panel shows the world axes.",
            times.join(", "),
            fmt_num(t.view.azimuth_deg, Some(3)),
            fmt_num(t.view.elevation_deg, Some(3))
        );
        out.figures.push(figure("fig_snapshots.svg", S, T_SNAP, caption, svg));
    }

    // Fig. 4: barycenter in the ellipse plane, and the tracking error
    if t.reference_m.is_empty() || t.actual_m.is_empty() {
        let reason = "the trajectory has no reference or no actual barycenter";
        out.skipped.push(skip(S, T_PLANE, reason));
        out.skipped.push(skip(S, T_ERR, reason));
    } else {
        let (plane, fitted) = match &t.plane {
            Some(p) => (p.clone(), false),
            None => (fit_plane(&t.reference_m), true),
        };
        let mut c = XyChart::new(
            T_PLANE,
            Axis::linear(format!("{} [mm]", plane.u_label)),
            Axis::linear(format!("{} [mm]", plane.v_label)),
        );
        c.equal_aspect = true;
        c.lines.push(
            Line::new(
                "reference",
                plotters::style::RGBColor(0, 80, 220),
                t.reference_m.iter().map(|p| in_plane(p, &plane)).collect(),
            )
            .dashed(),
        );
        c.lines.push(Line::new(
            "actual",
            plotters::style::RGBColor(220, 30, 30),
            t.actual_m.iter().map(|p| in_plane(p, &plane)).collect(),
        ));
        let (svg, _) = render_xy(&c, size, "trajectory plane")?;
        let off: f64 = t
            .actual_m
            .iter()
            .map(|p| {
                let d = [p[0] - plane.origin_m[0], p[1] - plane.origin_m[1], p[2] - plane.origin_m[2]];
                let nrm = [
                    plane.u[1] * plane.v[2] - plane.u[2] * plane.v[1],
                    plane.u[2] * plane.v[0] - plane.u[0] * plane.v[2],
                    plane.u[0] * plane.v[1] - plane.u[1] * plane.v[0],
                ];
                1e3 * (d[0] * nrm[0] + d[1] * nrm[1] + d[2] * nrm[2]).abs()
            })
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let caption = format!(
            "Reference (blue, dashed) and actual (red, solid) trajectory of the object barycenter, \
             projected on {}, millimetres from the plane origin, equal scales on both axes, as in the \
             paper's Fig. 4. The actual barycenter leaves the plane by at most {} mm.",
            if fitted { "the best-fit plane of the reference (its two principal axes)" } else { "the ellipse plane" },
            fmt_num(off, Some(3))
        );
        out.figures.push(figure("fig_trajectory_plane.svg", S, T_PLANE, caption, svg));

        let err: Vec<(f64, f64)> =
            time.iter().zip(t.reference_m.iter().zip(&t.actual_m)).map(|(&s, (r, a))| (s, dist_mm(r, a))).collect();
        let mut c =
            XyChart::new(T_ERR, Axis::linear("time [s]"), Axis::linear("|actual - reference| [mm]").including(0.0));
        c.lines.push(Line::new("tracking error", plotters::style::RGBColor(220, 30, 30), err.clone()));
        let (svg, _) = render_xy(&c, size, "tracking error")?;
        let e: Vec<f64> = err.iter().map(|p| p.1).filter(|v| v.is_finite()).collect();
        let max = e.iter().copied().fold(0.0, f64::max);
        let rms = if e.is_empty() { f64::NAN } else { (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt() };
        let caption = format!(
            "Distance between the actual and the reference barycenter over time: largest {} mm, RMS {} mm \
             over {} ticks.",
            fmt_num(max, Some(3)),
            fmt_num(rms, Some(3)),
            e.len()
        );
        out.figures.push(figure("fig_tracking_error.svg", S, T_ERR, caption, svg));
    }

    // Figs. 5-6: tensions, every finger
    if t.tensions.is_empty() {
        out.skipped.push(skip(S, T_TENSIONS, "the trajectory has no tension series"));
    } else {
        let tmin_line: Vec<HLine> = t
            .tension_min_n
            .iter()
            .map(|&tmin| HLine {
                y: tmin,
                label: format!("t_min = {} N", fmt_num(tmin, Some(3))),
                color: plotters::style::BLACK,
            })
            .collect();
        let y = Axis::linear("tension [N]").including(0.0);
        let panels = group_panels(&t.tensions, time, "tendons of no finger", &y, &[], &tmin_line);
        let svg = render_small_multiples(T_TENSIONS, &panels, size, "tensions")?;
        let smallest: Vec<String> = by_group(&t.tensions)
            .values()
            .filter_map(|members| {
                let at = members.iter().flat_map(|s| s.values.iter().enumerate().map(move |(k, &v)| (v, (k, *s))));
                first_min(at).map(|(v, (k, s))| {
                    format!("{} {} N at t = {} s", s.full_name(), fmt_num(v, Some(3)), fmt_num(time[k], Some(3)))
                })
            })
            .collect();
        let limit = match t.tension_min_n {
            Some(tmin) => {
                let below = t.tensions.iter().any(|s| s.values.iter().any(|&v| v < tmin));
                format!(
                    " The dashed line is t_min = {} N; {}.",
                    fmt_num(tmin, Some(3)),
                    if below { "some tension falls below it" } else { "every tension stays at or above it" }
                )
            }
            None => String::new(),
        };
        let caption = format!(
            "Tendon tensions over the motion, newtons, one panel per finger of the hand file ({}) on common \
             axes, each tendon by its name in the hand file and in the same colour wherever the name recurs \
             (the paper's Figs. 5 and 6 show one finger of its hand). Smallest per finger: {}.{limit}",
            group_list(&t.tensions),
            smallest.join("; ")
        );
        out.figures.push(figure("fig_tensions.svg", S, T_TENSIONS, caption, svg));
    }

    // contact margins, every finger
    if t.contact_margins_n.is_empty() {
        out.skipped.push(skip(Section::Feasibility, T_CONTACT, "the trajectory has no contact margin series"));
    } else {
        let reference: Vec<Line> = if t.reference_margin_n.is_empty() {
            Vec::new()
        } else {
            vec![Line::new(
                "reference (best possible)",
                plotters::style::BLACK,
                time.iter().copied().zip(t.reference_margin_n.iter().copied()).collect(),
            )
            .width(3)]
        };
        let zero = [HLine { y: 0.0, label: "limit (margin 0)".into(), color: plotters::style::BLACK }];
        let y = Axis::linear("margin -sigma [N]").including(0.0);
        let panels = group_panels(&t.contact_margins_n, time, "connections of no finger", &y, &reference, &zero);
        let svg = render_small_multiples(T_CONTACT, &panels, size, "contact margins")?;
        let worst = first_min(
            t.contact_margins_n
                .iter()
                .flat_map(|s| s.values.iter().enumerate().map(move |(k, &v)| (v, (k, s.full_name())))),
        );
        let worst = match worst {
            Some((v, (k, name))) => {
                format!(" Smallest: {} N ({name}, t = {} s).", fmt_num(v, Some(3)), fmt_num(time[k], Some(3)))
            }
            None => String::new(),
        };
        let limit_at = |k: usize| match t.reference_limit.get(k) {
            Some(name) if !name.is_empty() => format!(" ({name})"),
            _ => String::new(),
        };
        let lowest = first_min(t.reference_margin_n.iter().enumerate().map(|(k, &v)| (v, k)));
        let reference = match (t.reference_margin_n.iter().position(|&m| m < 0.0), lowest) {
            _ if t.reference_margin_n.is_empty() => String::new(),
            (Some(k), _) => format!(
                " Thick black, the same in every panel: the best distribution along the reference motion \
                 itself (any controller's best), over every limit of the hand; it first falls below zero at \
                 t = {} s{}, so from there no controller can keep every limit on this task.",
                fmt_num(time[k], Some(3)),
                limit_at(k)
            ),
            (None, Some((v, k))) => format!(
                " Thick black, the same in every panel: the best distribution along the reference motion \
                 itself (any controller's best), over every limit of the hand; it stays positive, lowest {} N \
                 at t = {} s{}.",
                fmt_num(v, Some(3)),
                fmt_num(time[k], Some(3)),
                limit_at(k)
            ),
            (None, None) => String::new(),
        };
        let caption = format!(
            "Smallest margin -sigma of each contact and joint along the motion, newtons, one panel per \
             finger of the hand file ({}) on common axes, each connection by its name in the hand file: \
             positive means every friction, force and torsion limit of that connection holds.{worst}{reference}",
            group_list(&t.contact_margins_n)
        );
        out.figures.push(figure("fig_contact_margins.svg", Section::Feasibility, T_CONTACT, caption, svg));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn plane_of_a_vertical_ellipse() {
        // ellipse in the x-z plane around (1, 2, 3)
        let pts: Vec<[f64; 3]> = (0..40)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 40.0;
                [1.0 + 0.05 * t.cos(), 2.0, 3.0 + 0.02 * t.sin()]
            })
            .collect();
        let p = fit_plane(&pts);
        for i in 0..3 {
            assert!((p.origin_m[i] - [1.0, 2.0, 3.0][i]).abs() < 1e-12);
        }
        assert!((p.u[0] - 1.0).abs() < 1e-9, "{:?}", p.u);
        assert!((p.v[2] - 1.0).abs() < 1e-9, "{:?}", p.v);
    }
}
