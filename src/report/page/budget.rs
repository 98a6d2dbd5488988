//! The per-tick budget table (real-time iteration, [`crate::budget`]): per solver and
//! budget, the ticks whose forces hold every limit and the median gap to V*.

use super::document::{Align, Block, Cell};
use crate::report::data::{BudgetData, BudgetSeries};
use crate::report::plots::Palette;
use handforce_problems::number::fmt_num;
use handforce_problems::stats::median;
use indexmap::IndexSet;

/// What one cell of the table says about one series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BudgetCell {
    /// Ticks whose forces hold every limit (violation 0).
    pub within: usize,
    /// Ticks.
    pub ticks: usize,
    /// Median of the finite gaps to V*; NaN when none is finite.
    pub median_gap: f64,
    /// Ticks whose V(y) is not finite (y outside the barrier's domain).
    pub off_domain: usize,
}

impl BudgetCell {
    pub(crate) fn of(s: &BudgetSeries) -> Self {
        let finite: Vec<f64> = s.gap.iter().copied().filter(|g| g.is_finite()).collect();
        Self {
            within: s.violation_n.iter().filter(|v| **v <= 0.0).count(),
            ticks: s.violation_n.len(),
            median_gap: median(&finite),
            off_domain: s.gap.len() - finite.len(),
        }
    }
}

/// Every solver that ran at any budget, in order of first appearance.
fn solvers(d: &BudgetData) -> IndexSet<&str> {
    d.budgets.iter().flat_map(|b| &b.series).map(|s| s.solver.as_str()).collect()
}

/// The table and the sentence that says how to read it; nothing without budgets.
pub(crate) fn blocks(d: &BudgetData, palette: &Palette) -> Vec<Block> {
    if d.budgets.is_empty() {
        return Vec::new();
    }
    let mut head = vec!["solver".to_string()];
    for b in &d.budgets {
        head.push(format!("{}: within limits", b.label));
        head.push(format!("{}: median gap", b.label));
    }
    let rows = solvers(d)
        .into_iter()
        .map(|solver| {
            let mut row = vec![Cell { text: solver.to_string(), swatch: Some(palette.hex(solver)) }];
            for b in &d.budgets {
                match b.series.iter().find(|s| s.solver == solver).map(BudgetCell::of) {
                    None => row.extend([Cell::from("-"), Cell::from("-")]),
                    Some(c) => {
                        row.push(format!("{}/{}", c.within, c.ticks).into());
                        let gap = if c.median_gap.is_finite() { fmt_num(c.median_gap, Some(3)) } else { "-".into() };
                        row.push(if c.off_domain > 0 { format!("{gap} ({} off)", c.off_domain) } else { gap }.into());
                    }
                }
            }
            row
        })
        .collect();
    vec![
        Block::Heading(3, "Every solver on a per-tick budget".into()),
        Block::Paragraph(format!(
            "{} consecutive ticks of {} after its first, each solve started from the forces the same solver \
             returned at the previous tick and stopped at the budget, whatever it had reached; the next tick \
             carries on from that answer (a real-time iteration scheme, open loop on the recorded motion), and \
             every solver starts from the converged forces of the first tick, as a controller that starts at \
             the optimum would. Per solver and \
             budget: the ticks whose forces hold every limit of Tables I-II, and the median gap \
             (V(y) - V*) / max(1, |V*|) over the ticks where V(y) is finite, V* from a converged newton-ls on the \
             same tick; \"k off\" counts ticks whose y left the barrier's domain (V infinite). Iterations are each \
             solver's own (a Newton step, an interior-point or ADMM iteration); the time budget is wall clock \
             from the start of the solve's setup.",
            d.time_s.len(),
            d.set
        )),
        Block::Table { head, rows, align: Align::Numbers },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_counts_ticks_within_limits_and_skips_infinite_gaps() {
        let s = BudgetSeries {
            solver: "s".into(),
            gap: vec![1e-3, f64::NAN, 3e-3, 2e-3],
            violation_n: vec![0.0, 0.5, 0.0, 0.0],
            margin_n: vec![0.1, -0.5, 0.2, 0.3],
            solve_s: vec![1e-6; 4],
            iterations: vec![1; 4],
        };
        let c = BudgetCell::of(&s);
        assert_eq!((c.within, c.ticks, c.off_domain), (3, 4, 1));
        assert_eq!(c.median_gap, 2e-3);
    }
}
