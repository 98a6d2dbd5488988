//! The command-line interface: the only module that knows clap and exit codes. Each verb
//! is a library function ([`crate::solve`], [`crate::export`], [`crate::bench`],
//! [`crate::record`], [`crate::job`], [`crate::hand`]) returning [`crate::Error`]; here its arguments are
//! parsed, its output printed, and its error turned into one line on stderr and the exit
//! code of [`crate::Error::exit_code`] (2 for every user error: unknown set or solver,
//! malformed instance, unwritable output). Nothing panics on bad input.

use std::io::Write;
use std::path::PathBuf;

use clap::builder::RangedU64ValueParser;
use clap::{Parser, Subcommand, ValueEnum};

use handforce_problems::{bounds, ProblemError, SolveLimits};
use handforce_solvers::registry::Registry;

use crate::bench::{
    recompute_gaps, run_bench, summarise, summary_table, tolerance_sweep, write_bench_files, BenchConfig,
};
use crate::error::{Error, EXIT_USAGE};
use crate::export::{export_all, Format};
use crate::output::solution_json;
use crate::progress::Bar;
use crate::select::{self, load_targets};
use crate::{score, sets};

/// Where `report` writes without `--out`: not the committed `reports/`, which only a run that
/// names it refreshes (`report --out reports`, as `benches/outside/run.sh` does).
pub const DEFAULT_REPORT_DIR: &str = "target/report";

