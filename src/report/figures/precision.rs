//! Work-precision diagrams: median solve time against the accuracy reached, one line per
//! solver through its tolerances (`bench --tolerances`), per set. The standard way to compare
//! solvers that stop on different tests: a solver is better where its line lies lower at the
//! same accuracy.

use std::collections::BTreeMap;

use super::{figure, order, skip, slug, FigureSet};
use crate::bench::{median, BenchRecord};
use crate::report::data::ReportInputs;
use crate::report::plots::{render_xy, Axis, Line, Palette, XyChart};
use crate::report::{ReportError, Section};
use handforce_problems::number::fmt_num;

pub(super) const T_PRECISION_GAP: &str = "Work-precision: solve time vs gap in V";
pub(super) const T_PRECISION_MARGIN: &str = "Work-precision: solve time vs smallest margin";

/// Gaps below this are drawn at it (a gap of 0 is the best answer on the instance).
const GAP_FLOOR: f64 = 1e-14;

/// A solver's line through its tolerances: (tolerance, median gap, median margin, median
/// time in us, worst violation), loosest tolerance first.
type Points = Vec<(f64, f64, f64, f64, f64)>;

fn lines_of(records: &[&BenchRecord]) -> Points {
    let mut by: BTreeMap<u64, Vec<&BenchRecord>> = BTreeMap::new();
    for r in records {
        if let Some(t) = r.tolerance {
            by.entry(t.to_bits()).or_default().push(r);
        }
    }
    let mut out: Points = by
        .into_values()
        .map(|g| {
            let m = |f: fn(&BenchRecord) -> f64| {
                median(&g.iter().map(|r| f(r)).filter(|v| v.is_finite()).collect::<Vec<_>>())
            };
            let worst = g.iter().map(|r| r.max_violation).filter(|v| v.is_finite()).fold(0.0, f64::max);
            (g[0].tolerance.unwrap_or(f64::NAN), m(|r| r.gap), m(|r| r.min_margin), m(|r| r.solve_seconds * 1e6), worst)
        })
        .collect();
    out.sort_by(|a, b| b.0.total_cmp(&a.0));
    out
}

/// The two work-precision figures of every set in `inputs.precision_records`.
pub(super) fn precision_figures(
    inputs: &ReportInputs,
    palette: &Palette,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let records = &inputs.precision_records;
    if records.is_empty() {
        out.skipped.push(skip(Section::Solvers, T_PRECISION_GAP, "no tolerance sweep was run"));
        return Ok(());
    }
    let (solvers, sets) = order(records);
    let tolerances: Vec<String> = {
        let mut t: Vec<f64> = records.iter().filter_map(|r| r.tolerance).collect();
        t.sort_by(|a, b| b.total_cmp(a));
        t.dedup();
        t.iter().map(|&v| format!("{v:e}")).collect()
    };
    for set in &sets {
        let mine: Vec<&BenchRecord> = records.iter().filter(|r| &r.set == set).collect();
        let instances = {
            let mut n: Vec<usize> = mine.iter().map(|r| r.index).collect();
            n.sort();
            n.dedup();
            n.len()
        };
        let per_solver: Vec<(&String, Points)> = solvers
            .iter()
            .map(|s| (s, lines_of(&mine.iter().copied().filter(|r| &r.solver == s).collect::<Vec<_>>())))
            .filter(|(_, p)| !p.is_empty())
            .collect();
        // the gap figure: the solvers that minimise V (median gap below 1e-6 at their tightest
        // tolerance); the others optimise something else and their gap says nothing of accuracy
        let minimisers: Vec<&(&String, Points)> =
            per_solver.iter().filter(|(_, p)| p.last().is_some_and(|q| q.1 <= 1e-6)).collect();
        let mut gap = XyChart::new(
            format!("{T_PRECISION_GAP}, set {set}"),
            Axis::log10("median relative gap in V to the best V found (log scale)", GAP_FLOOR),
            Axis::log10("median solve time [us] (log scale)", 0.1),
        );
        let mut notes = Vec::new();
        for (s, p) in &minimisers {
            gap.lines.push(
                Line::new(s.to_string(), palette.color(s), p.iter().map(|q| (q.1.max(GAP_FLOOR), q.3)).collect())
                    .with_markers(),
            );
            if let (Some(a), Some(b)) = (p.first(), p.last()) {
                notes.push(format!(
                    "{s}: gap {} at {} us (tolerance {:e}) to {} at {} us ({:e})",
                    fmt_num(a.1, Some(3)),
                    fmt_num(a.3, Some(3)),
                    a.0,
                    fmt_num(b.1, Some(3)),
                    fmt_num(b.3, Some(3)),
                    b.0
                ));
            }
        }
        let file = format!("fig_work_precision_gap_{}.svg", slug(set));
        let (svg, clamps) = render_xy(&gap, size, &file)?;
        let left_out: Vec<&str> = per_solver
            .iter()
            .filter(|(s, _)| !minimisers.iter().any(|(m, _)| m == s))
            .map(|(s, _)| s.as_str())
            .collect();
        let caption = format!(
            "Each solver at the tolerances {} (one marker each; the loosest tolerance gives the largest gap, \
             at the right of each line), on the first {instances} instances of {set}, cold, one solve each: median relative gap \
             (V - V_best) / max(1, |V_best|), V_best the smallest V found at any tolerance by any solver, against \
             the median solve time. {}.{} {}",
            tolerances.join(", "),
            notes.join("; "),
            if left_out.is_empty() {
                String::new()
            } else {
                format!(
                    " Not drawn, because they minimise another objective (their gap stays above 1e-6 at every \
                     tolerance): {}.",
                    left_out.join(", ")
                )
            },
            clamps.note("gaps", "times")
        );
        out.figures.push(figure(&file, Section::Solvers, T_PRECISION_GAP, caption, svg));

        let mut margin = XyChart::new(
            format!("{T_PRECISION_MARGIN}, set {set}"),
            Axis::linear("median smallest margin at the answer [N]"),
            Axis::log10("median solve time [us] (log scale)", 0.1),
        );
        let mut worst = Vec::new();
        for (s, p) in &per_solver {
            margin.lines.push(
                Line::new(s.to_string(), palette.color(s), p.iter().map(|q| (q.2, q.3)).collect()).with_markers(),
            );
            let w = p.iter().map(|q| q.4).fold(0.0, f64::max);
            worst.push(format!("{s} {}", if w > 0.0 { format!("{} N", fmt_num(w, Some(3))) } else { "0".into() }));
        }
        let file = format!("fig_work_precision_margin_{}.svg", slug(set));
        let (svg, clamps) = render_xy(&margin, size, &file)?;
        let caption = format!(
            "The same sweep ({set}, tolerances {}): median smallest margin of the true limits at each answer \
             against the median solve time, every solver. Larger margins are safer: the barrier solvers keep \
             every limit well inside, clarabel-qp sits on margin kappa, osqp-qp's pyramids keep more than kappa. Worst violation of a true limit over the sweep: {}.{}",
            tolerances.join(", "),
            worst.join(", "),
            clamps.note("margins", "times")
        );
        out.figures.push(figure(&file, Section::Solvers, T_PRECISION_MARGIN, caption, svg));
    }
    Ok(())
}
