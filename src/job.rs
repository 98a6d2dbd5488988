//! The main job, `handforce report`: benchmark every solver on every built-in set and write
//! the report (SVG plots, index.html, index.md) into one folder.

use std::path::{Path, PathBuf};

use handforce_solvers::registry::Registry;

use crate::bench::{run_set, summarise, BenchConfig, BenchRecord};
use crate::progress::Progress;
use crate::report::{solver_margins_from_records, write_report, ReportInputs, TrajectoryData};
use crate::{sets, Error};

/// Options of the main job.
#[derive(Debug, Clone)]
pub struct ReportJob {
    /// Output folder.
    pub out: PathBuf,
    /// Problem sets to benchmark.
    pub sets: Vec<String>,
    /// Solvers (names of the registry the job is given).
    pub solvers: Vec<String>,
    /// Repeats per (solver, instance).
    pub repeat: usize,
    /// At most this many instances per set.
    pub limit: Option<usize>,
}

/// The set whose consecutive ticks get a warm-started pass (the controller's view).
pub const WARM_SET: &str = sets::paper_ellipse::NAME;

/// How many of its first ticks the warm pass solves (bounded by the job's `limit`).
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

/// Run the job with the solvers of `registry`; returns the path of `index.html`.
pub fn run_report(
    job: &ReportJob,
    registry: &Registry,
    trajectory: Option<TrajectoryData>,
    progress: &mut dyn Progress,
) -> Result<PathBuf, Error> {
    let config = BenchConfig { solvers: job.solvers.clone(), repeat: job.repeat, warm: false };
    let mut records: Vec<BenchRecord> = Vec::new();
    let warm_ticks = job.limit.unwrap_or(usize::MAX).min(WARM_TICKS);
    let mut warm_problems = Vec::new();
    for name in &job.sets {
        let mut problems = sets::load(name)?;
        if let Some(k) = job.limit {
            problems.truncate(k);
        }
        records.extend(run_set(name, &problems, &config, registry, progress)?);
        if name == WARM_SET {
            problems.truncate(warm_ticks);
            warm_problems = problems;
        }
    }
    // the controller's view: the same solvers on the same ticks, warm-started from tick to tick
    let mut warm_records = Vec::new();
    if !warm_problems.is_empty() {
        let warm = BenchConfig { warm: true, ..config.clone() };
        warm_records = run_set(&format!("{WARM_SET} (warm)"), &warm_problems, &warm, registry, progress)?;
        for r in &mut warm_records {
            r.set = WARM_SET.to_string();
        }
    }
    let summary = summarise(&records);
    let solver_margins = trajectory
        .as_ref()
        .and_then(|t| solver_margins_from_records(&records, WARM_SET, Some(&t.time_s)))
        .or_else(|| solver_margins_from_records(&records, WARM_SET, None));
    let inputs = ReportInputs {
        title: "handforce: force distribution solvers on the paper's hand".into(),
        configuration: vec![
            ("problem sets".into(), job.sets.join(", ")),
            ("solvers".into(), job.solvers.join(", ")),
            ("repeats per (solver, instance)".into(), format!("{} (median solve time, interleaved)", job.repeat)),
            ("instances per set".into(), job.limit.map_or("all".into(), |k| format!("first {k}"))),
            ("timing".into(), "solve only; setup (workspace, conic data) reported separately".into()),
            (
                "warm pass".into(),
                if warm_records.is_empty() {
                    "none (the set is not in the run)".into()
                } else {
                    format!(
                        "first {warm_ticks} ticks of {WARM_SET}, each solve started from the same solver's previous forces"
                    )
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
        solvers: registry.entries().to_vec(),
        ..Default::default()
    };
    let files = write_report(&job.out, &inputs)?;
    Ok(files.index_html)
}

/// The trajectory figures of the default run (the recording behind the `paper-ellipse`
/// set, simulated once per process), with four snapshots as in the paper's Fig. 3.
pub fn default_trajectory() -> Result<TrajectoryData, Error> {
    let (hand, rec) = sets::paper_ellipse::recording()?;
    Ok(crate::record::trajectory_data(hand, rec, 4))
}

/// Whether `dir` can be written (created if missing).
pub fn check_writable(dir: &Path) -> Result<(), Error> {
    crate::error::ensure_dir(dir)
}
