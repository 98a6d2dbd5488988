//! Throughput: instances per second of every solver with 1 and 2 threads (`bench
//! --threads`), what a batch of problems (a whole trajectory, an offline study) costs on all
//! cores.

use super::{figure, skip, FigureSet};
use crate::report::data::ReportInputs;
use crate::report::plots::{render_xy, Axis, Line, Palette, XyChart};
use crate::report::{ReportError, Section};
use handforce_problems::number::fmt_num;
use indexmap::IndexSet;

pub(super) const T_THROUGHPUT: &str = "Throughput with 1 and 2 threads";

/// Instances per second against the number of threads, one line per solver.
pub(super) fn throughput_figure(
    inputs: &ReportInputs,
    palette: &Palette,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let rows = &inputs.throughput;
    if rows.is_empty() {
        out.skipped.push(skip(Section::Solvers, T_THROUGHPUT, "no throughput measurement"));
        return Ok(());
    }
    let solvers: IndexSet<&str> = rows.iter().map(|r| r.solver.as_str()).collect();
    let set = &rows[0].set;
    let mut c = XyChart::new(
        format!("{T_THROUGHPUT}, set {set}"),
        Axis::linear("worker threads"),
        Axis::log10("instances solved per second (log scale)", 1e-3),
    );
    let mut parts = Vec::new();
    for s in &solvers {
        let mine: Vec<_> = rows.iter().filter(|r| r.solver == *s).collect();
        c.lines.push(
            Line::new(
                s.to_string(),
                palette.color(s),
                mine.iter().map(|r| (r.threads as f64, r.per_second())).collect(),
            )
            .with_markers(),
        );
        if let (Some(one), Some(last)) = (mine.iter().find(|r| r.threads == 1), mine.last()) {
            if last.threads > 1 {
                parts.push(format!(
                    "{s} {} -> {} per second on {} instances ({}x with {} threads)",
                    fmt_num(one.per_second(), Some(3)),
                    fmt_num(last.per_second(), Some(3)),
                    one.instances,
                    fmt_num(last.per_second() / one.per_second(), Some(3)),
                    last.threads
                ));
            }
        }
    }
    let (svg, _) = render_xy(&c, size, "throughput")?;
    let caption = format!(
        "Instances solved per second on the first instances of {set}, cold, one solve each, with \
         the instances handed out one at a time to whichever thread is free (one \
         set of solvers and workspaces per thread); the fastest of the measured runs. Each solver runs \
         on as many instances as one thread solves in about {} s (at least {}, at most all): a shorter \
         run measures the start and end of the threads more than the solves. {}. Ideal scaling \
         doubles the rate from 1 to 2 threads; the machine has {} logical cores.",
        crate::bench::THROUGHPUT_RUN_SECONDS,
        crate::bench::THROUGHPUT_MIN_INSTANCES,
        parts.join("; "),
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    );
    out.figures.push(figure("fig_throughput.svg", Section::Solvers, T_THROUGHPUT, caption, svg));
    Ok(())
}
