//! The motion (the paper's Figs. 3-6): the hand at a few instants, the barycenter in the
//! ellipse plane and its tracking error, the tensions of one finger, the contact margins.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::{figure, skip, FigureSet};
use crate::report::data::{Plane, TrajectoryData};
use crate::report::plots::{render_xy, series_colour, Axis, HLine, Line, XyChart};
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
    for (k, s) in t.tensions.iter().enumerate() {
        if s.tension_n.len() != n {
            return Err(bad(format!("trajectory.tensions[{k}] (tendon {})", s.tendon), s.tension_n.len()));
        }
        if s.tendon == 0 {
            return Err(ReportError::Input {
                field: format!("trajectory.tensions[{k}].tendon"),
                reason: "tendon numbers are 1-based".into(),
            });
        }
    }
    for (k, s) in t.contact_margins_n.iter().enumerate() {
        if s.values.len() != n {
            return Err(bad(format!("trajectory.contact_margins_n[{k}] ({})", s.name), s.values.len()));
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

pub(super) const T_TEN13: &str = "Tendon tensions: tendons 1 and 3 (paper Fig. 5)";

pub(super) const T_TEN_REST: &str = "Tendon tensions: tendons 2, 4-8 (paper Fig. 6)";

pub(super) const T_CONTACT: &str = "Contact margins along the motion";

pub(super) fn trajectory_figures(
    t: Option<&TrajectoryData>,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let S = Section::Trajectory;
    let Some(t) = t else {
        for title in [T_SNAP, T_PLANE, T_ERR, T_TEN13, T_TEN_REST] {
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

    // Figs. 5-6: tensions
    let finger = if t.tension_finger.is_empty() { "the plotted finger".to_string() } else { t.tension_finger.clone() };
    for (title, file, pick, paper) in
        [(T_TEN13, "fig_tensions_1_3.svg", true, "Fig. 5"), (T_TEN_REST, "fig_tensions_2_4_8.svg", false, "Fig. 6")]
    {
        let series: Vec<_> = t.tensions.iter().filter(|s| (s.tendon == 1 || s.tendon == 3) == pick).collect();
        if series.is_empty() {
            out.skipped.push(skip(S, title, "the trajectory has no tension series for these tendons"));
            continue;
        }
        // name what is shown: the paper's split (1, 3 | 2, 4-8) holds only for its numbering
        let numbers: Vec<usize> = series.iter().map(|s| s.tendon).collect();
        let title = if pick || numbers == [2, 4, 5, 6, 7, 8] {
            title.to_string()
        } else {
            let list: Vec<String> = numbers.iter().map(|n| n.to_string()).collect();
            format!("Tendon tensions: tendons {}", list.join(", "))
        };
        let like = if title.contains("paper") {
            format!("as in the paper's {paper}")
        } else {
            "numbered as in the hand file (the paper's split of Figs. 5-6 assumes its own numbering)".to_string()
        };
        let full_title = format!("{title}, {finger}");
        let mut c = XyChart::new(full_title, Axis::linear("time [s]"), Axis::linear("tension [N]").including(0.0));
        for s in &series {
            c.lines.push(Line::new(
                format!("tendon {}", s.tendon),
                series_colour(s.tendon - 1),
                time.iter().copied().zip(s.tension_n.iter().copied()).collect(),
            ));
        }
        if let Some(tmin) = t.tension_min_n {
            c.hlines.push(HLine {
                y: tmin,
                label: format!("t_min = {} N", fmt_num(tmin, Some(3))),
                color: plotters::style::BLACK,
            });
        }
        let (svg, _) = render_xy(&c, size, &title)?;
        let mut parts = Vec::new();
        for s in &series {
            let (k, v) = s
                .tension_n
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .fold((0, f64::INFINITY), |a, (k, &v)| if v < a.1 { (k, v) } else { a });
            if v.is_finite() {
                parts.push(format!(
                    "tendon {} {} N at t = {} s",
                    s.tendon,
                    fmt_num(v, Some(3)),
                    fmt_num(time[k], Some(3))
                ));
            }
        }
        let limit = match t.tension_min_n {
            Some(tmin) => {
                let below = series.iter().any(|s| s.tension_n.iter().any(|&v| v < tmin));
                format!(
                    " The dashed line is t_min = {} N; {}.",
                    fmt_num(tmin, Some(3)),
                    if below { "some tension falls below it" } else { "every tension stays at or above it" }
                )
            }
            None => String::new(),
        };
        let caption = format!(
            "Tendon tensions over the motion ({finger}), newtons, {like}. Smallest: {}.{limit}",
            parts.join("; ")
        );
        out.figures.push(figure(file, S, &title, caption, svg));
    }

    // contact margins
    if t.contact_margins_n.is_empty() {
        out.skipped.push(skip(Section::Feasibility, T_CONTACT, "the trajectory has no contact margin series"));
    } else {
        let mut c = XyChart::new(T_CONTACT, Axis::linear("time [s]"), Axis::linear("margin -sigma [N]").including(0.0));
        for (k, s) in t.contact_margins_n.iter().enumerate() {
            c.lines.push(
                Line::new(
                    s.name.clone(),
                    series_colour(k),
                    time.iter().copied().zip(s.values.iter().copied()).collect(),
                )
                .width(1),
            );
        }
        if !t.reference_margin_n.is_empty() {
            c.lines.push(
                Line::new(
                    "reference motion (best possible)",
                    plotters::style::BLACK,
                    time.iter().copied().zip(t.reference_margin_n.iter().copied()).collect(),
                )
                .width(3),
            );
        }
        c.hlines.push(HLine { y: 0.0, label: "limit (margin 0)".into(), color: plotters::style::BLACK });
        let (svg, _) = render_xy(&c, size, "contact margins")?;
        let worst = first_min(
            t.contact_margins_n
                .iter()
                .flat_map(|s| s.values.iter().enumerate().map(move |(k, &v)| (v, (k, s.name.as_str())))),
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
                " Thick black: the best distribution along the reference motion itself (any controller's \
                 best), over every limit; it first falls below zero at t = {} s{}, so from there no \
                 controller can keep every limit on this task.",
                fmt_num(time[k], Some(3)),
                limit_at(k)
            ),
            (None, Some((v, k))) => format!(
                " Thick black: the best distribution along the reference motion itself (any controller's \
                 best), over every limit; it stays positive, lowest {} N at t = {} s{}.",
                fmt_num(v, Some(3)),
                fmt_num(time[k], Some(3)),
                limit_at(k)
            ),
            (None, None) => String::new(),
        };
        let caption = format!(
            "Smallest margin -sigma of each contact and joint along the motion, newtons: positive means \
             every friction, force and torsion limit of that contact holds.{worst}{reference}"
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
