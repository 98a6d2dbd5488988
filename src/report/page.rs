//! The index pages: index.html (self-contained apart from the SVG files it shows) and
//! index.md, with the same content: what was run and what it found, the summary tables, the
//! figures with captions, what was not drawn and why, the configuration, versions, machine.

use std::collections::BTreeMap;

use super::data::ReportInputs;
use super::figures::order;
use super::plots::Palette;
use super::stats::fmt_sig;
use super::warm::{warm_rows, CONTROL_BUDGET_US};
use super::{FigureInfo, Section, Skipped};
use crate::bench::SummaryRow;

/// The opening paragraph: one sentence per finding, generated from the records, the summary
/// and the trajectory.
pub fn findings(inputs: &ReportInputs, summary: &[SummaryRow]) -> Vec<String> {
    let mut out = Vec::new();
    let records = &inputs.records;
    let opt = &inputs.options;
    let (solvers, sets) = order(records);
    if records.is_empty() {
        out.push("No bench records were given, so there is no solver comparison.".to_string());
    } else {
        let per_set: Vec<String> = sets
            .iter()
            .map(|set| {
                let mut inst: Vec<(&str, usize)> =
                    records.iter().filter(|r| &r.set == set).map(|r| (r.instance.as_str(), r.index)).collect();
                inst.sort();
                inst.dedup();
                format!("{set} ({} instances)", inst.len())
            })
            .collect();
        out.push(format!(
            "Ran {} solver{} ({}) on {} problem set{} ({}): {} (solver, instance) results.",
            solvers.len(),
            if solvers.len() == 1 { "" } else { "s" },
            solvers.join(", "),
            sets.len(),
            if sets.len() == 1 { "" } else { "s" },
            per_set.join(", "),
            records.len()
        ));
    }

    // fastest per set
    let mut set_order: Vec<&str> = Vec::new();
    for r in summary {
        if !set_order.contains(&r.set.as_str()) {
            set_order.push(&r.set);
        }
    }
    for set in set_order {
        let rows: Vec<&SummaryRow> =
            summary.iter().filter(|r| r.set == set && r.median_solve_seconds.is_finite()).collect();
        // a solver is complete on a set when every answer is a success by the rule of the
        // performance profile (optimal; or infeasible / violated where nobody found a feasible y)
        let feasible_found = |instance: &str| {
            inputs.records.iter().any(|q| q.set == set && q.instance == instance && q.status == "optimal")
        };
        let complete_solver = |solver: &str| {
            inputs
                .records
                .iter()
                .filter(|q| q.set == set && q.solver == solver)
                .all(|q| crate::report::profile::is_success(&q.status, feasible_found(&q.instance)))
        };
        let complete: Vec<&SummaryRow> =
            rows.iter().copied().filter(|r| r.instances > 0 && complete_solver(&r.solver)).collect();
        let (mut cand, note) = if complete.is_empty() {
            (rows.clone(), " (no solver converged on every instance, so all are ranked)")
        } else {
            (complete, "")
        };
        cand.sort_by(|a, b| a.median_solve_seconds.total_cmp(&b.median_solve_seconds));
        let Some(best) = cand.first() else { continue };
        let us = |r: &SummaryRow| format!("{} us", fmt_sig(r.median_solve_seconds * 1e6));
        let reference = rows.iter().find(|r| r.solver == opt.reference_solver);
        let tail = match reference {
            Some(rf) if rf.solver != best.solver && rf.median_solve_seconds > 0.0 => format!(
                ", {}x the median of {} ({})",
                fmt_sig(best.median_solve_seconds / rf.median_solve_seconds),
                rf.solver,
                us(rf)
            ),
            Some(_) => match cand.get(1) {
                Some(next) if best.median_solve_seconds > 0.0 => format!(
                    "; the next, {}, takes {}x as long ({})",
                    next.solver,
                    fmt_sig(next.median_solve_seconds / best.median_solve_seconds),
                    us(next)
                ),
                _ => String::new(),
            },
            None => String::new(),
        };
        let faster: Vec<String> = rows
            .iter()
            .filter(|r| r.median_solve_seconds < best.median_solve_seconds && best.median_solve_seconds > 0.0)
            .map(|r| format!("{} ({}x)", r.solver, fmt_sig(r.median_solve_seconds / best.median_solve_seconds)))
            .collect();
        let mut tail = tail;
        if !faster.is_empty() {
            tail.push_str(&format!("; faster, but without an answer on every instance: {}", faster.join(", ")));
        }
        out.push(format!(
            "On {set}, {} is fastest by median solve time among the solvers that answered every instance (optimal, or infeasible/violated where no y is feasible){note}: {}{tail}.",
            best.solver,
            us(best)
        ));
    }

    // agreement of the exact solvers
    if !records.is_empty() {
        let exact: Vec<&String> = opt.exact_solvers.iter().filter(|s| solvers.contains(s)).collect();
        if exact.len() >= 2 {
            // (set, instance, index) -> [(solver, status, V)]
            type Answers<'r> = Vec<(&'r str, &'r str, f64)>;
            let mut by_inst: BTreeMap<(&str, &str, usize), Answers> = BTreeMap::new();
            for r in records.iter().filter(|r| exact.contains(&&r.solver)) {
                by_inst.entry((&r.set, &r.instance, r.index)).or_default().push((&r.solver, &r.status, r.objective));
            }
            let (mut compared, mut not_all) = (0usize, 0usize);
            let mut worst: (f64, &str, &str) = (0.0, "", "");
            for ((_, inst, _), v) in &by_inst {
                if v.len() < exact.len() || v.iter().any(|(_, st, obj)| *st != "optimal" || !obj.is_finite()) {
                    not_all += 1;
                    continue;
                }
                compared += 1;
                let best = v.iter().map(|x| x.2).fold(f64::INFINITY, f64::min);
                for (s, _, obj) in v {
                    let g = (obj - best) / best.abs().max(1.0);
                    if g > worst.0 {
                        worst = (g, s, inst);
                    }
                }
            }
            let names: Vec<&str> = exact.iter().map(|s| s.as_str()).collect();
            let rest = if not_all > 0 {
                format!(" On {not_all} instances at least one of them did not return optimal and is not compared.")
            } else {
                String::new()
            };
            if compared == 0 {
                out.push(format!(
                    "The exact solvers ({}) never all returned optimal on the same instance, so their \
                     agreement cannot be checked.",
                    names.join(", ")
                ));
            } else if worst.0 <= opt.agreement_tolerance {
                out.push(format!(
                    "The exact solvers ({}) agree on all {compared} instances where each returned optimal: worst \
                     relative difference in V {} (tolerance {}).{rest}",
                    names.join(", "),
                    fmt_sig(worst.0),
                    fmt_sig(opt.agreement_tolerance)
                ));
            } else {
                out.push(format!(
                    "The exact solvers ({}) disagree: worst relative difference in V {} ({} on {}), above the \
                     tolerance {}, over {compared} instances where each returned optimal.{rest}",
                    names.join(", "),
                    fmt_sig(worst.0),
                    worst.1,
                    worst.2,
                    fmt_sig(opt.agreement_tolerance)
                ));
            }
        } else if exact.len() == 1 {
            out.push(format!("Only one exact solver ran ({}), so there is no agreement check.", exact[0]));
        }
    }

    // statuses other than optimal
    if !records.is_empty() {
        let mut parts = Vec::new();
        for s in &solvers {
            let mine: Vec<_> = records.iter().filter(|r| &r.solver == s).collect();
            let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
            for r in mine.iter().filter(|r| r.status != "optimal") {
                *counts.entry(r.status.as_str()).or_default() += 1;
            }
            if counts.is_empty() {
                continue;
            }
            let worst_v = mine
                .iter()
                .filter(|r| r.status == "violated")
                .map(|r| r.max_violation)
                .filter(|v| v.is_finite())
                .fold(f64::NAN, f64::max);
            let list: Vec<String> = counts.iter().map(|(st, n)| format!("{n} {st}")).collect();
            let wv =
                if worst_v.is_finite() { format!(", worst violation {} N", fmt_sig(worst_v)) } else { String::new() };
            parts.push(format!("{s}: {}{wv}", list.join(", ")));
        }
        if parts.is_empty() {
            out.push("Every solve returned optimal: no violated limit, no failure.".to_string());
        } else {
            out.push(format!("Answers other than optimal: {}.", parts.join("; ")));
        }
    }

    // the controller's view
    if let Some((set, rows)) = warm_rows(records, &inputs.warm_records, &solvers) {
        let best =
            rows.iter().filter(|r| r.all_optimal()).min_by(|a, b| a.warm_median_us().total_cmp(&b.warm_median_us()));
        if let Some(b) = best {
            let fit: Vec<&str> = rows.iter().filter(|r| r.fits_budget()).map(|r| r.solver.as_str()).collect();
            out.push(format!(
                "Warm-started from tick to tick on the first {} ticks of {set}, as a controller would run it, \
                 {} is fastest among the solvers optimal on every tick: median {} us, 95th percentile {} us \
                 ({} us cold). Within a 1 kHz period ({} us) at the 95th percentile: {}.",
                b.warm_us.len(),
                b.solver,
                fmt_sig(b.warm_median_us()),
                fmt_sig(b.warm_p95_us()),
                fmt_sig(crate::bench::median(&b.cold_us)),
                fmt_sig(CONTROL_BUDGET_US),
                if fit.is_empty() { "none".to_string() } else { fit.join(", ") }
            ));
        }
    }

    // the motion
    if let Some(t) = &inputs.trajectory {
        let n = t.time_s.len();
        let span = match (t.time_s.first(), t.time_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        };
        let mut s = format!("The simulated motion covers {} s in {n} ticks", fmt_sig(span));
        if t.reference_m.len() == n && t.actual_m.len() == n && n > 0 {
            let e = t
                .reference_m
                .iter()
                .zip(&t.actual_m)
                .map(|(r, a)| 1e3 * ((r[0] - a[0]).powi(2) + (r[1] - a[1]).powi(2) + (r[2] - a[2]).powi(2)).sqrt())
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            s.push_str(&format!(": largest tracking error {} mm", fmt_sig(e)));
        }
        let tmin = t
            .tensions
            .iter()
            .flat_map(|x| x.tension_n.iter().copied())
            .filter(|v| v.is_finite())
            .fold(f64::INFINITY, f64::min);
        if tmin.is_finite() {
            s.push_str(&format!("; smallest tendon tension {} N", fmt_sig(tmin)));
            if let Some(lim) = t.tension_min_n {
                s.push_str(&format!(
                    " (t_min = {} N{})",
                    fmt_sig(lim),
                    if tmin < lim { ", violated" } else { ", respected" }
                ));
            }
        }
        let cmin = t
            .contact_margins_n
            .iter()
            .flat_map(|x| x.values.iter().copied())
            .filter(|v| v.is_finite())
            .fold(f64::INFINITY, f64::min);
        if cmin.is_finite() {
            s.push_str(&format!("; smallest contact margin {} N", fmt_sig(cmin)));
        }
        if let Some(r) = t.flexor_ratio.filter(|r| r.is_finite()) {
            s.push_str(&format!(
                "; tendons 1 and 3 carry a median {} times the mean of tendons 2 and 4-8 ({}; the \
                 paper: about an order of magnitude)",
                fmt_sig(r),
                t.tension_finger
            ));
        }
        s.push('.');
        out.push(s);
    }
    out
}

