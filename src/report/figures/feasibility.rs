//! Feasibility: the smallest margin per solver along the trajectory.

use super::{figure, skip, FigureSet};
use crate::report::data::{ReportInputs, TickAxis};
use crate::report::plots::{render_xy, Axis, HLine, Line, Palette, XyChart};
use crate::report::{ReportError, Section};
use handforce_problems::number::fmt_num;

pub(super) const T_SOLVER_MARGIN: &str = "Smallest margin per solver along the trajectory";

pub(super) fn feasibility_figures(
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
        parts.push(format!(
            "{} min {} N, {neg} of {} ticks negative",
            s.solver,
            fmt_num(min, Some(3)),
            s.min_margin_n.len()
        ));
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