#[derive(Debug, Parser)]
#[command(name = "handforce", version, about = "Force distribution of tendon-driven hands with rolling joints")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ExportFormat {
    /// The documented handforce instance JSON.
    Json,
    /// The exact conic form of min V in the Conic Benchmark Format (CBF, VER 3).
    Cbf,
    /// The same conic form in the file format of Clarabel's `save_to_file`.
    ClarabelJson,
    /// The polyhedral QP of osqp-qp in qpsolvers' `Problem.save` container (`.npz`).
    Qp,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List the built-in problem sets, one name per line.
    Problems,
    /// List the solvers of this build, one name per line.
    Solvers,
    /// Write one file per instance of a set (or of instance files) to a folder.
    Export {
        /// Problem set names or instance files.
        #[arg(required = true)]
        targets: Vec<String>,
        /// Output format (case-insensitive).
        #[arg(long, value_enum, default_value = "json", ignore_case = true)]
        format: ExportFormat,
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Only the first K instances of each target (K >= 1).
        #[arg(long, value_parser = count_up_to(MAX_INSTANCES), allow_negative_numbers = true)]
        limit: Option<usize>,
    },
    /// Solve instances (a set name or instance files) with one solver or all.
    Solve {
        /// Problem set names or instance files.
        #[arg(required = true)]
        targets: Vec<String>,
        /// A solver name, a comma-separated list, or `all` (`--solvers` is the same).
        #[arg(long, visible_alias = "solvers", default_value = "newton-ls")]
        solver: String,
        /// One JSON object per (instance, solver) on its own line.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        limits: LimitArgs,
    },
    /// Run the closed loop (the paper's task by default) and write the recorded hand states.
    Record {
        /// Hand file (TOML, see the README); default: the paper's hand.
        #[arg(long)]
        hand: Option<PathBuf>,
        /// Simulated seconds, in (0, 3600] (default: the hand file's task duration).
        #[arg(long, value_parser = positive_up_to(bounds::MAX_DURATION_S), allow_negative_numbers = true)]
        duration: Option<f64>,
        /// Control rate in Hz, in (0, 100000] (default: the hand file's).
        #[arg(long, value_parser = positive_up_to(bounds::MAX_RATE_HZ), allow_negative_numbers = true)]
        rate: Option<f64>,
        /// Force-distribution solver, warm-started from the prediction of the previous ticks (quadratic from the fourth).
        #[arg(long, visible_alias = "solvers", default_value = "newton-ls")]
        solver: String,
        /// Output folder: layout.json, states.jsonl, summary.json.
        #[arg(long)]
        out: PathBuf,
        /// Also write the summary JSON here.
        #[arg(long)]
        summary_json: Option<PathBuf>,
        /// Exit with code 3 (after writing everything) when a tick did not end `optimal`.
        #[arg(long)]
        strict: bool,
        /// How y is chosen at every tick: `solve` (the solver's answer) or `flow` (eq. 32
        /// integrated with the plant, --zeta required; --solver is then the referee).
        #[arg(long, value_enum, default_value = "solve")]
        forces: ForcesArg,
        /// zeta of eq. (32) in 1/s (finite, > 0), with --forces flow.
        #[arg(long, allow_negative_numbers = true)]
        zeta: Option<f64>,
        /// Iteration budget per tick of a Newton solver (>= 1); the loop carries on with what
        /// it returns, a converged newton-ls measures the gap beside it.
        #[arg(long, allow_negative_numbers = true)]
        iterations: Option<usize>,
    },
    /// The paper's warning measured: the closed loop with y by eq. (32) at each zeta, and
    /// newton-ls on an iteration budget, against the converged run (one row per run).
    FlowSweep {
        /// Hand file (TOML); default: the paper's hand.
        #[arg(long)]
        hand: Option<PathBuf>,
        /// Simulated seconds, in (0, 3600] (default: the hand file's task duration).
        #[arg(long, value_parser = positive_up_to(bounds::MAX_DURATION_S), allow_negative_numbers = true)]
        duration: Option<f64>,
        /// zeta values of eq. (32) in 1/s, comma separated (each finite, > 0).
        #[arg(long, value_delimiter = ',', default_value = "25,100,400,1600,4000,7000,8000,9000,12000")]
        zetas: Vec<f64>,
        /// Iteration budgets per tick of newton-ls, comma separated (each >= 1).
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        budgets: Vec<usize>,
        /// One JSON object per run (variant, zeta, h zeta, the run's summary or its error).
        #[arg(long)]
        json: bool,
    },
    /// Write the hand file of a generated hand: FINGERS fingers round the ball, each of
    /// PHALANGES phalanges with the paper's joints and 2 PHALANGES + 2 tendons (for `record --hand`).
    Hand {
        /// Fingers, 2..=10, evenly spaced round the object.
        #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
        fingers: usize,
        /// Phalanges per finger, 2..=4.
        #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
        phalanges: usize,
        /// The hand file to write (TOML).
        #[arg(long)]
        out: PathBuf,
    },
    /// The main job: benchmark every solver on every set and write the report (SVG + index.html).
    Report {
        /// Output folder (created if missing). The default sits beside cargo's build output,
        /// so that no run overwrites the committed `reports/` unless it names it.
        #[arg(long, default_value = DEFAULT_REPORT_DIR)]
        out: PathBuf,
        /// Targets, comma separated: set names, recording folders, instance folders or files
        /// (default: every built-in set).
        #[arg(long, num_args = 1..)]
        sets: Option<Vec<String>>,
        /// `all` or a comma-separated list of solvers (`--solver` is the same).
        #[arg(long, visible_alias = "solver", default_value = "all")]
        solvers: String,
        /// Solves per (solver, instance), 1..=1000; the time reported is their median.
        #[arg(long, default_value_t = 3, value_parser = count_up_to(bounds::MAX_REPEAT), allow_negative_numbers = true)]
        repeat: usize,
        /// Only the first K instances of each set (K >= 1).
        #[arg(long, value_parser = count_up_to(MAX_INSTANCES), allow_negative_numbers = true)]
        limit: Option<usize>,
        /// Thin a set with more instances than K to every k-th one (at most K remain; the
        /// trajectory keeps its time span).
        #[arg(long, default_value_t = crate::job::MAX_PER_SET, value_parser = count_up_to(MAX_INSTANCES), allow_negative_numbers = true)]
        max_per_set: usize,
        /// An answers file of an outside solver (JSON lines, see `score`); repeatable.
        #[arg(long)]
        external: Vec<PathBuf>,
        /// An answers file of outside solvers cold (`S`) and hot-started from the previous
        /// tick (`S-hot`) on the same consecutive ticks of the motion, as
        /// `benches/outside/hot_start.py` writes it; judged like `--external` and drawn
        /// against the warm pass; repeatable.
        #[arg(long)]
        hot_start: Vec<PathBuf>,
        #[command(flatten)]
        limits: LimitArgs,
    },
    /// Run solvers on problem sets and summarise optimality, feasibility and runtime.
    Bench {
        /// Targets, comma separated: set names, recording folders, instance folders or files
        /// (default: every built-in set).
        #[arg(long, num_args = 1..)]
        sets: Option<Vec<String>>,
        /// `all` or a comma-separated list of solvers (`--solver` is the same).
        #[arg(long, visible_alias = "solver", default_value = "all")]
        solvers: String,
        /// Solves per (solver, instance), 1..=1000; the time reported is their median.
        #[arg(long, default_value_t = 5, value_parser = count_up_to(bounds::MAX_REPEAT), allow_negative_numbers = true)]
        repeat: usize,
        /// Only the first K instances of each set (K >= 1).
        #[arg(long, value_parser = count_up_to(MAX_INSTANCES), allow_negative_numbers = true)]
        limit: Option<usize>,
        /// Worker threads, 1..=256: a set's instances are solved in parallel, each thread
        /// with solvers of its own (with --warm in one contiguous chunk per thread, each
        /// starting cold; cold, one by one, taken by whichever thread is free).
        #[arg(long, default_value_t = 1, value_parser = count_up_to(bounds::MAX_THREADS), allow_negative_numbers = true)]
        threads: usize,
        /// Warm start each solve from the same solver's forces on the previous instance (projected
        /// on this instance's basis E, which may differ: consecutive ticks of a trajectory).
        #[arg(long)]
        warm: bool,
        /// With --warm: from the third instance on, start from the extrapolation of the previous
        /// answers' forces (projected: the predictor of path following), the quadratic
        /// 3 f[k-1] - 3 f[k-2] + f[k-3] from the fourth, the secant 2 f[k-1] - f[k-2] at the
        /// third, instead of the previous answer's alone.
        #[arg(long, requires = "warm")]
        predict: bool,
        /// One JSON object per (solver, instance), the keys of `solve --json` plus `gap`.
        #[arg(long)]
        json: bool,
        /// Folder for bench.csv, bench.json, summary.json and summary.txt (none written
        /// without it).
        #[arg(long)]
        out: Option<PathBuf>,
        /// An answers file of an outside solver (JSON lines, see `score`); repeatable.
        #[arg(long)]
        external: Vec<PathBuf>,
        /// A work-precision sweep: comma-separated tolerances in [1e-15, 1] (at most 16), e.g.
        /// 1e-4,1e-6,1e-8,1e-10. Every chosen solver with a tolerance setting runs at each
        /// (Newton's stopping test, Clarabel's gap and feasibility tolerances, OSQP's eps);
        /// rows gain `tolerance`.
        #[arg(long, value_parser = tolerance_list)]
        tolerances: Option<Tolerances>,
        #[command(flatten)]
        limits: LimitArgs,
    },
    /// Judge an outside solver's answers (JSON lines: instance, solver, y, ...) with
    /// handforce's own evaluator and status rule, with the gap to the built-in exact solvers.
    Score {
        /// The answers file.
        answers: PathBuf,
        /// Targets holding the answered instances, comma separated (as for `bench --sets`).
        #[arg(long, num_args = 1.., required = true)]
        sets: Vec<String>,
        /// One JSON object per answer: the keys of `solve --json` plus `gap` and `line`.
        #[arg(long)]
        json: bool,
    },
}

