//! The main job, `handforce report`: benchmark every solver on every target (every built-in
//! set by default) and write the report (SVG plots, index.html, index.md) into one folder.
//!
//! The motion figures (the paper's Figs. 3-6) come from the first target that has a motion
//! behind it: a recording folder of `handforce record` (its `hand.toml`, `layout.json` and
//! `states.jsonl`), or the built-in `paper-ellipse` (the default run, simulated once per
//! process). That set also gets the warm-started pass (the controller's view) and the
//! per-solver margin figure. The scale sets (`scale-f2` ... `scale-f10`, [`crate::sets::scale`])
//! are benchmarked on their first [`SCALE_INSTANCES`] ticks, cold and warm-started from tick to
//! tick, for the cost-of-growth figures; they are left out of the work-precision sweep.
//! Answers of outside solvers (`--external`, [`crate::score`])
//! join the tables and plots beside the built-in solvers, their names marked
//! [`crate::score::OUTSIDE`].

use std::path::{Path, PathBuf};

use handforce_problems::SolveLimits;
use handforce_solvers::registry::Registry;

use crate::bench::{self, recompute_gaps, run_set, summarise, BenchConfig, BenchRecord};
use crate::progress::Progress;
use crate::report::{solver_margins_from_records, write_report, ReportInputs, TrajectoryData};
use crate::select::{self, Recording, TargetSet};
use crate::{score, sets, Error};

/// Options of the main job.
#[derive(Debug, Clone)]
pub struct ReportJob {
    /// Output folder.
    pub out: PathBuf,
    /// Targets to benchmark ([`crate::select`]: set names, recording folders, files).
    pub sets: Vec<String>,
    /// Solvers (names of the registry the job is given).
    pub solvers: Vec<String>,
    /// Repeats per (solver, instance).
    pub repeat: usize,
    /// At most this many instances per set (the first ones).
    pub limit: Option<usize>,
    /// A set with more instances than this is thinned to every k-th instance, k the
    /// smallest that leaves at most this many (a trajectory keeps its whole time span; the
    /// warm pass still runs on consecutive ticks). Default [`MAX_PER_SET`].
    pub max_per_set: usize,
    /// Answers files of outside solvers ([`crate::score`]).
    pub external: Vec<PathBuf>,
    /// Answers files of outside solvers cold and hot-started along the motion
    /// ([`ReportInputs::hot_records`]), judged like `external`.
    pub hot_start: Vec<PathBuf>,
    /// The limits of every solve.
    pub limits: SolveLimits,
}

/// The most runs per (solver, thread count) of the throughput pass, the fastest kept
/// ([`bench::throughput`]: at least 2, fewer for slow solvers).
pub const THROUGHPUT_REPEATS: usize = 40;

/// The default [`ReportJob::max_per_set`]: `paper-ellipse` (1500 ticks) is benchmarked on
/// every third tick, which keeps the main job short (the README says how long it runs).
pub const MAX_PER_SET: usize = 500;

/// How many of the first instances of every target the work-precision sweep solves, at each
/// of [`bench::SWEEP_TOLERANCES`], once each.
pub const PRECISION_INSTANCES: usize = 30;

/// How many of the first (consecutive) ticks of each scale set the job benchmarks, cold and
/// warm: the growth figures need medians per size, and the cold solves of the largest set
/// are the slowest of the job (the README's section on the scale sets says how long these
/// ticks add to it).
pub const SCALE_INSTANCES: usize = 6;

/// The zeta values (1/s) of eq. (32) whose flow the report runs on the paper's motion: one
/// below the stable range's useful part, one inside it, and `2 / h` (h = 0.25 ms), where the
/// discrete flow's contraction `|1 - h zeta|` reaches 1.
pub const DYNAMIC_ZETAS: [f64; 3] = [100.0, 1600.0, 8000.0];

/// The iteration budget per tick of the report's budgeted newton-ls run.
pub const DYNAMIC_BUDGET: usize = 1;

/// How many of the first ticks of the trajectory set the warm pass solves (bounded by the
/// job's `limit`).
pub const WARM_TICKS: usize = 300;

