//! The overview table that opens the page ([`crate::overview`]) and the outside solvers'
//! table (versions, state, settings at each accuracy level).

use super::document::{Align, Block, Cell};
use crate::overview::{DEFAULT_JUDGED_AT, FAILURE_SECONDS, HIGH, SHIFT_SECONDS};
use crate::report::data::{OutsideSolver, Overview, OverviewCell};
use crate::report::plots::Palette;
use handforce_problems::number::fmt_num;

/// `successes/instances  sgm [median]` in microseconds, or `-` when not run.
fn cell_text(c: &Option<OverviewCell>) -> String {
    match c {
        None => "-".into(),
        Some(c) => {
            let median = if c.median_solved_seconds.is_finite() {
                fmt_num(c.median_solved_seconds * 1e6, Some(3))
            } else {
                "-".into()
            };
            format!("{}/{} {} [{}]", c.successes, c.instances, fmt_num(c.sgm_seconds * 1e6, Some(3)), median)
        }
    }
}

/// The overview's heading, table and the sentence that says how to read it.
pub(crate) fn blocks(o: &Overview, palette: &Palette) -> Vec<Block> {
    let mut head = vec!["solver".to_string(), "problem".to_string()];
    for g in &o.groups {
        head.push(format!("{g} default"));
        head.push(format!("{g} 1e-9"));
    }
    let rows = o
        .rows
        .iter()
        .map(|r| {
            let mut row =
                vec![Cell { text: r.solver.clone(), swatch: Some(palette.hex(&r.solver)) }, r.problem.as_str().into()];
            row.extend(r.cells.iter().flat_map(|[d, h]| [cell_text(d).into(), cell_text(h).into()]));
            row
        })
        .collect();
    vec![
        Block::Heading(2, "Overview".into()),
        Block::Table { head, rows, align: Align::Numbers },
        Block::Paragraph(format!(
            "Each cell: verified successes / runs, the shifted geometric mean of solve time in us (shift {} us, \
             each failure charged {} s) and [the median over the solved runs, us]. A run succeeds only when \
             handforce's evaluator of its problem says so: status optimal (claimed success, constraints hold) and \
             gap to the best objective of the built-in solvers for that problem at most {:e} (default settings) \
             or {:e} (the matched high level, the solver at tolerance 1e-9), QP row violation too (clarabel-qp: \
             status only). Instances per group: {}. Outside times are each solver's own reported solve time \
             unless the outside-solver table says wall clock.",
            fmt_num(SHIFT_SECONDS * 1e6, Some(3)),
            fmt_num(FAILURE_SECONDS, Some(3)),
            DEFAULT_JUDGED_AT,
            HIGH,
            o.instances
        )),
    ]
}

/// The outside solvers of the run, one row each, with their settings per level.
pub(crate) fn outside_blocks(solvers: &[OutsideSolver]) -> Vec<Block> {
    if solvers.is_empty() {
        return Vec::new();
    }
    let rows = solvers
        .iter()
        .map(|s| {
            let state = match &s.reason {
                Some(r) => format!("{}: {r}", s.state),
                None => s.state.clone(),
            };
            let mut row: Vec<Cell> = vec![
                s.name.as_str().into(),
                format!("{} {}", s.package, s.version.as_deref().unwrap_or("-")).into(),
                s.problem.as_str().into(),
                state.into(),
                s.time_source.as_deref().unwrap_or("-").into(),
            ];
            row.extend(s.settings.iter().map(|t| Cell::from(t.as_str())));
            row
        })
        .collect();
    let head = ["solver", "package", "problem", "state", "time", "default", "low 1e-3", "mid 1e-6", "high 1e-9"];
    vec![
        Block::Heading(2, "Outside solvers".into()),
        Block::Paragraph(
            "Every outside solver the harness (benches/outside) knows, whether it ran, and its settings at each \
             accuracy level (time: solver = its own reported solve time, setup apart; wall = wall clock round the \
             call)."
                .into(),
        ),
        Block::table(&head, rows, Align::Text),
    ]
}
