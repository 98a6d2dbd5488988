//! The command-line interface (clap). Every user error (unknown set or solver, malformed
//! instance, unwritable output) ends with exit code 2 and one line on stderr naming the
//! culprit; nothing panics on bad input.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand, ValueEnum};

use handforce_problems::problem::instance::write_instance;
use handforce_problems::{sets, ProblemError};
use handforce_solvers::registry;

use crate::bench::{records_csv, run_set, summarise, summary_table, BenchConfig};
use crate::export;
use crate::output::solution_json;
use crate::select::{file_stem, load_targets};

/// Exit code of every user error.
pub const EXIT_USAGE: i32 = 2;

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
        /// Output format.
        #[arg(long, value_enum, default_value = "json")]
        format: ExportFormat,
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
    },
    /// Solve instances (a set name or instance files) with one solver or all.
    Solve {
        /// Problem set names or instance files.
        #[arg(required = true)]
        targets: Vec<String>,
        /// A solver name, a comma-separated list, or `all`.
        #[arg(long, default_value = "newton-ls")]
        solver: String,
        /// One JSON object per (instance, solver) on its own line.
        #[arg(long)]
        json: bool,
    },
    /// Run the closed loop (the paper's task by default) and write the recorded hand states.
    Record {
        /// Hand file (TOML, see the README); default: the paper's hand.
        #[arg(long)]
        hand: Option<PathBuf>,
        /// Simulated seconds (default: the hand file's task duration).
        #[arg(long)]
        duration: Option<f64>,
        /// Control rate in Hz (default: the hand file's).
        #[arg(long)]
        rate: Option<f64>,
        /// Force-distribution solver, warm-started from the previous tick.
        #[arg(long, default_value = "newton-ls")]
        solver: String,
        /// Output folder: layout.json, states.jsonl, summary.json.
        #[arg(long)]
        out: PathBuf,
        /// Also write the summary JSON here.
        #[arg(long)]
        summary_json: Option<PathBuf>,
    },
    /// The main job: benchmark every solver on every set and write the report (SVG + index.html).
    Report {
        /// Output folder.
        #[arg(long, default_value = "reports")]
        out: PathBuf,
        /// Comma-separated problem sets (default: every built-in set).
        #[arg(long, value_delimiter = ',')]
        sets: Option<Vec<String>>,
        /// `all` or a comma-separated list of solvers.
        #[arg(long, default_value = "all")]
        solvers: String,
        /// Solves per (solver, instance); the time reported is their median.
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Only the first K instances of each set.
        #[arg(long)]
        limit: Option<usize>,
    },
    /// Run solvers on problem sets and summarise optimality, feasibility and runtime.
    Bench {
        /// Comma-separated problem sets (default: every built-in set).
        #[arg(long, value_delimiter = ',')]
        sets: Option<Vec<String>>,
        /// `all` or a comma-separated list of solvers.
        #[arg(long, default_value = "all")]
        solvers: String,
        /// Solves per (solver, instance); the time reported is their median.
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// Only the first K instances of each set.
        #[arg(long)]
        limit: Option<usize>,
        /// Warm start each solve from the same solver's forces on the previous instance (projected
        /// on this instance's basis E, which may differ: consecutive ticks of a trajectory).
        #[arg(long)]
        warm: bool,
        /// One JSON object per (solver, instance), the keys of `solve --json` plus `gap`.
        #[arg(long)]
        json: bool,
        /// Folder for bench.csv, bench.json, summary.json and summary.txt.
        #[arg(long, default_value = "reports/bench")]
        out: PathBuf,
    },
}

/// A user-facing failure: the message and the exit code.
#[derive(Debug)]
pub struct CliError {
    /// One line.
    pub message: String,
    /// Process exit code.
    pub code: i32,
}

impl From<ProblemError> for CliError {
    fn from(e: ProblemError) -> Self {
        Self { message: e.to_string(), code: EXIT_USAGE }
    }
}

impl From<registry::UnknownSolver> for CliError {
    fn from(e: registry::UnknownSolver) -> Self {
        Self { message: e.to_string(), code: EXIT_USAGE }
    }
}

fn export_error(e: export::ExportError) -> CliError {
    CliError { message: e.to_string(), code: EXIT_USAGE }
}

/// An I/O failure on `path`: exit code 2 with the path named.
pub(crate) fn io_error(path: &Path, e: std::io::Error) -> CliError {
    CliError { message: format!("{}: {e}", path.display()), code: EXIT_USAGE }
}

/// Create `dir` (and parents) or fail with a clear message.
pub fn ensure_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    if !dir.is_dir() {
        return Err(CliError { message: format!("{}: not a directory", dir.display()), code: EXIT_USAGE });
    }
    Ok(())
}

/// Run the CLI on the process arguments; returns the exit code.
pub fn main() -> i32 {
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
        Err(e) => {
            let code = if e.use_stderr() { EXIT_USAGE } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match dispatch(cli.command) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("handforce: error: {}", e.message);
            e.code
        }
    }
}

