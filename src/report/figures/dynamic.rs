//! The paper's dynamic optimisation (section V): the gap `V(y) - V*` along the motion when y
//! follows the flow of eq. (32) or a budgeted solver, and the tensions those runs command
//! against the converged run's.

use super::{figure, FigureSet};
use crate::report::data::{DynamicData, DynamicRun};
use crate::report::plots::{render_xy, series_colour, Axis, Line, XyChart};
use crate::report::{ReportError, Section};
use handforce_problems::number::fmt_num;

const T_GAP: &str = "Gap V(y) - V* along the motion";
const T_TENSIONS: &str = "Flexor tensions with y by eq. (32) and on a budget, against converged";

/// Smallest gap drawn on the log axis (gaps at or below it are drawn there).
const GAP_FLOOR: f64 = 1e-12;

/// Check that every series of `d` has one value per tick.
fn validate(d: &DynamicData) -> Result<(), ReportError> {
    let n = d.time_s.len();
    for (k, r) in d.runs.iter().enumerate() {
        let bad = |field: String, len: usize| ReportError::Input {
            field,
            reason: format!("has {len} entries but time_s has {n}"),
        };
        if !r.gap.is_empty() && r.gap.len() != n {
            return Err(bad(format!("dynamic.runs[{k}].gap"), r.gap.len()));
        }
        if r.tensions_n.len() != d.tendons.len() {
            return Err(ReportError::Input {
                field: format!("dynamic.runs[{k}].tensions_n"),
                reason: format!("has {} series for {} tendons", r.tensions_n.len(), d.tendons.len()),
            });
        }
        if let Some((j, s)) = r.tensions_n.iter().enumerate().find(|(_, s)| s.len() != n) {
            return Err(bad(format!("dynamic.runs[{k}].tensions_n[{j}]"), s.len()));
        }
    }
    Ok(())
}

/// One sentence per run: tracking RMS, smallest margin, ticks within every limit.
fn run_facts(d: &DynamicData) -> String {
    let n = d.time_s.len();
    d.runs
        .iter()
        .map(|r: &DynamicRun| {
            format!(
                "{}: tracking RMS {} mm, smallest margin {} N, {} of {n} ticks within every limit",
                r.label,
                fmt_num(1e3 * r.tracking_rms_m, Some(3)),
                fmt_num(r.min_margin_n, Some(3)),
                r.within_limits_ticks
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

pub(super) fn dynamic_figures(d: &DynamicData, size: (u32, u32), out: &mut FigureSet) -> Result<(), ReportError> {
    validate(d)?;
    let section = Section::Dynamic;
    let t = &d.time_s;
    let with_gap: Vec<(usize, &DynamicRun)> = d.runs.iter().enumerate().filter(|(_, r)| !r.gap.is_empty()).collect();
    if !with_gap.is_empty() {
        let mut c = XyChart::new(T_GAP, Axis::linear("time [s]"), Axis::log10("V(y) - V* [-]", GAP_FLOOR));
        for &(k, r) in &with_gap {
            c.lines.push(Line::new(
                r.label.clone(),
                series_colour(k),
                t.iter().copied().zip(r.gap.iter().copied()).collect(),
            ));
        }
        let (svg, clamps) = render_xy(&c, size, "flow gap")?;
        let settled: Vec<String> = with_gap
            .iter()
            .map(|(_, r)| {
                let half = &r.gap[r.gap.len() / 2..];
                format!("{} {}", r.label, fmt_num(handforce_problems::stats::median(half), Some(3)))
            })
            .collect();
        let caption = format!(
            "The gap V(y(t)) - V*(t) of the y the controller applied at every tick (V of eq. 30, \
             dimensionless), V* from a converged newton-ls solved beside the loop and not fed to it. \
             y follows the flow of eq. (32) integrated with the plant (one explicit Euler step per \
             0.25 ms integration step on the tick's problem, carried to the next tick's basis E like a \
             warm start, y(0) the minimiser), or one budgeted solver run per tick. Median gap over the \
             second half of the motion (the neighbourhood the loop settles in): {}.{}",
            settled.join(", "),
            clamps.note("", "gaps")
        );
        out.figures.push(figure("fig_flow_gap.svg", section, T_GAP, caption, svg));
    }
    if !d.tendons.is_empty() && !d.runs.is_empty() {
        let mut c = XyChart::new(T_TENSIONS, Axis::linear("time [s]"), Axis::linear("tension [N]"));
        for (k, r) in d.runs.iter().enumerate() {
            for (j, (name, s)) in d.tendons.iter().zip(&r.tensions_n).enumerate() {
                let line = Line::new(
                    format!("{}: {}", r.label, name),
                    series_colour(k),
                    t.iter().copied().zip(s.iter().copied()).collect(),
                );
                c.lines.push(if j % 2 == 1 { line.dashed() } else { line });
            }
        }
        let (svg, _) = render_xy(&c, size, "flow tensions")?;
        let caption = format!(
            "Commanded tensions (N) of {} (solid, then dashed) along the motion, one colour per run. {}.",
            d.tendons.join(" and "),
            run_facts(d)
        );
        out.figures.push(figure("fig_flow_tensions.svg", section, T_TENSIONS, caption, svg));
    }
    Ok(())
}
