//! The solver comparison: performance profiles, solve-time distributions, iterations,
//! optimality gaps, the cost of growth, and cold against warm starts.

use std::collections::BTreeMap;

use super::{figure, skip, slug, FigureSet};
use crate::bench::{median, percentile, BenchRecord};
use crate::report::data::{ReportInputs, SizeAxis};
use crate::report::plots::{render_boxes, render_xy, Axis, BoxChart, BoxGroup, HLine, Line, Palette, XyChart};
use crate::report::profile::PerformanceProfile;
use crate::report::stats::ecdf;
use crate::report::warm::{hot_rows, warm_rows, CONTROL_BUDGET_US};
use crate::report::{ReportError, Section};
use crate::sets::scale::is_scale_set;
use handforce_problems::number::fmt_num;

pub(super) const T_WARM: &str = "Cold and warm starts along the trajectory";

/// Box plots of cold and warm solve times per solver on the warm pass's ticks.
pub(super) fn warm_figure(
    inputs: &ReportInputs,
    solvers: &[String],
    palette: &Palette,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let Some((set, rows)) = warm_rows(&inputs.records, &inputs.warm_records, solvers) else {
        out.skipped.push(skip(Section::Solvers, T_WARM, "no warm-started bench records"));
        return Ok(());
    };
    let ticks = rows.iter().map(|r| r.warm_us.len()).max().unwrap_or(0);
    let c = BoxChart {
        title: format!("{T_WARM}, set {set}"),
        categories: vec![
            "cold start (no start given)".into(),
            "warm start (predicted from the previous ticks)".into(),
            "warm, with the work after the answer".into(),
        ],
        x_label: format!("start of each solve, {ticks} consecutive ticks"),
        y: Axis::log10("solve time [us] (log scale)", inputs.options.time_floor_s * 1e6),
        groups: rows
            .iter()
            .map(|r| BoxGroup {
                label: r.solver.clone(),
                color: palette.color(&r.solver),
                values: vec![r.cold_us.clone(), r.warm_us.clone(), r.warm_work_us()],
            })
            .collect(),
        hlines: vec![HLine {
            y: CONTROL_BUDGET_US,
            label: "1 kHz period (1000 us)".into(),
            color: plotters::style::BLACK,
        }],
    };
    let (svg, _) = render_boxes(&c, size, "warm starts")?;
    let per: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{} {} -> {} us, 99th percentile {} us ({} -> {} iterations)",
                r.solver,
                fmt_num(median(&r.cold_us), Some(3)),
                fmt_num(r.warm_median_us(), Some(3)),
                fmt_num(r.warm_p99_us(), Some(3)),
                fmt_num(median(&r.cold_iterations), Some(3)),
                fmt_num(median(&r.warm_iterations), Some(3))
            )
        })
        .collect();
    let after: Vec<String> = rows
        .iter()
        .filter(|r| r.ticks_with_after() > 0)
        .map(|r| {
            format!(
                "{} on {} of {} ticks (a tick's whole work: mean {} us, 99th percentile {} us)",
                r.solver,
                r.ticks_with_after(),
                r.warm_us.len(),
                fmt_num(r.warm_work_mean_us(), Some(3)),
                fmt_num(percentile(&r.warm_work_us(), 99.0), Some(3))
            )
        })
        .collect();
    let after = if after.is_empty() {
        " No solver did work after its answers.".to_string()
    } else {
        format!(
            " Work after the answer (the third box: what prepares the next tick, run once the command is out, \
             so not in the answer's latency but in the tick's budget; the Newton solvers' evaluation of H for \
             their kept factor): {}.",
            after.join(", ")
        )
    };
    let within: Vec<String> = rows
        .iter()
        .filter(|r| r.fits_budget())
        .map(|r| format!("{} ({} us)", r.solver, fmt_num(r.warm_p95_us(), Some(3))))
        .collect();
    let budget = if within.is_empty() {
        format!(
            " No solver's 95th percentile fits a 1 kHz control period ({} us).",
            fmt_num(CONTROL_BUDGET_US, Some(3))
        )
    } else {
        format!(
            " Within a 1 kHz control period ({} us) at the 95th percentile, optimal on every tick: {}.",
            fmt_num(CONTROL_BUDGET_US, Some(3)),
            within.join(", ")
        )
    };
    let caption = format!(
        "Solve time per tick on the first {ticks} consecutive ticks of {set}, started cold (no start: each \
         solver's own cold start, the bench above; the Newton solvers' is the middle of the \
         limits) and warm (from the prediction 3 f[k-1] - 3 f[k-2] + f[k-3] of the same solver's \
         forces at the three previous ticks, 2 f[k-1] - f[k-2] at the third, the previous tick's alone at the second, projected on this tick's basis E), microseconds on a log axis (boxes as in the iterations plot). Medians cold -> \
         warm: {}.{after}{budget}",
        per.join(", ")
    );
    out.figures.push(figure("fig_warm_start.svg", Section::Solvers, &c.title, caption, svg));
    Ok(())
}

