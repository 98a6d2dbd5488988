//! The index pages, index.html and index.md, with the same content: what was run and what
//! it found ([`findings`]), the summary tables, the figures with captions, what was not
//! drawn and why, every solver's settings, the configuration, versions and machine. The
//! content is built once as one document model and written out in both formats.

mod budget;
mod document;
mod findings;
mod overview;

pub use document::{escape_html, escape_md};
pub use findings::findings;

use document::{Align, Block, Cell, Document};
use handforce_problems::number::fmt_num;
use indexmap::IndexMap;

use super::data::ReportInputs;
use super::plots::Palette;
use super::{FigureInfo, Section, Skipped};
use crate::bench::SummaryRow;
use handforce_solvers::registry::SolverEntry;

const SUMMARY_HEAD: [&str; 13] = [
    "solver",
    "minimises V",
    "instances",
    "optimal",
    "violated",
    "infeasible",
    "failed",
    "median [us]",
    "p95 [us]",
    "median vs ref",
    "median iterations",
    "worst gap",
    "worst violation [N]",
];

/// Summary rows as table rows, grouped by set in order of appearance.
fn summary_rows(
    summary: &[SummaryRow],
    reference: &str,
    palette: &Palette,
    entries: &[SolverEntry],
) -> Vec<(String, Vec<Vec<Cell>>)> {
    let mut sets: IndexMap<String, Vec<Vec<Cell>>> = IndexMap::new();
    for r in summary {
        let rf = summary.iter().find(|x| x.set == r.set && x.solver == reference);
        let ratio = match rf {
            Some(rf) if rf.median_solve_seconds > 0.0 && r.median_solve_seconds.is_finite() => {
                format!("{}x", fmt_num(r.median_solve_seconds / rf.median_solve_seconds, Some(3)))
            }
            _ => "-".to_string(),
        };
        let row: Vec<Cell> = vec![
            Cell { text: r.solver.clone(), swatch: Some(palette.hex(&r.solver)) },
            match entries.iter().find(|e| e.name == r.solver) {
                Some(e) if e.exact => "yes",
                Some(_) => "no",
                None => "-",
            }
            .into(),
            r.instances.to_string().into(),
            r.optimal.to_string().into(),
            r.violated.to_string().into(),
            r.infeasible.to_string().into(),
            r.failed.to_string().into(),
            fmt_num(r.median_solve_seconds * 1e6, Some(3)).into(),
            fmt_num(r.p95_solve_seconds * 1e6, Some(3)).into(),
            ratio.into(),
            fmt_num(r.median_iterations, Some(3)).into(),
            fmt_num(r.worst_gap, Some(3)).into(),
            fmt_num(r.worst_violation, Some(3)).into(),
        ];
        sets.entry(r.set.clone()).or_default().push(row);
    }
    sets.into_iter().collect()
}

/// Everything a page shows.
pub(crate) struct PageContent<'a> {
    pub inputs: &'a ReportInputs,
    pub summary: &'a [SummaryRow],
    pub findings: &'a [String],
    pub figures: &'a [FigureInfo],
    pub skipped: &'a [Skipped],
    pub palette: &'a Palette,
}

/// A two-column text table of `(key, value)` pairs under the header `head`.
fn key_values(head: [&str; 2], kv: &[(String, String)]) -> Block {
    Block::table(&head, kv.iter().map(|(k, v)| vec![k.as_str().into(), v.as_str().into()]).collect(), Align::Text)
}

