//! The generated report: SVG plots, `index.html` and `index.md` in one folder.
//!
//! [`write_report`] takes plain data ([`ReportInputs`]: bench records and, optionally, a
//! simulated motion) and writes
//!
//! 1. the object barycenter, reference vs actual, in the ellipse plane and the tracking error
//!    over time (the paper's Fig. 4);
//! 2. the tendon tensions, one panel per finger, tendons by their names in the hand file
//!    (the paper's Figs. 5-6 show one finger);
//! 3. the hand and the object at a few instants, in an oblique projection (Fig. 3);
//! 4. Dolan-More performance profiles of solve time ([`profile`]);
//! 5. the solve-time distribution of each solver on each set but the scale sets (empirical
//!    CDF, log axis);
//! 6. iterations and optimality gap per solver and set (box plots, the gap on a log axis);
//! 7. feasibility: the smallest margin per solver along the trajectory, the contact margins
//!    (one panel per finger);
//! 8. the cost of growth: median solve time and iterations vs problem size (e, and the number
//!    of barrier terms), log-log, cold and warm, with each solver's fitted exponent: over the
//!    scale sets (`scale-f2` ... `scale-f10`, one family of hands) when the run has them,
//!    else over every set;
//! 9. the controller's view: cold against warm-started solve times on consecutive ticks of
//!    the trajectory, with the 1 kHz budget ([`warm`]);
//!
//! and an index (HTML and Markdown) that opens with what was run and what it found, then the
//! summary tables, the figures with captions, the plots that could not be drawn and why, and
//! the configuration, versions and machine. Every plot has a title, axis labels with units
//! and a legend; a solver has the same colour in every plot ([`plots::Palette`]). Apart from
//! the timings themselves the output is a pure function of the inputs (no timestamps,
//! stable ordering).

#![allow(non_snake_case)]

pub mod data;
mod figures;
mod motion;
pub mod page;
pub mod plots;
pub mod profile;
pub mod scene;
pub mod stats;
pub mod warm;

use std::path::{Path, PathBuf};

pub use data::{
    solver_margins_from_records, BudgetData, BudgetRuns, BudgetSeries, DynamicData, DynamicRun, NamedSeries, Plane,
    ReportInputs, ReportOptions, Segment, SegmentKind, SizeAxis, Snapshot, SolverMarginSeries, SolverMargins, Sphere,
    SphereKind, TickAxis, TrajectoryData, ViewAngles,
};
pub use motion::trajectory_data;
pub use profile::{is_success, PerformanceProfile};

use crate::bench::summarise;

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file or the folder could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Drawing failed.
    #[error("cannot draw figure {figure}: {message}")]
    Plot {
        /// Which figure.
        figure: String,
        /// plotters' message.
        message: String,
    },
    /// The inputs are inconsistent (e.g. a series whose length differs from `time_s`).
    #[error("invalid report input {field}: {reason}")]
    Input {
        /// The offending field, e.g. `trajectory.tensions[2] (tendon 3)`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// The part of the index a figure belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Section {
    /// The simulated motion (the paper's Figs. 3-6).
    Trajectory,
    /// Solver comparison: speed, iterations, accuracy, growth.
    Solvers,
    /// Feasibility: margins along the motion.
    Feasibility,
    /// The paper's dynamic optimisation: y by eq. (32) or on a budget, against converged.
    Dynamic,
}

impl Section {
    /// Sections in index order.
    pub const ALL: [Section; 4] = [Section::Trajectory, Section::Solvers, Section::Feasibility, Section::Dynamic];
    /// Heading in the index.
    pub fn heading(self) -> &'static str {
        match self {
            Section::Trajectory => "The motion (paper Figs. 3-6)",
            Section::Solvers => "Solver comparison",
            Section::Feasibility => "Feasibility",
            Section::Dynamic => "Dynamic optimisation (paper section V, eq. 32)",
        }
    }
}

/// A figure written into the report folder.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureInfo {
    /// File name inside the report folder, e.g. `fig_performance_profile.svg`.
    pub file: String,
    /// Index section.
    pub section: Section,
    /// Title.
    pub title: String,
    /// Caption (what is shown, units, clamped values).
    pub caption: String,
}

/// A figure that was not drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    /// Index section.
    pub section: Section,
    /// Title of the missing figure.
    pub title: String,
    /// Why (which data was missing).
    pub reason: String,
}

/// What [`write_report`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFiles {
    /// `dir/index.html`.
    pub index_html: PathBuf,
    /// `dir/index.md`.
    pub index_md: PathBuf,
    /// The SVG files, in index order.
    pub figures: Vec<FigureInfo>,
    /// Figures not drawn for lack of data.
    pub skipped: Vec<Skipped>,
    /// The opening paragraph, one finding per entry.
    pub findings: Vec<String>,
}

fn write(path: PathBuf, text: &str) -> Result<PathBuf, ReportError> {
    handforce_problems::io::write_atomic(&path, text.as_bytes())
        .map_err(|source| ReportError::Io { path: path.clone(), source })?;
    Ok(path)
}

/// Write the report into `dir` (created if missing; files of the same names are replaced,
/// and an earlier report's figures that this one does not draw are removed): one SVG per
/// figure, `index.html` and `index.md`. Inconsistent inputs give
/// [`ReportError::Input`] before anything is written.
pub fn write_report(dir: &Path, inputs: &ReportInputs) -> Result<ReportFiles, ReportError> {
    let figs = figures::build(inputs)?;
    let computed;
    let summary = if inputs.summary.is_empty() {
        computed = summarise(&inputs.records);
        &computed[..]
    } else {
        &inputs.summary[..]
    };
    let findings = page::findings(inputs);
    let palette = figures::palette(inputs);
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.to_path_buf(), source })?;
    for f in &figs.figures {
        write(dir.join(&f.info.file), &f.svg)?;
    }
    let infos: Vec<FigureInfo> = figs.figures.iter().map(|f| f.info.clone()).collect();
    let content = page::PageContent {
        inputs,
        summary,
        findings: &findings,
        figures: &infos,
        skipped: &figs.skipped,
        palette: &palette,
    };
    let doc = page::document(&content);
    let index_html = write(dir.join("index.html"), &doc.html())?;
    let index_md = write(dir.join("index.md"), &doc.markdown())?;
    remove_stale_figures(dir, &infos)?;
    Ok(ReportFiles { index_html, index_md, figures: infos, skipped: figs.skipped, findings })
}

/// Remove the figures (`fig_*.svg`) of an earlier report in `dir` that this one did not
/// write, so that a reused folder holds only what its index shows.
fn remove_stale_figures(dir: &Path, written: &[FigureInfo]) -> Result<(), ReportError> {
    let io = |path: &Path, source| ReportError::Io { path: path.to_path_buf(), source };
    for entry in std::fs::read_dir(dir).map_err(|e| io(dir, e))? {
        let path = entry.map_err(|e| io(dir, e))?.path();
        let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        let figure = name.starts_with("fig_") && name.ends_with(".svg");
        if figure && path.is_file() && !written.iter().any(|f| f.file == name) {
            std::fs::remove_file(&path).map_err(|e| io(&path, e))?;
        }
    }
    Ok(())
}
