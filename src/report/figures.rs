//! The figures of the report: what each one shows, its caption, and when it is skipped.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::data::{Plane, ReportInputs, SizeAxis, TickAxis, TrajectoryData};
use super::plots::{render_boxes, render_xy, series_colour, Axis, BoxChart, BoxGroup, HLine, Line, Palette, XyChart};
use super::profile::PerformanceProfile;
use super::scene::render_snapshots;
use super::stats::{ecdf, first_min, fmt_sig};
use super::warm::{warm_rows, CONTROL_BUDGET_US};
use super::{FigureInfo, ReportError, Section, Skipped};
use crate::bench::{median, BenchRecord};

/// A rendered figure: where it goes and its SVG text.
pub(crate) struct Figure {
    pub info: FigureInfo,
    pub svg: String,
}

/// Everything the figure builders produce, in index order.
pub(crate) struct FigureSet {
    pub figures: Vec<Figure>,
    pub skipped: Vec<Skipped>,
}

fn figure(file: &str, section: Section, title: &str, caption: String, svg: String) -> Figure {
    Figure { info: FigureInfo { file: file.to_string(), section, title: title.to_string(), caption }, svg }
}

fn skip(section: Section, title: &str, reason: &str) -> Skipped {
    Skipped { section, title: title.to_string(), reason: reason.to_string() }
}

/// Solvers and sets in the order of their first record.
pub(crate) fn order(records: &[BenchRecord]) -> (Vec<String>, Vec<String>) {
    let (mut solvers, mut sets) = (Vec::<String>::new(), Vec::<String>::new());
    for r in records {
        if !solvers.contains(&r.solver) {
            solvers.push(r.solver.clone());
        }
        if !sets.contains(&r.set) {
            sets.push(r.set.clone());
        }
    }
    (solvers, sets)
}

/// A file-name-safe form of `s`.
fn slug(s: &str) -> String {
    let t: String = s.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' }).collect();
    let t = t.trim_matches('-').to_string();
    if t.is_empty() {
        "set".to_string()
    } else {
        t
    }
}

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
        let norm = |a: &[f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let d = p.u[0] * p.v[0] + p.u[1] * p.v[1] + p.u[2] * p.v[2];
        if (norm(&p.u) - 1.0).abs() > 1e-6 || (norm(&p.v) - 1.0).abs() > 1e-6 || d.abs() > 1e-6 {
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
        pts.iter().filter(|p| p.iter().all(|v| v.is_finite())).map(|p| Vector3::new(p[0], p[1], p[2])).collect();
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
        [v[0], v[1], v[2]]
    };
    let u = orient(eig.eigenvectors.column(idx[0]).into_owned(), false);
    let v = orient(eig.eigenvectors.column(idx[1]).into_owned(), true);
    Plane { origin_m: [c[0], c[1], c[2]], u, v, u_label: "in-plane axis 1".into(), v_label: "in-plane axis 2".into() }
}

fn in_plane(p: &[f64; 3], plane: &Plane) -> (f64, f64) {
    let d = [p[0] - plane.origin_m[0], p[1] - plane.origin_m[1], p[2] - plane.origin_m[2]];
    let dot = |a: &[f64; 3]| d[0] * a[0] + d[1] * a[1] + d[2] * a[2];
    (1e3 * dot(&plane.u), 1e3 * dot(&plane.v))
}