/// One line about the machine: CPU model and logical cores.
pub fn machine_description() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    format!("{cpu}, {cores} logical cores, {} {}", std::env::consts::OS, std::env::consts::ARCH)
}

/// The motion behind `target`, as the report draws it.
fn trajectory_of(target: &TargetSet) -> Result<Option<(String, TrajectoryData)>, Error> {
    Ok(match &target.recording {
        None => None,
        Some(Recording::Builtin) => Some(("the paper's hand".to_string(), default_trajectory()?)),
        Some(Recording::Folder(dir)) => {
            let (hand, rec) = crate::record::load_recording(dir)?;
            Some((
                format!("hand {:?} (recording {})", hand.name, dir.display()),
                crate::report::trajectory_data(&hand, &rec, 4),
            ))
        }
    })
}

/// Run the job with the solvers of `registry`; returns the path of `index.html`.
pub fn run_report(job: &ReportJob, registry: &Registry, progress: &mut dyn Progress) -> Result<PathBuf, Error> {
    let targets = select::resolve_limited(&job.sets, job.limit)?;
    let answers = score::read_answer_files(&job.external)?;
    // (read before the bench runs: a malformed file fails at once, not minutes later)
    let hot_answers = score::read_answer_files(&job.hot_start)?;
    let config =
        BenchConfig { solvers: job.solvers.clone(), repeat: job.repeat, limits: job.limits, ..Default::default() };
    let mut records: Vec<BenchRecord> = Vec::new();
    let mut thinned = Vec::new();
    let mut scale_cold: Vec<(String, Vec<_>)> = Vec::new();
    for t in &targets {
        if sets::scale::is_scale_set(&t.name) {
            let chosen = t.problems[..t.problems.len().min(SCALE_INSTANCES)].to_vec();
            records.extend(run_set(&t.name, &chosen, &config, registry, progress)?);
            scale_cold.push((t.name.clone(), chosen));
            continue;
        }
        let every = t.problems.len().div_ceil(job.max_per_set.max(1)).max(1);
        let chosen: Vec<_> = t.problems.iter().step_by(every).cloned().collect();
        if every > 1 {
            thinned.push(format!("{}: every {every}th of {} ({})", t.name, t.problems.len(), chosen.len()));
        }
        let mut recs = run_set(&t.name, &chosen, &config, registry, progress)?;
        // positions in the whole set, so that the margin figure finds each tick's time
        for r in &mut recs {
            r.index *= every;
        }
        records.extend(recs);
    }
    let motion = targets.iter().find(|t| t.recording.is_some());
    let (hand_label, trajectory) = match motion.map(trajectory_of).transpose()?.flatten() {
        Some((label, t)) => (Some(label), Some(t)),
        None => (None, None),
    };
    // the paper's dynamic optimisation on the paper's own motion: the flow of eq. (32) and a
    // budgeted newton-ls against the converged run, over the ticks the job covers
    let (dynamic, dynamic_note) = match motion.map(|t| &t.recording) {
        Some(Some(Recording::Builtin)) => {
            let hand = handforce_problems::hand::Hand::paper()?;
            let duration = job.limit.map(|k| k as f64 / hand.control.rate_hz).filter(|d| *d < hand.task.duration);
            progress.start("dynamic optimisation runs", 0);
            let (data, failed) =
                crate::dynamic::dynamic_data(&hand, duration, &DYNAMIC_ZETAS, DYNAMIC_BUDGET, registry)?;
            progress.finish();
            let note = format!(
                "the paper's hand over {} ticks: newton-ls converged, the flow of eq. (32) at zeta = {} 1/s, \
                 newton-ls at {DYNAMIC_BUDGET} iteration per tick; V* from a converged newton-ls beside each run{}",
                data.time_s.len(),
                DYNAMIC_ZETAS.map(|z| z.to_string()).join(", "),
                if failed.is_empty() { String::new() } else { format!("; failed: {}", failed.join("; ")) }
            );
            (Some(data), note)
        }
        _ => (None, "none (the paper-ellipse motion is not among the targets)".to_string()),
    };
    // the controller's view: the same solvers on the same ticks, warm-started from tick to tick
    // (the scale sets below are not trajectories: they start from the previous tick alone)
    let warm_ticks = job.limit.unwrap_or(usize::MAX).min(WARM_TICKS);
    let mut warm_records = Vec::new();
    if let Some(t) = motion {
        let ticks = &t.problems[..t.problems.len().min(warm_ticks)];
        // along a trajectory: from the prediction of the previous answers (quadratic from the
        // fourth tick)
        let warm = BenchConfig { warm: true, predict: true, ..config.clone() };
        warm_records = run_set(&format!("{} (warm)", t.name), ticks, &warm, registry, progress)?;
        for r in &mut warm_records {
            r.set = t.name.clone();
        }
    }
    // every solver on a per-tick budget along the same ticks (real-time iteration)
    let mut budget = None;
    if let (Some(t), Some(traj)) = (motion, &trajectory) {
        let n = t.problems.len().min(warm_ticks).min(traj.time_s.len());
        let ticks = crate::budget::Ticks { set: &t.name, problems: &t.problems[..n], time_s: &traj.time_s[..n] };
        budget = Some(crate::budget::budget_data(
            ticks,
            &job.solvers,
            &crate::budget::Budget::report_set(),
            &job.limits,
            registry,
            progress,
        )?);
    }
    // the scale sets warm, after the motion's (the warm figure draws the first warm set)
    let warm = BenchConfig { warm: true, ..config.clone() };
    for (name, ticks) in &scale_cold {
        let mut recs = run_set(&format!("{name} (warm)"), ticks, &warm, registry, progress)?;
        for r in &mut recs {
            r.set = name.clone();
        }
        warm_records.extend(recs);
    }
    // throughput with 1 and 2 threads on the first ticks of the motion (or the first set),
    // as many as a run of about THROUGHPUT_RUN_SECONDS takes
    let mut throughput = Vec::new();
    if let Some(t) = motion.or(targets.first()) {
        progress.start("throughput", job.solvers.len() as u64);
        for (k, s) in job.solvers.iter().enumerate() {
            throughput.extend(bench::throughput(
                &t.name,
                &t.problems,
                std::slice::from_ref(s),
                &[1, 2],
                THROUGHPUT_REPEATS,
                registry,
            )?);
            progress.advance(k as u64 + 1);
        }
        progress.finish();
    }
    // work-precision: every solver with a tolerance knob at every sweep tolerance, cold
    let precision_n = job.limit.unwrap_or(usize::MAX).min(PRECISION_INSTANCES);
    let firsts: Vec<(String, Vec<_>)> = targets
        .iter()
        .filter(|t| !sets::scale::is_scale_set(&t.name))
        .map(|t| (t.name.clone(), t.problems[..t.problems.len().min(precision_n)].to_vec()))
        .collect();
    let sweep = BenchConfig { repeat: 1, ..config.clone() };
    let precision_records = bench::tolerance_sweep(&firsts, &sweep, &bench::SWEEP_TOLERANCES, registry, progress)?;
    let (outside, outside_notes, scored) = score::external_records(&answers, &targets, registry)?;
    records.extend(outside);
    let (hot_records, hot_notes, _) = score::external_records(&hot_answers, &targets, registry)?;
    for note in outside_notes.iter().chain(&hot_notes) {
        eprintln!("handforce: warning: {note}");
    }
    let mut outside_solvers = Vec::new();
    for path in &job.external {
        outside_solvers.extend(crate::overview::read_manifest(path)?);
    }
    let problems: Vec<_> = targets.iter().flat_map(|t| &t.problems).collect();
    let overview = crate::overview::build(&records, &precision_records, &scored, &problems, registry);
    recompute_gaps(&mut records);
    let summary = summarise(&records);
    let motion_set = motion.map(|t| t.name.as_str()).unwrap_or(sets::paper_ellipse::NAME);
    let solver_margins = trajectory
        .as_ref()
        .and_then(|t| solver_margins_from_records(&records, motion_set, Some(&t.time_s)))
        .or_else(|| solver_margins_from_records(&records, motion_set, None));
    let title = match &hand_label {
        Some(h) => format!("handforce: force distribution solvers on {h}"),
        None => "handforce: force distribution solvers".to_string(),
    };
    let inputs = ReportInputs {
        title,
        configuration: vec![
            ("problem sets".into(), targets.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", ")),
            ("solvers".into(), job.solvers.join(", ")),
            (
                "outside answers".into(),
                if job.external.is_empty() {
                    "none".into()
                } else {
                    let files = job.external.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ");
                    if outside_notes.is_empty() {
                        files
                    } else {
                        format!("{files}; {}", outside_notes.join("; "))
                    }
                },
            ),
            ("repeats per (solver, instance)".into(), format!("{} (median solve time, interleaved)", job.repeat)),
            (
                "instances per set".into(),
                format!(
                    "{}{}",
                    job.limit.map_or("all".into(), |k| format!("first {k}")),
                    if thinned.is_empty() {
                        String::new()
                    } else {
                        format!("; thinned to at most {} per set: {}", job.max_per_set, thinned.join(", "))
                    }
                ),
            ),
            (
                "scale sets".into(),
                if scale_cold.is_empty() {
                    "none".into()
                } else {
                    format!(
                        "first {} ticks of each of {}, cold and warm-started (cost-of-growth figures); not in the \
                         work-precision sweep",
                        SCALE_INSTANCES,
                        scale_cold.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")
                    )
                },
            ),
            (
                "repeats".into(),
                format!("solves slower than {} ms are timed once", crate::bench::REPEAT_BELOW_SECONDS * 1e3),
            ),
            ("timing".into(), "solve only; setup (workspace, conic data) reported separately".into()),
            (
                "work-precision sweep".into(),
                format!(
                    "first {precision_n} instances of every set but the scale sets, cold, once each, every solver with a tolerance \
                     setting at {}",
                    bench::SWEEP_TOLERANCES.map(|t| format!("{t:e}")).join(", ")
                ),
            ),
            ("dynamic optimisation".into(), dynamic_note),
            (
                "per-tick budgets".into(),
                match &budget {
                    Some(b) => format!(
                        "{} ticks of {} after its first, warm-started (from the converged first tick), once each, every \
                         solver at {}; V* from a converged {}",
                        b.time_s.len(),
                        b.set,
                        b.budgets.iter().map(|r| r.label.as_str()).collect::<Vec<_>>().join(", "),
                        crate::budget::REFEREE
                    ),
                    None => "none (no target with a motion behind it)".into(),
                },
            ),
            (
                "warm pass".into(),
                match motion {
                    Some(t) if !warm_records.is_empty() => format!(
                        "first {} ticks of {}, each solve started from the prediction 3 f[k-1] - 3 f[k-2] + f[k-3] of \
                         the same solver's three previous answers (2 f[k-1] - f[k-2] at the third tick, the previous \
                         answer alone at the second)",
                        t.problems.len().min(warm_ticks),
                        t.name
                    ),
                    _ => "none (no target with a motion behind it)".into(),
                },
            ),
        ],
        versions: vec![
            ("handforce".into(), env!("CARGO_PKG_VERSION").into()),
            ("clarabel".into(), "0.11.1".into()),
            ("osqp feature".into(), if cfg!(feature = "osqp") { "on (osqp 0.6)".into() } else { "off".into() }),
        ],
        machine: machine_description(),
        records,
        summary,
        trajectory,
        solver_margins,
        warm_records,
        hot_records,
        throughput,
        precision_records,
        solvers: registry.entries().to_vec(),
        dynamic,
        budget,
        overview: Some(overview),
        outside_solvers,
        ..Default::default()
    };
    let files = write_report(&job.out, &inputs)?;
    Ok(files.index_html)
}

/// The trajectory figures of the default run (the recording behind the `paper-ellipse`
/// set, simulated once per process), with four snapshots as in the paper's Fig. 3.
pub fn default_trajectory() -> Result<TrajectoryData, Error> {
    let (hand, rec) = sets::paper_ellipse::recording()?;
    Ok(crate::report::trajectory_data(hand, rec, 4))
}

/// Whether `dir` can be written (created if missing).
pub fn check_writable(dir: &Path) -> Result<(), Error> {
    Ok(handforce_problems::io::ensure_dir(dir)?)
}