/// HTML-escape text.
pub fn escape_html(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// Make text safe inside a Markdown table cell or line (no pipes, no HTML tags, one line).
pub fn escape_md(s: &str) -> String {
    s.replace('\\', "\\\\").replace('|', "\\|").replace('<', "&lt;").replace('>', "&gt;").replace(['\n', '\r'], " ")
}

const SUMMARY_HEAD: [&str; 12] = [
    "solver",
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

/// 0 as "0", anything else with 3 significant digits in scientific notation.
fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else {
        format!("{v:.2e}")
    }
}

/// Summary rows as table cells, grouped by set in order of appearance.
fn summary_cells(summary: &[SummaryRow], reference: &str) -> Vec<(String, Vec<Vec<String>>)> {
    let mut sets: Vec<(String, Vec<Vec<String>>)> = Vec::new();
    for r in summary {
        let rf = summary.iter().find(|x| x.set == r.set && x.solver == reference);
        let ratio = match rf {
            Some(rf) if rf.median_solve_seconds > 0.0 && r.median_solve_seconds.is_finite() => {
                format!("{}x", fmt_sig(r.median_solve_seconds / rf.median_solve_seconds))
            }
            _ => "-".to_string(),
        };
        let row = vec![
            r.solver.clone(),
            r.instances.to_string(),
            r.solved.to_string(),
            r.violated.to_string(),
            r.infeasible.to_string(),
            r.failed.to_string(),
            fmt_sig(r.median_solve_seconds * 1e6),
            fmt_sig(r.p95_solve_seconds * 1e6),
            ratio,
            fmt_sig(r.median_iterations),
            sci(r.worst_gap),
            sci(r.worst_violation),
        ];
        match sets.iter_mut().find(|(s, _)| *s == r.set) {
            Some((_, rows)) => rows.push(row),
            None => sets.push((r.set.clone(), vec![row])),
        }
    }
    sets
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

fn title_of(inputs: &ReportInputs) -> String {
    if inputs.title.trim().is_empty() {
        "handforce report".to_string()
    } else {
        inputs.title.clone()
    }
}

/// index.html.
pub(crate) fn html(p: &PageContent) -> String {
    let e = escape_html;
    let title = title_of(p.inputs);
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str(&format!("<title>{}</title>\n", e(&title)));
    h.push_str(
        "<style>\nbody{font-family:sans-serif;max-width:960px;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}\n\
         table{border-collapse:collapse;margin:0.5em 0 1.5em 0;font-size:0.9em}\n\
         th,td{border:1px solid #ccc;padding:0.25em 0.6em;text-align:right}\n\
         th{background:#f2f2f2}td:first-child,th:first-child{text-align:left}\n\
         figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}\n\
         figcaption{font-size:0.9em;color:#444}.swatch{display:inline-block;width:0.8em;height:0.8em;margin-right:0.4em;border-radius:2px}\n\
         </style>\n</head>\n<body>\n",
    );
    h.push_str(&format!("<h1>{}</h1>\n", e(&title)));
    h.push_str("<h2>What was run and what it found</h2>\n<p>");
    h.push_str(&p.findings.iter().map(|s| e(s)).collect::<Vec<_>>().join(" "));
    if !p.skipped.is_empty() {
        h.push_str(&format!(
            " {} plot{} could not be drawn for lack of data (listed below).",
            p.skipped.len(),
            if p.skipped.len() == 1 { "" } else { "s" }
        ));
    }
    h.push_str("</p>\n");

    h.push_str("<h2>Summary</h2>\n");
    if p.summary.is_empty() {
        h.push_str("<p>No bench records.</p>\n");
    }
    for (set, rows) in summary_cells(p.summary, &p.inputs.options.reference_solver) {
        h.push_str(&format!("<h3>Set {}</h3>\n<table>\n<tr>", e(&set)));
        for c in SUMMARY_HEAD {
            h.push_str(&format!("<th>{}</th>", e(c)));
        }
        h.push_str("</tr>\n");
        for row in rows {
            h.push_str("<tr>");
            for (k, c) in row.iter().enumerate() {
                if k == 0 {
                    h.push_str(&format!(
                        "<td><span class=\"swatch\" style=\"background:{}\"></span>{}</td>",
                        p.palette.hex(c),
                        e(c)
                    ));
                } else {
                    h.push_str(&format!("<td>{}</td>", e(c)));
                }
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }
    h.push_str(&format!(
        "<p>Times are solve times (setup excluded), each the median of the bench's repeats; \"median vs ref\" \
         is the ratio to {}; gaps are relative to the smallest V any solver found on the instance; failed = \
         max_iterations or numerical_error.</p>\n",
        e(&p.inputs.options.reference_solver)
    ));

    let mut n = 0;
    for section in Section::ALL {
        let figs: Vec<&FigureInfo> = p.figures.iter().filter(|f| f.section == section).collect();
        let skipped: Vec<&Skipped> = p.skipped.iter().filter(|s| s.section == section).collect();
        if figs.is_empty() && skipped.is_empty() {
            continue;
        }
        h.push_str(&format!("<h2>{}</h2>\n", e(section.heading())));
        for f in figs {
            n += 1;
            h.push_str(&format!(
                "<figure id=\"{}\">\n<img src=\"{}\" alt=\"{}\" width=\"800\">\n<figcaption><b>Figure {n}. {}.</b> {}</figcaption>\n</figure>\n",
                e(f.file.trim_end_matches(".svg")),
                e(&f.file),
                e(&f.title),
                e(&f.title),
                e(&f.caption)
            ));
        }
        if !skipped.is_empty() {
            h.push_str("<p>Not drawn:</p>\n<ul>\n");
            for s in skipped {
                h.push_str(&format!("<li>{}: {}.</li>\n", e(&s.title), e(&s.reason)));
            }
            h.push_str("</ul>\n");
        }
    }

    for (name, kv) in [("Configuration", &p.inputs.configuration), ("Versions", &p.inputs.versions)] {
        h.push_str(&format!("<h2>{name}</h2>\n"));
        if kv.is_empty() {
            h.push_str("<p>Not recorded.</p>\n");
            continue;
        }
        h.push_str("<table>\n");
        for (k, v) in kv {
            h.push_str(&format!("<tr><td>{}</td><td style=\"text-align:left\">{}</td></tr>\n", e(k), e(v)));
        }
        h.push_str("</table>\n");
    }
    h.push_str("<h2>Machine</h2>\n");
    h.push_str(&format!(
        "<p>{}</p>\n",
        if p.inputs.machine.trim().is_empty() { "Not recorded.".to_string() } else { e(&p.inputs.machine) }
    ));
    h.push_str("</body>\n</html>\n");
    h
}

/// index.md, the same content as index.html.
pub(crate) fn markdown(p: &PageContent) -> String {
    let m = escape_md;
    let mut s = String::new();
    s.push_str(&format!("# {}\n\n## What was run and what it found\n\n", m(&title_of(p.inputs))));
    s.push_str(&p.findings.iter().map(|x| m(x)).collect::<Vec<_>>().join(" "));
    if !p.skipped.is_empty() {
        s.push_str(&format!(
            " {} plot{} could not be drawn for lack of data (listed below).",
            p.skipped.len(),
            if p.skipped.len() == 1 { "" } else { "s" }
        ));
    }
    s.push_str("\n\n## Summary\n\n");
    if p.summary.is_empty() {
        s.push_str("No bench records.\n\n");
    }
    for (set, rows) in summary_cells(p.summary, &p.inputs.options.reference_solver) {
        s.push_str(&format!("### Set {}\n\n| {} |\n|", m(&set), SUMMARY_HEAD.join(" | ")));
        for k in 0..SUMMARY_HEAD.len() {
            s.push_str(if k == 0 { "---|" } else { "---:|" });
        }
        s.push('\n');
        for row in rows {
            s.push_str(&format!("| {} |\n", row.iter().map(|c| m(c)).collect::<Vec<_>>().join(" | ")));
        }
        s.push('\n');
    }
    s.push_str(&format!(
        "Times are solve times (setup excluded), each the median of the bench's repeats; \"median vs ref\" is \
         the ratio to {}; gaps are relative to the smallest V any solver found on the instance; failed = \
         max_iterations or numerical_error.\n\n",
        m(&p.inputs.options.reference_solver)
    ));
    let mut n = 0;
    for section in Section::ALL {
        let figs: Vec<&FigureInfo> = p.figures.iter().filter(|f| f.section == section).collect();
        let skipped: Vec<&Skipped> = p.skipped.iter().filter(|x| x.section == section).collect();
        if figs.is_empty() && skipped.is_empty() {
            continue;
        }
        s.push_str(&format!("## {}\n\n", section.heading()));
        for f in figs {
            n += 1;
            s.push_str(&format!(
                "![{}]({})\n\n**Figure {n}. {}.** {}\n\n",
                m(&f.title),
                f.file,
                m(&f.title),
                m(&f.caption)
            ));
        }
        if !skipped.is_empty() {
            s.push_str("Not drawn:\n\n");
            for x in skipped {
                s.push_str(&format!("- {}: {}.\n", m(&x.title), m(&x.reason)));
            }
            s.push('\n');
        }
    }
    for (name, kv) in [("Configuration", &p.inputs.configuration), ("Versions", &p.inputs.versions)] {
        s.push_str(&format!("## {name}\n\n"));
        if kv.is_empty() {
            s.push_str("Not recorded.\n\n");
            continue;
        }
        s.push_str("| key | value |\n|---|---|\n");
        for (k, v) in kv {
            s.push_str(&format!("| {} | {} |\n", m(k), m(v)));
        }
        s.push('\n');
    }
    s.push_str(&format!(
        "## Machine\n\n{}\n",
        if p.inputs.machine.trim().is_empty() { "Not recorded.".to_string() } else { m(&p.inputs.machine) }
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping() {
        assert_eq!(escape_html("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
        assert_eq!(escape_md("a|b\nc <x>"), "a\\|b c &lt;x&gt;");
    }
}
