//! Every solver on a per-tick budget along the trajectory ([`crate::budget`]): the gap to V*
//! of each tick's answer, one panel per budget, one line per solver.

use super::trajectory::render_small_multiples;
use super::{figure, FigureSet};
use crate::report::data::BudgetData;
use crate::report::plots::{Axis, Line, Palette, XyChart};
use crate::report::{ReportError, Section};

const T_BUDGET: &str = "Gap to V* along the motion, every solver on a per-tick budget";

/// Smallest gap drawn on the log axis (gaps at or below it, V* met, are drawn there).
const GAP_FLOOR: f64 = 1e-12;

/// The budgets drawn: every one but the converged run (its gaps are all at the floor).
fn drawn(d: &BudgetData) -> impl Iterator<Item = &crate::report::data::BudgetRuns> {
    let converged = crate::budget::Budget::Converged.label();
    d.budgets.iter().filter(move |b| b.label != converged)
}

pub(super) fn budget_figure(
    d: &BudgetData,
    palette: &Palette,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let panels: Vec<XyChart> = drawn(d)
        .map(|b| {
            let mut c = XyChart::new(
                format!("budget: {}", b.label),
                Axis::linear("time [s]"),
                Axis::log10("(V - V*) / max(1, |V*|) [-]", GAP_FLOOR),
            );
            for s in &b.series {
                let points = d.time_s.iter().copied().zip(s.gap.iter().copied()).filter(|(_, g)| g.is_finite());
                c.lines.push(Line::new(s.solver.clone(), palette.color(&s.solver), points.collect()));
            }
            c
        })
        .collect();
    if panels.is_empty() {
        return Ok(());
    }
    let svg = render_small_multiples(T_BUDGET, &panels, size, "budget gap")?;
    let caption = format!(
        "{} consecutive ticks of {} after its first (every solver starts from its converged forces): each solve \
         starts from the forces the same solver returned at the previous tick and stops at the panel's budget (iterations of the solver's own loop, or wall clock from \
         the start of its setup); the gap is that of the answer it returned, against V* of a converged newton-ls \
         on the same tick. Gaps at or below {GAP_FLOOR:e} (V* met) are drawn at {GAP_FLOOR:e}; ticks whose y left \
         the barrier's domain (V infinite) are not drawn and are counted in the table below.",
        d.time_s.len(),
        d.set
    );
    out.figures.push(figure("fig_budget_gap.svg", Section::Dynamic, T_BUDGET, caption, svg));
    Ok(())
}