fn dispatch(cmd: Command) -> Result<(), CliError> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let w = |out: &mut std::io::StdoutLock, line: String| -> Result<(), CliError> {
        writeln!(out, "{line}").map_err(|e| CliError { message: format!("stdout: {e}"), code: 1 })
    };
    match cmd {
        Command::Problems => {
            for name in sets::names() {
                w(&mut out, name.to_string())?;
            }
        }
        Command::Solvers => {
            for name in registry::names() {
                w(&mut out, name.to_string())?;
            }
        }
        Command::Export { targets, format, out: dir } => {
            let problems = load_targets(&targets)?;
            ensure_dir(&dir)?;
            for p in &problems {
                match format {
                    ExportFormat::Json => {
                        let path = dir.join(format!("{}.json", file_stem(p.name())));
                        write_instance(p, &path)?;
                    }
                    ExportFormat::Cbf => {
                        let path = dir.join(format!("{}.{}", file_stem(p.name()), export::CBF_EXTENSION));
                        export::write_cbf(p, &path).map_err(export_error)?;
                    }
                    ExportFormat::ClarabelJson => {
                        let path = dir.join(format!("{}.{}", file_stem(p.name()), export::CLARABEL_JSON_EXTENSION));
                        export::write_clarabel_json(p, &path).map_err(export_error)?;
                    }
                }
            }
            eprintln!("wrote {} instance files to {}", problems.len(), dir.display());
        }
        Command::Solve { targets, solver, json } => {
            let names = registry::resolve(&solver)?;
            let problems = load_targets(&targets)?;
            let mut solvers = names.iter().map(|n| registry::create(n)).collect::<Result<Vec<_>, _>>()?;
            if !json {
                w(
                    &mut out,
                    format!(
                        "{:<28} {:<16} {:<15} {:>14} {:>10} {:>10} {:>5} {:>10}",
                        "instance", "solver", "status", "objective", "violation", "margin", "iter", "solve_us"
                    ),
                )?;
            }
            for p in &problems {
                for s in solvers.iter_mut() {
                    let sol = s.solve(p, None);
                    let line = if json {
                        solution_json(p.name(), &sol).to_string()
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
                    w(&mut out, line)?;
                }
            }
        }
        Command::Record { hand, duration, rate, solver, out: dir, summary_json } => {
            let opts =
                crate::record::RecordOptions { hand, duration, rate_hz: rate, solver, out: dir.clone(), summary_json };
            let summary = crate::record::run_record(&opts)?;
            w(&mut out, serde_json::to_string_pretty(&summary).expect("summary serialises"))?;
            eprintln!("recorded {} ticks in {:.1} s to {}", summary.ticks, summary.wall_seconds, dir.display());
        }
        Command::Report { out: dir, sets: set_names, solvers, repeat, limit } => {
            let names = registry::resolve(&solvers)?;
            let set_names = set_names.unwrap_or_else(|| sets::names().into_iter().map(String::from).collect());
            for name in &set_names {
                if !sets::names().contains(&name.as_str()) {
                    sets::load(name)?;
                }
            }
            crate::job::check_writable(&dir)?;
            let job = crate::job::ReportJob {
                out: dir,
                sets: set_names,
                solvers: names.iter().map(|s| s.to_string()).collect(),
                repeat,
                limit,
            };
            let index = crate::job::run_report(&job, Some(crate::job::default_trajectory()?))?;
            w(&mut out, format!("report written: {}", index.display()))?;
        }
        Command::Bench { sets: set_names, solvers, repeat, limit, warm, json, out: dir } => {
            let names = registry::resolve(&solvers)?;
            let set_names = set_names.unwrap_or_else(|| sets::names().into_iter().map(String::from).collect());
            let mut loaded = Vec::new();
            for name in &set_names {
                let mut problems = sets::load(name)?;
                if let Some(k) = limit {
                    problems.truncate(k);
                }
                loaded.push((name.clone(), problems));
            }
            ensure_dir(&dir)?;
            let config = BenchConfig { solvers: names.iter().map(|s| s.to_string()).collect(), repeat, warm };
            let mut records = Vec::new();
            for (name, problems) in &loaded {
                let bar = progress_bar(problems.len() as u64, name);
                let recs = run_set(name, problems, &config, |i| bar.set_position(i as u64))?;
                bar.finish_and_clear();
                if json {
                    for r in &recs {
                        w(&mut out, serde_json::to_string(r).expect("records serialise"))?;
                    }
                }
                records.extend(recs);
            }
            let summary = summarise(&records);
            let table = summary_table(&summary);
            if !json {
                w(&mut out, table.clone())?;
            }
            let write = |file: &str, text: String| -> Result<(), CliError> {
                let path = dir.join(file);
                std::fs::write(&path, text).map_err(|e| io_error(&path, e))
            };
            write("bench.csv", records_csv(&records))?;
            write("bench.json", serde_json::to_string_pretty(&records).expect("records serialise"))?;
            write("summary.json", serde_json::to_string_pretty(&summary).expect("summary serialises"))?;
            write("summary.txt", table)?;
            eprintln!("bench results in {}", dir.display());
        }
    }
    Ok(())
}

/// A progress bar on stderr (drawn only when stderr is a terminal).
pub fn progress_bar(len: u64, label: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>14} [{bar:40}] {pos}/{len} {elapsed}")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}