/// The limits of every solve ([`SolveLimits`]).
#[derive(Debug, Clone, Copy, clap::Args)]
struct LimitArgs {
    /// Wall-clock limit of each solve, seconds (finite, > 0); a solve that reaches it ends
    /// with status `time_limit`, a failure.
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = SolveLimits::DEFAULT_TIME_LIMIT,
        value_parser = positive_up_to(3600.0),
        allow_hyphen_values = true
    )]
    time_limit: f64,
    /// Stop every solve after at most K iterations (K >= 1), on top of each solver's own
    /// limit; with `bench --warm`, each tick then starts from what the previous one
    /// returned (a real-time iteration scheme). A solve stopped by the budget ends
    /// `max_iterations`.
    #[arg(long, value_name = "K", value_parser = count_up_to(MAX_INSTANCES))]
    budget_iterations: Option<usize>,
}

impl From<LimitArgs> for SolveLimits {
    fn from(a: LimitArgs) -> Self {
        SolveLimits { time_limit: a.time_limit, max_iterations: a.budget_iterations }
    }
}

/// `1..=max` for a count flag: clap's own range check (its message names the flag and the
/// range), with the bounds of [`handforce_problems::bounds`].
fn count_up_to(max: usize) -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::new().range(1..=max as u64)
}

/// `(0, max]` for a real flag (clap has no range check for reals): the check of
/// [`bounds::positive_up_to`], which the hand file's fields get too.
fn positive_up_to(max: f64) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |text: &str| {
        let v: f64 = text.trim().parse().map_err(|_| format!("must be a number in (0, {max}]"))?;
        bounds::positive_up_to("", v, max).map(|()| v).map_err(|e| match e {
            ProblemError::Invalid { reason, .. } => reason,
            other => other.to_string(),
        })
    }
}

