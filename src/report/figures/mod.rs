//! The figures of the report, by section of the index: the motion ([`trajectory`]), the
//! solver comparison ([`solvers`]) and feasibility ([`feasibility`]); what each one shows,
//! its caption, and when it is skipped.

mod budget;
mod dynamic;
mod feasibility;
mod precision;
mod solvers;
mod throughput;
mod trajectory;

use budget::budget_figure;
use dynamic::dynamic_figures;
use feasibility::feasibility_figures;
use precision::precision_figures;
use solvers::{hot_start_figure, solver_figures, warm_figure};
use throughput::throughput_figure;
use trajectory::trajectory_figures;

use indexmap::IndexSet;

use super::data::ReportInputs;
use super::plots::Palette;
use super::{FigureInfo, ReportError, Section, Skipped};
use crate::bench::BenchRecord;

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

pub(super) fn figure(file: &str, section: Section, title: &str, caption: String, svg: String) -> Figure {
    Figure { info: FigureInfo { file: file.to_string(), section, title: title.to_string(), caption }, svg }
}

pub(super) fn skip(section: Section, title: &str, reason: &str) -> Skipped {
    Skipped { section, title: title.to_string(), reason: reason.to_string() }
}

/// Solvers and sets in the order of their first record.
pub(crate) fn order<'a>(records: impl IntoIterator<Item = &'a BenchRecord>) -> (Vec<String>, Vec<String>) {
    let (mut solvers, mut sets) = (IndexSet::new(), IndexSet::new());
    for r in records {
        solvers.insert(r.solver.clone());
        sets.insert(r.set.clone());
    }
    (solvers.into_iter().collect(), sets.into_iter().collect())
}

/// A file-name-safe form of `s`.
pub(super) fn slug(s: &str) -> String {
    let t: String = s.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' }).collect();
    let t = t.trim_matches('-').to_string();
    if t.is_empty() {
        "set".to_string()
    } else {
        t
    }
}

/// The report's colours: solvers of the records in order of appearance, then those only in
/// `solver_margins`.
pub(crate) fn palette(inputs: &ReportInputs) -> Palette {
    let (solvers, _) = order(&inputs.records);
    let mut names: Vec<&str> = solvers.iter().map(String::as_str).collect();
    if let Some(m) = &inputs.solver_margins {
        names.extend(m.series.iter().map(|s| s.solver.as_str()));
    }
    Palette::new(names, &inputs.solvers)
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
    hot_start_figure(inputs, &solvers, &palette, size, &mut out)?;
    throughput_figure(inputs, &palette, size, &mut out)?;
    precision_figures(inputs, &palette, size, &mut out)?;
    feasibility_figures(inputs, &palette, size, &mut out)?;
    if let Some(d) = &inputs.dynamic {
        dynamic_figures(d, size, &mut out)?;
    }
    if let Some(d) = &inputs.budget {
        budget_figure(d, &palette, size, &mut out)?;
    }
    Ok(out)
}