fn dist_mm(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    1e3 * ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The report's colours: solvers of the records in order of appearance, then those only in
/// `solver_margins`.
pub(crate) fn palette(inputs: &ReportInputs) -> Palette {
    let (solvers, _) = order(&inputs.records);
    let mut names: Vec<&str> = solvers.iter().map(String::as_str).collect();
    if let Some(m) = &inputs.solver_margins {
        names.extend(m.series.iter().map(|s| s.solver.as_str()));
    }
    Palette::new(names)
}

/// Build every figure the inputs allow; the rest become [`Skipped`] entries.
pub(crate) fn build(inputs: &ReportInputs) -> Result<FigureSet, ReportError> {
    let size = inputs.options.plot_size;
    let (solvers, sets) = order(&inputs.records);
    let palette = palette(inputs);
    let mut out = FigureSet { figures: Vec::new(), skipped: Vec::new() };
    trajectory_figures(inputs.trajectory.as_ref(), size, &mut out)?;
    solver_figures(inputs, &solvers, &sets, &palette, size, &mut out)?;
    warm_figure(inputs, &solvers, &palette, size, &mut out)?;
    feasibility_figures(inputs, &palette, size, &mut out)?;
    Ok(out)
}

const T_SNAP: &str = "Hand and object at four instants (paper Fig. 3)";
const T_PLANE: &str = "Object barycenter in the ellipse plane (paper Fig. 4)";
const T_ERR: &str = "Tracking error of the object barycenter";
const T_TEN13: &str = "Tendon tensions: tendons 1 and 3 (paper Fig. 5)";
const T_TEN_REST: &str = "Tendon tensions: tendons 2, 4-8 (paper Fig. 6)";
const T_CONTACT: &str = "Contact margins along the motion";

fn trajectory_figures(t: Option<&TrajectoryData>, size: (u32, u32), out: &mut FigureSet) -> Result<(), ReportError> {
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
        let times: Vec<String> = t.snapshots.iter().map(|s| format!("{} s", fmt_sig(s.time_s))).collect();
        let caption = format!(
            "The hand (phalanges as thick segments, tendons thin red) and the object (blue) with the \
             fingerpads (orange) at t = {}, as in the paper's Fig. 3. Orthographic projection seen from \
             azimuth {} deg and elevation {} deg (world z up), the same scale in every panel; the small \
             triad in the first panel shows the world axes.",
            times.join(", "),
            fmt_sig(t.view.azimuth_deg),
            fmt_sig(t.view.elevation_deg)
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
            fmt_sig(off)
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
            fmt_sig(max),
            fmt_sig(rms),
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
                label: format!("t_min = {} N", fmt_sig(tmin)),
                color: plotters::style::BLACK,
            });
        }
        let (svg, _) = render_xy(&c, size, title)?;
        let mut parts = Vec::new();
        for s in &series {
            let (k, v) = s
                .tension_n
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .fold((0, f64::INFINITY), |a, (k, &v)| if v < a.1 { (k, v) } else { a });
            if v.is_finite() {
                parts.push(format!("tendon {} {} N at t = {} s", s.tendon, fmt_sig(v), fmt_sig(time[k])));
            }
        }
        let limit = match t.tension_min_n {
            Some(tmin) => {
                let below = series.iter().any(|s| s.tension_n.iter().any(|&v| v < tmin));
                format!(
                    " The dashed line is t_min = {} N; {}.",
                    fmt_sig(tmin),
                    if below { "some tension falls below it" } else { "every tension stays at or above it" }
                )
            }
            None => String::new(),
        };
        let caption = format!(
            "Tendon tensions over the motion ({finger}), newtons, as in the paper's {paper}. Smallest: {}.{limit}",
            parts.join("; ")
        );
        out.figures.push(figure(file, S, title, caption, svg));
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
            Some((v, (k, name))) => format!(" Smallest: {} N ({name}, t = {} s).", fmt_sig(v), fmt_sig(time[k])),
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
                fmt_sig(time[k]),
                limit_at(k)
            ),
            (None, Some((v, k))) => format!(
                " Thick black: the best distribution along the reference motion itself (any controller's \
                 best), over every limit; it stays positive, lowest {} N at t = {} s{}.",
                fmt_sig(v),
                fmt_sig(time[k]),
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

const T_WARM: &str = "Cold and warm starts along the trajectory";

/// Box plots of cold and warm solve times per solver on the warm pass's ticks.
fn warm_figure(
    inputs: &ReportInputs,
    solvers: &[String],
    palette: &Palette,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let Some((set, rows)) = warm_rows(&inputs.records, &inputs.warm_records, solvers) else {
        out.skipped.push(skip(Section::Solvers, T_WARM, "no warm-started bench records"));
        return Ok(());
    };
    let ticks = rows.iter().map(|r| r.warm_us.len()).max().unwrap_or(0);
    let c = BoxChart {
        title: format!("{T_WARM}, set {set}"),
        categories: vec!["cold start (y = 0)".into(), "warm start (previous tick)".into()],
        x_label: format!("start of each solve, {ticks} consecutive ticks"),
        y: Axis::log10("solve time [us] (log scale)", inputs.options.time_floor_s * 1e6),
        groups: rows
            .iter()
            .map(|r| BoxGroup {
                label: r.solver.clone(),
                color: palette.color(&r.solver),
                values: vec![r.cold_us.clone(), r.warm_us.clone()],
            })
            .collect(),
        hlines: vec![HLine {
            y: CONTROL_BUDGET_US,
            label: "1 kHz period (1000 us)".into(),
            color: plotters::style::BLACK,
        }],
    };
    let (svg, _) = render_boxes(&c, size, "warm starts")?;
    let per: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{} {} -> {} us ({} -> {} iterations)",
                r.solver,
                fmt_sig(median(&r.cold_us)),
                fmt_sig(r.warm_median_us()),
                fmt_sig(median(&r.cold_iterations)),
                fmt_sig(median(&r.warm_iterations))
            )
        })
        .collect();
    let within: Vec<String> = rows
        .iter()
        .filter(|r| r.fits_budget())
        .map(|r| format!("{} ({} us)", r.solver, fmt_sig(r.warm_p95_us())))
        .collect();
    let budget = if within.is_empty() {
        format!(" No solver's 95th percentile fits a 1 kHz control period ({} us).", fmt_sig(CONTROL_BUDGET_US))
    } else {
        format!(
            " Within a 1 kHz control period ({} us) at the 95th percentile, optimal on every tick: {}.",
            fmt_sig(CONTROL_BUDGET_US),
            within.join(", ")
        )
    };
    let caption = format!(
        "Solve time per tick on the first {ticks} consecutive ticks of {set}, started cold (y = 0, the \
         bench above) and warm (from the same solver's forces at the previous tick, projected on this \
         tick's basis E), microseconds on a log axis (boxes as in the iterations plot). Medians cold -> \
         warm: {}.{budget}",
        per.join(", ")
    );
    out.figures.push(figure("fig_warm_start.svg", Section::Solvers, &c.title, caption, svg));
    Ok(())
}