pub(super) const T_HOT: &str = "Warm against a hot-started outside QP solver along the trajectory";

/// The warm pass's solvers optimal on every tick against the outside solvers of a hot-start
/// file ([`ReportInputs::hot_records`]), cold and from the previous tick, on the ticks both
/// solved; each outside solver by its own clock.
pub(super) fn hot_start_figure(
    inputs: &ReportInputs,
    solvers: &[String],
    palette: &Palette,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let hot = hot_rows(&inputs.hot_records);
    let Some(first) = hot.first() else {
        out.skipped.push(skip(Section::Solvers, T_HOT, "no hot-start answers (benches/outside/run.sh writes them)"));
        return Ok(());
    };
    let mine: Vec<(String, Vec<f64>, Vec<f64>)> = warm_rows(&inputs.records, &inputs.warm_records, solvers)
        .map(|(_, rows)| rows)
        .unwrap_or_default()
        .into_iter()
        .filter(|r| r.all_optimal())
        .map(|r| {
            let warm = first.times_on(&inputs.warm_records, &r.solver);
            (r.solver.clone(), first.times_on(&inputs.records, &r.solver), warm)
        })
        .filter(|(_, _, warm)| !warm.is_empty())
        .collect();
    let mut groups: Vec<BoxGroup> = hot
        .iter()
        .map(|h| BoxGroup {
            label: h.solver.clone(),
            color: palette.color(&h.solver),
            values: vec![h.cold_us.clone(), h.hot_us.clone()],
        })
        .collect();
    groups.extend(mine.iter().map(|(s, cold, warm)| BoxGroup {
        label: s.clone(),
        color: palette.color(s),
        values: vec![cold.clone(), warm.clone()],
    }));
    let c = BoxChart {
        title: format!("{T_HOT}, set {}", first.set),
        categories: vec!["cold (no start)".into(), "from the previous tick (warm, hot-started)".into()],
        x_label: format!("start of each solve, the first {} consecutive ticks", first.instances.len()),
        y: Axis::log10("solve time [us] (log scale)", inputs.options.time_floor_s * 1e6),
        groups,
        hlines: Vec::new(),
    };
    let (svg, _) = render_boxes(&c, size, "hot starts")?;
    let us = |v: &[f64]| fmt_num(median(v), Some(3));
    let outside: Vec<String> = hot
        .iter()
        .map(|h| {
            format!(
                "{} cold {} us ({} of {} judged optimal), hot-started {} us, 99th percentile {} us ({} of {} optimal)",
                h.solver,
                us(&h.cold_us),
                h.cold_optimal,
                h.cold_us.len(),
                us(&h.hot_us),
                fmt_num(percentile(&h.hot_us, 99.0), Some(3)),
                h.hot_optimal,
                h.hot_us.len()
            )
        })
        .collect();
    let theirs = median(&first.hot_us);
    let ours: Vec<String> = mine
        .iter()
        .map(|(s, cold, warm)| {
            let ratio = if theirs > 0.0 {
                format!(", {}x {}'s hot median", fmt_num(median(warm) / theirs, Some(3)), first.solver)
            } else {
                String::new()
            };
            format!(
                "{s} warm {} us, 99th percentile {} us, on {} ticks{ratio} (cold {} us on the {} of them the bench \
                 above solved)",
                us(warm),
                fmt_num(percentile(warm, 99.0), Some(3)),
                warm.len(),
                us(cold),
                cold.len()
            )
        })
        .collect();
    let caption = format!(
        "Solve time per tick from the previous tick's answer, against outside solvers started cold and hot \
         (from the previous tick's active set) on the same ticks, microseconds on a log axis (boxes as in the \
         iterations plot). The outside solvers' answers come from another process (benches/outside/hot_start.py, \
         on this machine), timed by each solver's own clock without its setup (building its data each tick), and \
         judged by the same evaluator as every answer; they solve the QP with inscribed friction pyramids, whose \
         answers hold every limit but cost more V. Medians: {}. The warm pass of this run on the same ticks: {}.",
        outside.join("; "),
        if ours.is_empty() { "none optimal on every tick".to_string() } else { ours.join("; ") }
    );
    out.figures.push(figure("fig_hot_start.svg", Section::Solvers, &c.title, caption, svg));
    Ok(())
}