/// The page's content, in reading order.
pub(crate) fn document(p: &PageContent) -> Document {
    let inputs = p.inputs;
    let title = if inputs.title.trim().is_empty() { "handforce report".to_string() } else { inputs.title.clone() };
    let mut blocks = inputs.overview.as_ref().map_or_else(Vec::new, |o| overview::blocks(o, p.palette));
    blocks.push(Block::Heading(2, "What was run and what it found".into()));
    // what was run, then one bullet per finding: a reader scans a list, not a wall of text
    let (intro, rest) = p.findings.split_first().map_or((String::new(), &[][..]), |(f, r)| (f.clone(), r));
    let mut items = rest.to_vec();
    if !p.skipped.is_empty() {
        items.push(format!(
            "{} plot{} could not be drawn for lack of data (listed below).",
            p.skipped.len(),
            if p.skipped.len() == 1 { "" } else { "s" }
        ));
    }
    blocks.push(if items.is_empty() { Block::Paragraph(intro) } else { Block::List { intro, items } });
    let fastest = findings::fastest_per_set(inputs, p.summary);
    if !fastest.is_empty() {
        blocks.push(Block::Paragraph(
            "The fastest solver of each set by median solve time, among those that answered every instance \
             (optimal, or infeasible / violated where no y is feasible):"
                .into(),
        ));
        let rows = fastest
            .into_iter()
            .map(|f| {
                let swatch = Some(p.palette.hex(f.solver.split(" (").next().unwrap_or(&f.solver)));
                vec![
                    f.set.into(),
                    Cell { text: f.solver, swatch },
                    f.median.into(),
                    if f.versus.is_empty() { "-".into() } else { f.versus.into() },
                    if f.faster.is_empty() { "-".into() } else { f.faster.join(", ").into() },
                ]
            })
            .collect();
        let head = ["set", "fastest", "median", "compared", "faster, without an answer on every instance"];
        blocks.push(Block::table(&head, rows, Align::Text));
    }
    let matched = findings::matched_accuracy(inputs);
    if !matched.is_empty() {
        blocks.push(Block::Paragraph(format!(
            "At matched accuracy (the work-precision sweep on its first instances of each set: every answer \
             optimal and within {} of the best V), each solver at its fastest such tolerance, fastest first:",
            fmt_num(findings::MATCHED_GAP, Some(3))
        )));
        let rows = matched
            .into_iter()
            .map(|m| {
                let swatch = Some(p.palette.hex(&m.solver));
                vec![
                    m.set.into(),
                    m.instances.to_string().into(),
                    Cell { text: m.solver, swatch },
                    m.tolerance.into(),
                    m.median.into(),
                    if m.others.is_empty() { "-".into() } else { m.others.join(", ").into() },
                ]
            })
            .collect();
        let head = ["set", "instances", "fastest", "tolerance", "median", "then (x its median, tolerance)"];
        blocks.push(Block::table(&head, rows, Align::Text));
    }

    blocks.push(Block::Heading(2, "Summary".into()));
    if p.summary.is_empty() {
        blocks.push(Block::Paragraph("No bench records.".into()));
    }
    let reference = &inputs.options.reference_solver;
    for (set, rows) in summary_rows(p.summary, reference, p.palette, &inputs.solvers) {
        blocks.push(Block::Heading(3, format!("Set {set}")));
        blocks.push(Block::table(&SUMMARY_HEAD, rows, Align::Numbers));
    }
    blocks.push(Block::Paragraph(format!(
        "Times are solve times (setup excluded), each the median of the bench's repeats; \"median vs ref\" \
         is the ratio to {reference}; gaps are relative to the smallest V any solver found on the instance: for a solver \
         that minimises V its distance from min V, for the others (a QP, the max-margin problem) how much more V their \
         forces cost, not an error; failed = max_iterations or numerical_error."
    )));

    let non_optimal = findings::non_optimal(&inputs.records);
    if !non_optimal.is_empty() {
        blocks.push(Block::Heading(3, "Answers other than optimal".into()));
        blocks.push(Block::Paragraph(
            "Over every set, per solver with any: the answers by status, and the largest violation of its \
             violated ones."
                .into(),
        ));
        let rows = non_optimal
            .into_iter()
            .map(|r| {
                let swatch = Some(p.palette.hex(&r.solver));
                let counts: Vec<String> = r.counts.iter().map(|(st, n)| format!("{n} {st}")).collect();
                let worst =
                    if r.worst_violation_n.is_finite() { fmt_num(r.worst_violation_n, Some(3)) } else { "-".into() };
                vec![Cell { text: r.solver, swatch }, counts.join(", ").into(), worst.into()]
            })
            .collect();
        blocks.push(Block::table(&["solver", "answers other than optimal", "worst violation [N]"], rows, Align::Text));
    }
    let passes = findings::passes_spent(&inputs.records);
    if !passes.is_empty() {
        blocks.push(Block::Heading(3, "Solvers that run in passes".into()));
        blocks.push(Block::Paragraph(
            "Per instance: how many passes the solver ran and the interior-point iterations summed over them.".into(),
        ));
        let rows = passes
            .into_iter()
            .map(|r| {
                let swatch = Some(p.palette.hex(&r.solver));
                vec![
                    Cell { text: r.solver, swatch },
                    r.set.into(),
                    fmt_num(r.median_passes, Some(3)).into(),
                    r.most_passes.to_string().into(),
                    fmt_num(r.median_iterations, Some(3)).into(),
                ]
            })
            .collect();
        let head = ["solver", "set", "median passes", "most passes", "median iterations, all passes"];
        blocks.push(Block::table(&head, rows, Align::Text));
    }

    let mut number = 0;
    for section in Section::ALL {
        let figs: Vec<&FigureInfo> = p.figures.iter().filter(|f| f.section == section).collect();
        let skipped: Vec<&Skipped> = p.skipped.iter().filter(|s| s.section == section).collect();
        let tables = if section == Section::Dynamic {
            inputs.budget.as_ref().map_or_else(Vec::new, |d| budget::blocks(d, p.palette))
        } else {
            Vec::new()
        };
        if figs.is_empty() && skipped.is_empty() && tables.is_empty() {
            continue;
        }
        blocks.push(Block::Heading(2, section.heading().into()));
        for f in figs {
            number += 1;
            blocks.push(Block::Figure {
                file: f.file.clone(),
                number,
                title: f.title.clone(),
                caption: f.caption.clone(),
            });
        }
        blocks.extend(tables);
        if !skipped.is_empty() {
            blocks.push(Block::List {
                intro: "Not drawn:".into(),
                items: skipped.iter().map(|s| format!("{}: {}.", s.title, s.reason)).collect(),
            });
        }
    }

    blocks.extend(overview::outside_blocks(&inputs.outside_solvers));
    blocks.push(Block::Heading(2, "Solver settings".into()));
    let (ran, _) = super::figures::order(&inputs.records);
    let mut rows: Vec<Vec<Cell>> = Vec::new();
    for e in inputs.solvers.iter().filter(|e| ran.iter().any(|r| r == e.name)) {
        for (k, (name, value)) in (e.settings)().into_iter().enumerate() {
            let solver = if k == 0 {
                Cell { text: e.name.to_string(), swatch: Some(p.palette.hex(e.name)) }
            } else {
                Cell::from("")
            };
            rows.push(vec![solver, name.into(), value.into()]);
        }
    }
    if rows.is_empty() {
        blocks.push(Block::Paragraph("No registered solver ran.".into()));
    } else {
        blocks.push(Block::Paragraph(
            "Every solver ran with its default settings, the same in every set; the Newton family's tolerance is \
             its stopping test on the Newton decrement, Clarabel's are its own."
                .into(),
        ));
        blocks.push(Block::table(&["solver", "setting", "value"], rows, Align::Text));
    }

    for (name, head, kv) in [
        ("Configuration", ["what", "value"], &inputs.configuration),
        ("Versions", ["component", "version"], &inputs.versions),
    ] {
        blocks.push(Block::Heading(2, name.into()));
        if kv.is_empty() {
            blocks.push(Block::Paragraph("Not recorded.".into()));
        } else {
            blocks.push(key_values(head, kv));
        }
    }
    blocks.push(Block::Heading(2, "Machine".into()));
    blocks.push(Block::Paragraph(if inputs.machine.trim().is_empty() {
        "Not recorded.".to_string()
    } else {
        inputs.machine.clone()
    }));
    Document { title, blocks }
}