const T_PROFILE: &str = "Performance profile of solve time";
const T_TIME: &str = "Solve-time distribution";
const T_ITER: &str = "Iterations per solver and set";
const T_GAP: &str = "Optimality gap per solver and set";
const T_GROWTH: &str = "Cost of growth: median solve time vs problem size";

fn solver_figures(
    inputs: &ReportInputs,
    solvers: &[String],
    sets: &[String],
    palette: &Palette,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let S = Section::Solvers;
    let records = &inputs.records;
    let opt = &inputs.options;
    if records.is_empty() {
        for t in [T_PROFILE, T_TIME, T_ITER, T_GAP, T_GROWTH] {
            out.skipped.push(skip(S, t, "no bench records"));
        }
        return Ok(());
    }
    let floor_us = opt.time_floor_s * 1e6;

    // performance profile
    let prof = PerformanceProfile::from_records(records, opt.time_floor_s);
    let tau_max = (prof.max_finite_ratio() * 1.15).max(2.0);
    let mut c = XyChart::new(
        T_PROFILE,
        Axis::log2("performance ratio tau = t / t_best (log2 scale)", 1.0).with_range(1.0, tau_max),
        Axis::linear("fraction of instances rho_s(tau)").with_range(0.0, 1.05),
    );
    for (s, name) in prof.solvers.iter().enumerate() {
        c.lines.push(Line::new(name.clone(), palette.color(name), prof.curve(s, tau_max)));
    }
    let (svg, _) = render_xy(&c, size, "performance profile")?;
    let fastest: Vec<String> =
        prof.solvers.iter().enumerate().map(|(s, n)| format!("{n} {}", fmt_sig(prof.rho(s, 1.0)))).collect();
    let solved: Vec<String> =
        prof.solvers.iter().enumerate().map(|(s, n)| format!("{n} {}", fmt_sig(prof.rho(s, f64::INFINITY)))).collect();
    let caption = format!(
        "Dolan-More performance profile over all {} instances of all sets: rho_s(tau) is the fraction of \
         instances on which solver s succeeded within a factor tau of the fastest successful solver. A \
         success is status optimal, or, on an instance where no solver returned optimal, a certified \
         infeasible or the minimiser of V (violated); any other outcome counts as infinitely slow (never within tau). Fraction fastest \
         (rho at tau = 1): {}. Fraction solved (rho at tau -> infinity): {}. {} instances were solved by \
         no solver. Times below {} s are raised to it before the ratios.",
        prof.instances.len(),
        fastest.join(", "),
        solved.join(", "),
        prof.unsolved_instances(),
        fmt_sig(opt.time_floor_s)
    );
    out.figures.push(figure("fig_performance_profile.svg", S, T_PROFILE, caption, svg));

    // solve-time distributions, one plot per set
    let mut used_files: Vec<String> = Vec::new();
    for set in sets {
        let mut file = format!("fig_solve_time_{}.svg", slug(set));
        let mut k = 2;
        while used_files.contains(&file) {
            file = format!("fig_solve_time_{}_{k}.svg", slug(set));
            k += 1;
        }
        used_files.push(file.clone());
        let title = format!("{T_TIME}, set {set}");
        let mut c = XyChart::new(
            title.clone(),
            Axis::log10("solve time [us] (log scale)", floor_us),
            Axis::linear("fraction of instances solved in less").with_range(0.0, 1.05),
        );
        let mut medians = Vec::new();
        for s in solvers {
            let t: Vec<f64> =
                records.iter().filter(|r| &r.set == set && &r.solver == s).map(|r| r.solve_seconds * 1e6).collect();
            if t.is_empty() {
                continue;
            }
            medians.push(format!("{s} {} us", fmt_sig(median(&t))));
            c.lines.push(Line::new(s.clone(), palette.color(s), ecdf(&t)));
        }
        let (svg, clamps) = render_xy(&c, size, &title)?;
        let caption = format!(
            "Empirical CDF of the solve time on set {set}, every instance whatever its status, \
             microseconds on a log axis (setup excluded; each time is the median of the bench's repeats). \
             Medians: {}.{}",
            medians.join(", "),
            clamps.note("", "times").replace("  ", " ")
        );
        out.figures.push(figure(&file, S, &title, caption, svg));
    }

    // iterations and gap: grouped boxes
    let group = |f: &dyn Fn(&BenchRecord) -> f64| -> Vec<BoxGroup> {
        solvers
            .iter()
            .map(|s| BoxGroup {
                label: s.clone(),
                color: palette.color(s),
                values: sets
                    .iter()
                    .map(|set| records.iter().filter(|r| &r.set == set && &r.solver == s).map(f).collect())
                    .collect(),
            })
            .collect()
    };
    let c = BoxChart {
        title: T_ITER.into(),
        categories: sets.to_vec(),
        x_label: "problem set".into(),
        y: Axis::linear("iterations of the main loop").including(0.0),
        groups: group(&|r| r.iterations as f64),
        hlines: Vec::new(),
    };
    let (svg, _) = render_boxes(&c, size, "iterations")?;
    let caption = "Iterations of each solver's main loop per set (Newton steps, interior-point iterations): box from \
                   the first to the third quartile, thick line at the median, whiskers to the smallest and largest \
                   value. Every instance is included whatever its status."
        .to_string();
    out.figures.push(figure("fig_iterations.svg", S, T_ITER, caption, svg));

    let c = BoxChart {
        title: T_GAP.into(),
        categories: sets.to_vec(),
        x_label: "problem set".into(),
        y: Axis::log10("relative gap (V - V_best) / max(1, |V_best|) (log scale)", opt.gap_floor),
        groups: group(&|r| r.gap),
        hlines: Vec::new(),
    };
    let (svg, clamp) = render_boxes(&c, size, "gap")?;
    let caption = format!(
        "Relative gap of V at each solver's answer to the smallest V any solver found on the same \
         instance, per set, on a log axis (boxes as in the iterations plot). Gaps of 0 (the solver that \
         found V_best) and below {} are drawn at {}: {} values.{}",
        fmt_sig(opt.gap_floor),
        fmt_sig(opt.gap_floor),
        clamp.clamped,
        if clamp.dropped > 0 {
            format!(" {} answers without a finite V have no gap and are not drawn.", clamp.dropped)
        } else {
            String::new()
        }
    );
    out.figures.push(figure("fig_gap.svg", S, T_GAP, caption, svg));

    // cost of growth
    let (size_name, size_of): (&str, fn(&BenchRecord) -> usize) = match opt.growth_size {
        SizeAxis::Dim => ("e, free parameters", |r| r.dim),
        SizeAxis::Len => ("N, length of fbar", |r| r.len),
    };
    let mut c = XyChart::new(
        T_GROWTH,
        Axis::log10(format!("{size_name} (log scale)"), 0.5),
        Axis::log10("median solve time [us] (log scale)", floor_us),
    );
    let mut slopes = Vec::new();
    for s in solvers {
        let mut by: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
        for r in records.iter().filter(|r| &r.solver == s) {
            by.entry(size_of(r)).or_default().push(r.solve_seconds * 1e6);
        }
        let pts: Vec<(f64, f64)> = by.iter().map(|(&k, v)| (k as f64, median(v))).collect();
        if let Some(k) = loglog_slope(&pts, floor_us) {
            slopes.push(format!("{s} {}", fmt_sig(k)));
        }
        c.lines.push(Line::new(s.clone(), palette.color(s), pts).with_markers());
    }
    let (svg, clamps) = render_xy(&c, size, "growth")?;
    let mut sizes: Vec<String> = Vec::new();
    for set in sets {
        let v: Vec<usize> = records.iter().filter(|r| &r.set == set).map(size_of).collect();
        let (lo, hi) = (v.iter().min().copied().unwrap_or(0), v.iter().max().copied().unwrap_or(0));
        sizes.push(if lo == hi { format!("{set} {lo}") } else { format!("{set} {lo}-{hi}") });
    }
    let caption = format!(
        "Median solve time of each solver over all instances of the same size ({size_name}; per set: {}), \
         log-log. {}{}",
        sizes.join(", "),
        if slopes.is_empty() {
            "Only one size was run, so no growth rate can be fitted.".to_string()
        } else {
            format!("Least-squares slope of log time vs log size (time ~ size^k): {}.", slopes.join(", "))
        },
        clamps.note("sizes", "times")
    );
    out.figures.push(figure("fig_growth.svg", S, T_GROWTH, caption, svg));
    Ok(())
}