pub(super) const T_PROFILE: &str = "Performance profile of solve time";

pub(super) const T_TIME: &str = "Solve-time distribution";

pub(super) const T_ITER: &str = "Iterations per solver and set";

pub(super) const T_GAP: &str = "Optimality gap per solver and set";

pub(super) const T_GROWTH: &str = "Cost of growth: median solve time vs problem size";
pub(super) const T_GROWTH_ITER: &str = "Cost of growth: median iterations vs problem size";
pub(super) const T_GROWTH_TERMS: &str = "Cost of growth: median solve time vs barrier terms";

pub(super) fn solver_figures(
    inputs: &ReportInputs,
    solvers: &[String],
    sets: &[String],
    palette: &Palette,
    size: (u32, u32),
    out: &mut FigureSet,
) -> Result<(), ReportError> {
    let S = Section::Solvers;
    let records = &inputs.records;
    let opt = &inputs.options;
    if records.is_empty() {
        for t in [T_PROFILE, T_TIME, T_ITER, T_GAP, T_GROWTH, T_GROWTH_ITER, T_GROWTH_TERMS] {
            out.skipped.push(skip(S, t, "no bench records"));
        }
        return Ok(());
    }
    let floor_us = opt.time_floor_s * 1e6;

    // performance profile
    let prof = PerformanceProfile::from_records(records, opt.time_floor_s);
    let tau_max = (prof.max_finite_ratio() * 1.15).max(2.0);
    let mut c = XyChart::new(
        T_PROFILE,
        Axis::log2("performance ratio tau = t / t_best (log2 scale)", 1.0).with_range(1.0, tau_max),
        Axis::linear("fraction of instances rho_s(tau)").with_range(0.0, 1.05),
    );
    for (s, name) in prof.solvers.iter().enumerate() {
        c.lines.push(Line::new(name.clone(), palette.color(name), prof.curve(s, tau_max)));
    }
    let (svg, _) = render_xy(&c, size, "performance profile")?;
    let fastest: Vec<String> =
        prof.solvers.iter().enumerate().map(|(s, n)| format!("{n} {}", fmt_num(prof.rho(s, 1.0), Some(3)))).collect();
    let solved: Vec<String> = prof
        .solvers
        .iter()
        .enumerate()
        .map(|(s, n)| format!("{n} {}", fmt_num(prof.rho(s, f64::INFINITY), Some(3))))
        .collect();
    let caption = format!(
        "Dolan-More performance profile over all {} instances of all sets: rho_s(tau) is the fraction of \
         instances on which solver s succeeded within a factor tau of the fastest successful solver. A \
         success is status optimal, or, on an instance where no solver returned optimal, a certified \
         infeasible or the minimiser of V (violated); any other outcome counts as infinitely slow (never within tau). Fraction fastest \
         (rho at tau = 1): {}. Fraction solved (rho at tau -> infinity): {}. {} instances were solved by \
         no solver. Times below {} s are raised to it before the ratios.",
        prof.instances.len(),
        fastest.join(", "),
        solved.join(", "),
        prof.unsolved_instances(),
        fmt_num(opt.time_floor_s, Some(3))
    );
    out.figures.push(figure("fig_performance_profile.svg", S, T_PROFILE, caption, svg));

    // solve-time distributions, one plot per set (not the scale sets: the growth figures
    // summarise them, six more plots would crowd the page)
    let mut used_files: Vec<String> = Vec::new();
    for set in sets.iter().filter(|s| !is_scale_set(s)) {
        let mut file = format!("fig_solve_time_{}.svg", slug(set));
        let mut k = 2;
        while used_files.contains(&file) {
            file = format!("fig_solve_time_{}_{k}.svg", slug(set));
            k += 1;
        }
        used_files.push(file.clone());
        let title = format!("{T_TIME}, set {set}");
        let mut c = XyChart::new(
            title.clone(),
            Axis::log10("solve time [us] (log scale)", floor_us),
            Axis::linear("fraction of instances solved in less").with_range(0.0, 1.05),
        );
        let mut medians = Vec::new();
        for s in solvers {
            let t: Vec<f64> =
                records.iter().filter(|r| &r.set == set && &r.solver == s).map(|r| r.solve_seconds * 1e6).collect();
            if t.is_empty() {
                continue;
            }
            medians.push(format!("{s} {} us", fmt_num(median(&t), Some(3))));
            c.lines.push(Line::new(s.clone(), palette.color(s), ecdf(&t)));
        }
        let (svg, clamps) = render_xy(&c, size, &title)?;
        let caption = format!(
            "Empirical CDF of the solve time on set {set}, every instance whatever its status, \
             microseconds on a log axis (setup excluded; each time is the median of the bench's repeats). \
             Medians: {}.{}",
            medians.join(", "),
            clamps.note("", "times").replace("  ", " ")
        );
        out.figures.push(figure(&file, S, &title, caption, svg));
    }

    // iterations and gap: grouped boxes
    let group = |f: &dyn Fn(&BenchRecord) -> f64| -> Vec<BoxGroup> {
        solvers
            .iter()
            .map(|s| BoxGroup {
                label: s.clone(),
                color: palette.color(s),
                values: sets
                    .iter()
                    .map(|set| records.iter().filter(|r| &r.set == set && &r.solver == s).map(f).collect())
                    .collect(),
            })
            .collect()
    };
    let c = BoxChart {
        title: T_ITER.into(),
        categories: sets.to_vec(),
        x_label: "problem set".into(),
        y: Axis::linear("iterations of the main loop").including(0.0),
        groups: group(&|r| r.iterations as f64),
        hlines: Vec::new(),
    };
    let (svg, _) = render_boxes(&c, size, "iterations")?;
    let caption = "Iterations of each solver's main loop per set (Newton steps, interior-point iterations): box from \
                   the first to the third quartile, thick line at the median, whiskers to the smallest and largest \
                   value. Every instance is included whatever its status."
        .to_string();
    out.figures.push(figure("fig_iterations.svg", S, T_ITER, caption, svg));

    let c = BoxChart {
        title: T_GAP.into(),
        categories: sets.to_vec(),
        x_label: "problem set".into(),
        y: Axis::log10("relative gap (V - V_best) / max(1, |V_best|) (log scale)", opt.gap_floor),
        groups: group(&|r| r.gap),
        hlines: Vec::new(),
    };
    let (svg, clamp) = render_boxes(&c, size, "gap")?;
    let caption = format!(
        "Relative gap of V at each solver's answer to the smallest V any solver found on the same \
         instance, per set, on a log axis (boxes as in the iterations plot). Gaps of 0 (the solver that \
         found V_best) and below {} are drawn at {}: {} values.{}",
        fmt_num(opt.gap_floor, Some(3)),
        fmt_num(opt.gap_floor, Some(3)),
        clamp.clamped,
        if clamp.dropped > 0 {
            format!(" {} answers without a finite V have no gap and are not drawn.", clamp.dropped)
        } else {
            String::new()
        }
    );
    out.figures.push(figure("fig_gap.svg", S, T_GAP, caption, svg));

    // cost of growth: time against e (or N), iterations against e, time against the number
    // of barrier terms; cold lines solid, warm-started ones dashed. Over the scale sets (one
    // family of hands, n fingers) when the run has any, else over every set.
    let scale: Vec<String> = sets.iter().filter(|s| is_scale_set(s)).cloned().collect();
    let (growth_sets, over): (&[String], String) = if scale.is_empty() {
        (sets, "every set".to_string())
    } else {
        (&scale, format!("the scale sets ({} to {})", scale[0], scale[scale.len() - 1]))
    };
    let in_growth = |r: &&BenchRecord| growth_sets.contains(&r.set);
    let cold_growth: Vec<BenchRecord> = records.iter().filter(in_growth).cloned().collect();
    let warm_growth: Vec<BenchRecord> = inputs.warm_records.iter().filter(in_growth).cloned().collect();
    let (size_name, size_of): (&str, fn(&BenchRecord) -> usize) = match opt.growth_size {
        SizeAxis::Dim => ("e, free parameters", |r| r.dim),
        SizeAxis::Len => ("N, length of fbar", |r| r.len),
    };
    let terms: fn(&BenchRecord) -> usize = |r| r.constraints;
    let time: fn(&BenchRecord) -> f64 = |r| r.solve_seconds * 1e6;
    let iterations: fn(&BenchRecord) -> f64 = |r| r.iterations as f64;
    let growth = [
        (T_GROWTH, "fig_growth.svg", size_name, size_of, "median solve time [us] (log scale)", time),
        (T_GROWTH_ITER, "fig_growth_iterations.svg", size_name, size_of, "median iterations (log scale)", iterations),
        (
            T_GROWTH_TERMS,
            "fig_growth_terms.svg",
            "barrier terms (3 per contact, 2 per tendon)",
            terms,
            "median solve time [us] (log scale)",
            time,
        ),
    ];
    for (title, file, x_name, x_of, y_name, y_of) in growth {
        let distinct: std::collections::BTreeSet<usize> = cold_growth.iter().map(x_of).collect();
        if distinct.len() < 2 {
            out.skipped.push(skip(S, title, "only one problem size was run: there is no growth to draw"));
            continue;
        }
        let sizes: Vec<String> = growth_sets
            .iter()
            .map(|set| {
                let v: Vec<usize> = cold_growth.iter().filter(|r| &r.set == set).map(x_of).collect();
                let (lo, hi) = (v.iter().min().copied().unwrap_or(0), v.iter().max().copied().unwrap_or(0));
                if lo == hi {
                    format!("{set} {lo}")
                } else {
                    format!("{set} {lo}-{hi}")
                }
            })
            .collect();
        let mut c = XyChart::new(
            title,
            Axis::log10(format!("{x_name} (log scale)"), 0.5),
            Axis::log10(y_name, floor_us.min(0.5)),
        );
        let mut slopes = Vec::new();
        for (mode, recs) in [("cold", cold_growth.as_slice()), ("warm", warm_growth.as_slice())] {
            for s in solvers {
                let mut by: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
                for r in recs.iter().filter(|r| &r.solver == s) {
                    by.entry(x_of(r)).or_default().push(y_of(r));
                }
                if by.is_empty() || (mode == "warm" && by.len() < 2) {
                    continue;
                }
                let pts: Vec<(f64, f64)> = by.iter().map(|(&k, v)| (k as f64, median(v))).collect();
                if let Some(k) = loglog_slope(&pts, floor_us.min(0.5)) {
                    slopes.push(format!("{s} {mode} {}", fmt_num(k, Some(3))));
                }
                let line = Line::new(format!("{s} ({mode})"), palette.color(s), pts).with_markers();
                c.lines.push(if mode == "warm" { line.dashed() } else { line });
            }
        }
        let (svg, clamps) = render_xy(&c, size, file)?;
        let caption = format!(
            "Median over all instances of the same size of {over} ({x_name}; per set: {}), log-log, cold (solid) \
             and, where several sizes were run warm-started from tick to tick, warm (dashed). {}{}",
            sizes.join(", "),
            if slopes.is_empty() {
                "No solver ran at two sizes, so no growth rate can be fitted.".to_string()
            } else {
                format!(
                    "Fitted growth exponent k (least-squares slope of the logs, value ~ size^k): {}.",
                    slopes.join(", ")
                )
            },
            clamps.note("sizes", "values")
        );
        out.figures.push(figure(file, S, title, caption, svg));
    }
    Ok(())
}

/// Least-squares slope of log10 y against log10 x over the points with x > 0 (y raised to
/// `floor`); `None` with fewer than two distinct sizes.
pub(crate) fn loglog_slope(pts: &[(f64, f64)], floor: f64) -> Option<f64> {
    let l: Vec<(f64, f64)> = pts
        .iter()
        .filter(|p| p.0 > 0.0 && p.0.is_finite() && p.1.is_finite())
        .map(|p| (p.0.log10(), p.1.max(floor).log10()))
        .collect();
    if l.len() < 2 {
        return None;
    }
    let n = l.len() as f64;
    let mx = l.iter().map(|p| p.0).sum::<f64>() / n;
    let my = l.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = l.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    Some(l.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn slope_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [2.0, 4.0, 8.0, 16.0].iter().map(|&x: &f64| (x, 3.0 * x.powf(1.5))).collect();
        assert!((loglog_slope(&pts, 1e-9).unwrap() - 1.5).abs() < 1e-12);
        assert!(loglog_slope(&pts[..1], 1e-9).is_none());
    }
}