/// Most instances `--limit` and `--max-per-set` take.
const MAX_INSTANCES: usize = bounds::MAX_COMPONENTS * 100;

/// The values of `--tolerances`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerances(pub Vec<f64>);

/// Comma-separated tolerances, each in [1e-15, 1], 1 to 16 of them.
fn tolerance_list(text: &str) -> Result<Tolerances, String> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        match part.parse::<f64>() {
            Ok(v) if (1e-15..=1.0).contains(&v) => out.push(v),
            _ => return Err(format!("{part:?}: each tolerance must be a number in [1e-15, 1]")),
        }
        if out.len() > 16 {
            return Err("at most 16 tolerances".into());
        }
    }
    if out.is_empty() {
        return Err("no tolerance given".into());
    }
    Ok(Tolerances(out))
}

/// `record --forces`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ForcesArg {
    /// The solver's answer at every tick.
    Solve,
    /// The flow of eq. (32) integrated with the plant.
    Flow,
}

impl From<ForcesArg> for crate::record::Forces {
    fn from(f: ForcesArg) -> Self {
        match f {
            ForcesArg::Solve => Self::Solve,
            ForcesArg::Flow => Self::Flow,
        }
    }
}

impl From<ExportFormat> for Format {
    fn from(f: ExportFormat) -> Self {
        match f {
            ExportFormat::Json => Format::Json,
            ExportFormat::Cbf => Format::Cbf,
            ExportFormat::ClarabelJson => Format::ClarabelJson,
            ExportFormat::Qp => Format::Qp,
        }
    }
}

/// Run the CLI on the process arguments, with the cache of recorded sets where the
/// environment puts it ([`sets::cache::default_dir`]); returns the exit code.
pub fn main() -> i32 {
    sets::cache::set_dir(sets::cache::default_dir(|k| std::env::var(k).ok()));
    run(std::env::args_os())
}