/// Least-squares slope of log10 y against log10 x over the points with x > 0 (y raised to
/// `floor`); `None` with fewer than two distinct sizes.
pub(crate) fn loglog_slope(pts: &[(f64, f64)], floor: f64) -> Option<f64> {
    let l: Vec<(f64, f64)> = pts
        .iter()
        .filter(|p| p.0 > 0.0 && p.0.is_finite() && p.1.is_finite())
        .map(|p| (p.0.log10(), p.1.max(floor).log10()))
        .collect();
    if l.len() < 2 {
        return None;
    }
    let n = l.len() as f64;
    let mx = l.iter().map(|p| p.0).sum::<f64>() / n;
    let my = l.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = l.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    Some(l.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / sxx)
}

const T_SOLVER_MARGIN: &str = "Smallest margin per solver along the trajectory";

fn feasibility_figures(
    inputs: &ReportInputs,
    palette: &Palette,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let S = Section::Feasibility;
    let Some(m) = inputs.solver_margins.as_ref().filter(|m| !m.series.is_empty()) else {
        out.skipped.push(skip(S, T_SOLVER_MARGIN, "no per-solver margins along a trajectory were given"));
        return Ok(());
    };
    for (k, s) in m.series.iter().enumerate() {
        if s.x.len() != s.min_margin_n.len() {
            return Err(ReportError::Input {
                field: format!("solver_margins.series[{k}] ({})", s.solver),
                reason: format!("x has {} entries, min_margin_n {}", s.x.len(), s.min_margin_n.len()),
            });
        }
    }
    let x_label = match m.x_axis {
        TickAxis::TimeS => "time [s]".to_string(),
        TickAxis::Index => format!("instance index in {}", m.set),
    };
    let mut c =
        XyChart::new(T_SOLVER_MARGIN, Axis::linear(x_label), Axis::linear("smallest margin -sigma [N]").including(0.0));
    let mut parts = Vec::new();
    for s in &m.series {
        c.lines.push(Line::new(
            s.solver.clone(),
            palette.color(&s.solver),
            s.x.iter().copied().zip(s.min_margin_n.iter().copied()).collect(),
        ));
        let min = s.min_margin_n.iter().copied().filter(|v| v.is_finite()).fold(f64::INFINITY, f64::min);
        let neg = s.min_margin_n.iter().filter(|&&v| v < 0.0).count();
        parts.push(format!("{} min {} N, {neg} of {} ticks negative", s.solver, fmt_sig(min), s.min_margin_n.len()));
    }
    c.hlines.push(HLine { y: 0.0, label: "limit (margin 0)".into(), color: plotters::style::BLACK });
    let (svg, _) = render_xy(&c, size, "solver margins")?;
    let caption = format!(
        "Smallest constraint margin -sigma (friction, force and tendon limits; newtons) at each solver's \
         answer, tick by tick along {}: below zero a true limit is violated. {}.",
        m.set,
        parts.join("; ")
    );
    out.figures.push(figure("fig_margin_trajectory.svg", S, T_SOLVER_MARGIN, caption, svg));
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

    #[test]
    fn slope_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [2.0, 4.0, 8.0, 16.0].iter().map(|&x: &f64| (x, 3.0 * x.powf(1.5))).collect();
        assert!((loglog_slope(&pts, 1e-9).unwrap() - 1.5).abs() < 1e-12);
        assert!(loglog_slope(&pts[..1], 1e-9).is_none());
    }
}