/// Run the CLI on `args` (the first is the program name); returns the exit code.
pub fn run<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        // help and version go to stdout as clap writes them; an argument error is one line
        // on stderr, like every other error (clap's first line names the argument and why)
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return 0;
        }
        Err(e) => {
            eprintln!("handforce: error: {} (see handforce --help)", usage_message(&e.to_string()));
            return EXIT_USAGE;
        }
    };
    match dispatch(cli.command, &Registry::builtin()) {
        Ok(()) => 0,
        // a reader that stopped reading (`handforce solve ... | head`) is not an error
        Err(Error::Output(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => 0,
        Err(e) => {
            eprintln!("handforce: error: {e}");
            e.exit_code()
        }
    }
}

/// clap's error text as one line: its first line with what the lines under it add (the
/// missing arguments, the possible values), without the usage and help hints.
fn usage_message(text: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for l in text.lines().map(str::trim) {
        if l.is_empty() || l.starts_with("Usage:") || l.starts_with("For more information") {
            if !parts.is_empty() && l.starts_with("Usage:") {
                break;
            }
            continue;
        }
        parts.push(l.trim_start_matches("error: "));
    }
    if parts.is_empty() {
        return "invalid arguments".into();
    }
    let first = parts.remove(0);
    if parts.is_empty() {
        first.to_string()
    } else {
        format!("{} {}", first, parts.join(", "))
    }
}

/// One line on standard output.
fn line(out: &mut impl Write, text: &str) -> Result<(), Error> {
    writeln!(out, "{text}").map_err(Error::Output)
}

/// The built-in set names when `names` is `None`.
fn set_names(names: Option<Vec<String>>) -> Vec<String> {
    names.unwrap_or_else(|| sets::names().into_iter().map(String::from).collect())
}

fn dispatch(cmd: Command, registry: &Registry) -> Result<(), Error> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match cmd {
        Command::Problems => {
            for name in sets::names() {
                line(&mut out, name)?;
            }
        }
        Command::Solvers => {
            for name in registry.names() {
                line(&mut out, name)?;
            }
        }
        Command::Export { targets, format, out: dir, limit } => {
            let problems = select::load_targets_limited(&targets, limit)?;
            let n = export_all(&problems, format.into(), &dir)?;
            eprintln!("wrote {n} instance files to {}", dir.display());
        }
        Command::Solve { targets, solver, json, limits } => {
            let names = registry.resolve(&solver)?;
            let problems = load_targets(&targets)?;
            if !json {
                line(
                    &mut out,
                    &format!(
                        "{:<28} {:<16} {:<15} {:>14} {:>10} {:>10} {:>5} {:>10}",
                        "instance", "solver", "status", "objective", "violation", "margin", "iter", "solve_us"
                    ),
                )?;
            }
            crate::solve::solve_all(&problems, &names, registry, &limits.into(), |p, sol| {
                let text = if json {
                    solution_json(p.name(), sol).to_string()
                } else {
                    format!(
                        "{:<28} {:<16} {:<15} {:>14.8e} {:>10.2e} {:>10.4} {:>5} {:>10.1}",
                        p.name(),
                        sol.solver,
                        sol.status.as_str(),
                        sol.objective,
                        sol.max_violation,
                        sol.min_margin,
                        sol.iterations,
                        sol.solve_seconds * 1e6
                    )
                };
                line(&mut out, &text)
            })?;
        }
        Command::Record { hand, duration, rate, solver, out: dir, summary_json, strict, forces, zeta, iterations } => {
            let opts = crate::record::RecordOptions {
                hand,
                duration,
                rate_hz: rate,
                solver,
                out: dir.clone(),
                summary_json,
                forces: forces.into(),
                zeta,
                iterations,
            };
            let summary = crate::record::run_record(&opts, registry, &mut Bar::default())?;
            line(&mut out, &serde_json::to_string_pretty(&summary).expect("summary serialises"))?;
            eprintln!("recorded {} ticks in {:.1} s to {}", summary.ticks, summary.wall_seconds, dir.display());
            if let Some(note) = crate::record::not_optimal_note(&summary) {
                eprintln!("handforce: warning: {note}");
                if strict {
                    return Err(Error::BadResults(format!("--strict: {note}")));
                }
            }
        }
        Command::FlowSweep { hand, duration, zetas, budgets, json } => {
            let (hand, _) = crate::record::load_hand(hand.as_deref())?;
            // every value checked before the first run
            for &z in &zetas {
                handforce_problems::sim::Zeta::new(z)?;
            }
            if budgets.contains(&0) {
                return Err(handforce_problems::ProblemError::invalid("budgets", "every budget must be >= 1").into());
            }
            use crate::dynamic::Variant;
            let mut variants = vec![Variant::Converged];
            variants.extend(zetas.iter().map(|&z| Variant::Flow(z)));
            variants.extend(budgets.iter().map(|&k| Variant::Budget(k)));
            for row in crate::dynamic::sweep(&hand, duration, &variants, registry) {
                let text = if json {
                    serde_json::to_string(&row).expect("rows serialise")
                } else {
                    crate::dynamic::row_text(&row)
                };
                line(&mut out, &text)?;
            }
        }
        Command::Hand { fingers, phalanges, out: path } => {
            let hand = crate::hand::write_hand(fingers, phalanges, &path)?;
            eprintln!(
                "wrote hand {:?} ({} bodies, {} connections, {} tendons) to {}",
                hand.name,
                hand.num_bodies(),
                hand.connections.len(),
                hand.tendons.len(),
                path.display()
            );
        }
        Command::Report { out: dir, sets: names, solvers, repeat, limit, max_per_set, external, hot_start, limits } => {
            let solvers = registry.resolve(&solvers)?;
            let names = set_names(names);
            select::resolve(&names)?;
            crate::job::check_writable(&dir)?;
            let job = crate::job::ReportJob {
                out: dir,
                sets: names,
                solvers: solvers.iter().map(|s| s.to_string()).collect(),
                repeat,
                limit,
                max_per_set,
                external,
                hot_start,
                limits: limits.into(),
            };
            let index = crate::job::run_report(&job, registry, &mut Bar::default())?;
            line(&mut out, &format!("report written: {}", index.display()))?;
        }
        Command::Bench {
            sets: names,
            solvers,
            repeat,
            limit,
            threads,
            warm,
            predict,
            json,
            out: dir,
            external,
            tolerances,
            limits,
        } => {
            let solvers = registry.resolve(&solvers)?;
            let targets = select::resolve_limited(&set_names(names), limit)?;
            let answers = score::read_answer_files(&external)?;
            if let Some(dir) = &dir {
                handforce_problems::io::ensure_dir(dir)?;
            }
            let solvers: Vec<String> = solvers.iter().map(|s| s.to_string()).collect();
            let config =
                BenchConfig { solvers, repeat, warm, predict, threads, limits: limits.into(), ..Default::default() };
            let loaded: Vec<(String, Vec<_>)> = targets.iter().map(|t| (t.name.clone(), t.problems.clone())).collect();
            let mut records = match &tolerances {
                None => run_bench(&loaded, &config, registry, &mut Bar::default())?,
                Some(Tolerances(list)) => {
                    let records = tolerance_sweep(&loaded, &config, list, registry, &mut Bar::default())?;
                    if records.is_empty() {
                        let name = config.solvers.join(",");
                        return Err(handforce_solvers::registry::SolverLookupError::NoTolerance { name }.into());
                    }
                    records
                }
            };
            let (outside, notes, _) = score::external_records(&answers, &targets, registry)?;
            for note in &notes {
                eprintln!("handforce: warning: {note}");
            }
            records.extend(outside);
            recompute_gaps(&mut records);
            if json {
                for r in &records {
                    line(&mut out, &serde_json::to_string(r).expect("records serialise"))?;
                }
            } else {
                line(&mut out, &summary_table(&summarise(&records), registry))?;
            }
            if let Some(dir) = &dir {
                write_bench_files(dir, &records, registry)?;
                eprintln!("bench results in {}", dir.display());
            }
        }
        Command::Score { answers, sets: names, json } => {
            let targets = select::resolve(&names)?;
            let scored = score::score(&score::read_answers(&answers)?, &targets, registry)?;
            if !json {
                line(
                    &mut out,
                    &format!(
                        "{:<28} {:<16} {:<15} {:>14} {:>10} {:>10} {:>10}  note",
                        "instance", "solver", "status", "objective", "violation", "margin", "gap"
                    ),
                )?;
            }
            for s in &scored {
                let text = if json {
                    score::scored_json(s).to_string()
                } else {
                    match &s.result {
                        Ok(sol) => format!(
                            "{:<28} {:<16} {:<15} {:>14.8e} {:>10.2e} {:>10.4} {:>10.2e}",
                            s.answer.instance,
                            sol.solver,
                            sol.status.as_str(),
                            sol.objective,
                            sol.max_violation,
                            sol.min_margin,
                            s.gap
                        ),
                        Err(reason) => format!(
                            "{:<28} {:<16} {:<15} {:>14} {:>10} {:>10} {:>10}  line {}: {reason}",
                            s.answer.instance, s.answer.solver, "error", "-", "-", "-", "-", s.answer.line
                        ),
                    }
                };
                line(&mut out, &text)?;
            }
            score::check_judged(&scored)?;
        }
    }
    Ok(())
}
