//! Exporters of the exact conic form of `min_y V(y)` (eq. 30): the Conic Benchmark Format
//! (CBF, version 3) and Clarabel's own JSON problem file.
//!
//! Both write the one conic program built by [`handforce_problems::problem::conic::ConicForm`]
//! (docs/model.md, section 3): with the barrier of eqs. (28)-(29) and the Table-I rows of
//! eq. (25) written through epigraph variables and rotated cones, its optimal value *equals*
//! min V of handforce's barrier cost, and its `y` variables are the minimiser. No second
//! copy of the problem is built here.
//!
//! # Scaling ([`Scaling`])
//!
//! Every barrier term of the form carries two positive scales (`TermScale` in
//! `handforce_problems::problem::conic`) that leave the optimum and the minimiser unchanged but
//! decide the conditioning. With the uniform scale kappa, terms far inside Omega sit where
//! the standard-cone forms of the rotated cones lose digits to cancellation, and an
//! interior-point solver stops far from min V on them (the README's section on `export`
//! gives the accuracies reached). The form balanced at newton-ls's minimiser
//! ([`Scaling::AtMinimiser`], the default: `TermScale::at_sigma` of every sigma) puts every
//! term where its cone is well conditioned. So the exporters write the balanced form unless
//! told otherwise; the files say which scaling they carry. Building it runs handforce's
//! `newton-ls` once. Known limit: on the grossly overloaded `finger/infeasible-*` instances
//! (V ~ 5e9) Clarabel with its default settings solves neither form accurately;
//! `clarabel-socp` certifies them by dividing its objective by V/1e3 with Clarabel's
//! equilibration off (`handforce_solvers::clarabel::socp`, "Scaling").
//!
//! The files carry the form with every square in a cone (`SquareOfV::Cone`: 5 variables,
//! 12 rows and 3 cones per barrier term), because CBF has no quadratic objective; both files
//! hold the same program. `clarabel-socp` itself solves the slimmer form with the squares in
//! a diagonal P (`SquareOfV::Objective`, 4, 9 and 2), which has the same optimum.
//!
//! # CBF (`.cbf`)
//!
//! Clarabel's `min q'x + c  s.t.  A x + s = b, s in K` is written as CBF's
//! `min q'x + c  s.t.  A' x + b' in K'` with `A' = -A`, `b' = b` and the cones mapped
//! Zero -> `L=`, Nonnegative -> `L+`, SecondOrder -> `Q` (CBF's quadratic cone is
//! `{x : x_1 >= ||(x_2, .., x_d)||}`, the bound first, as in Clarabel). All variables are
//! free (`VAR n 1` / `F n`). Zero coefficients are omitted, and so is `OBJBCOORD` when the
//! constant is 0 (some readers, e.g. SCIP-SDP's, reject it). `#` comment lines after `VER`
//! give the instance name and digest, the statement that the optimal value equals min V,
//! the scaling, newton-ls's V as a reference, the indices of y in x, and every variable's
//! name. Numbers
//! are written in the shortest round-trip scientific notation.
//!
//! # Clarabel JSON (`.clarabel.json`)
//!
//! The file of Clarabel's `DefaultSolver::save_to_file` (serde feature of clarabel 0.11.1):
//! `P` (zero), `q`, `A`, `b`, `cones` and Clarabel's settings, loadable with
//! `DefaultSolver::load_from_file` in Rust or `clarabel.load_from_file` in Python. The
//! settings stored are those of handforce's `clarabel-socp` tight passes
//! ([`ClarabelSettings::default`]: gap and feasibility tolerances 1e-10, step fraction 0.95),
//! used by the loader unless it is given other settings. Clarabel's format has no objective
//! constant; the min-V form has none (a form with one gives [`ExportError::Constant`]).
//! handforce adds one key, `handforce` ([`CLARABEL_METADATA_KEY`]), which Clarabel's loader
//! ignores: `instance`, `instance_digest`, `y_indices` (0-based, `x[y_indices[j]] = y[j]`, as the CBF comments
//! give them), `scaling`, `reference_v_newton_ls` and a sentence saying the optimum is min V.
//!
//! # QP (`.npz`)
//!
//! [`write_qp`] writes the polyhedral QP of `osqp-qp` (`handforce_solvers::qp`, the default
//! `QpFormulation`: mid-range objective, inscribed pyramids) in the container of qpsolvers'
//! `Problem.save` (what `np.savez` writes, [`crate::npz`]; the format of qpbenchmark's test
//! sets): `minimise 1/2 x'Px + q'x  s.t.  Gx <= h` over x = y, with `P` (e x e), `q` (e),
//! `G` (m x e), `h` (m) as float64 and `A`, `b`, `lb`, `ub` as `None` (no equality or bound
//! rows). `qpsolvers.Problem.load(path)` reads it. Two more keys, which `Problem.load`
//! ignores: `instance` (the name, a 0-d string), `instance_digest` (0-d string) and
//! `objective_constant` (0-d: J at y = 0, so that `J = 1/2 x'Px + q'x + objective_constant`
//! is `osqp-qp`'s objective).
//!
//! # The instance digest
//!
//! Every export names its instance and gives its digest
//! ([`handforce_problems::problem::instance::digest`]: FNV-1a of the instance's compact
//! JSON). An outside solver's answer that copies it as `instance_digest` is checked by
//! `score` against the instance it is judged on, so an answer to an older version of an
//! instance (a recorded set re-simulated since the export) is an error row, not a gap.

#![allow(non_snake_case)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clarabel::solver::SolverJSONReadWrite;
use handforce_problems::problem::conic::{ConeKind, ConicForm};
use handforce_problems::{ForceSolver, InternalForceProblem, ProblemError};
use handforce_solvers::clarabel::{ClarabelData, ClarabelSettings};
use handforce_solvers::newton::NewtonLineSearch;
use handforce_solvers::qp::{PolyhedralQp, QpFormulation};

use crate::npz::NpyArray;
use thiserror::Error;

/// File extension of CBF exports (without the dot).
pub const CBF_EXTENSION: &str = "cbf";

/// File extension of Clarabel-JSON exports (without the leading dot).
pub const CLARABEL_JSON_EXTENSION: &str = "clarabel.json";

/// File extension of QP exports (without the dot).
pub const QP_EXTENSION: &str = "npz";

/// What [`ExportError`] names as the file when the export goes to a string ([`cbf_string`]).
pub const IN_MEMORY: &str = "(in memory)";

/// Why an export failed. Every message is one line and starts with the file.
#[derive(Debug, Error)]
pub enum ExportError {
    /// The conic form of the instance could not be built.
    #[error("{}: cannot build the conic form of {instance}: {source}", file.display())]
    Form {
        /// The file being written.
        file: PathBuf,
        /// Instance name.
        instance: String,
        /// What the builder said.
        #[source]
        source: ProblemError,
    },
    /// A coefficient of the form is NaN or infinite (no file format can carry it).
    #[error("{}: non-finite {what} ({value}) in the conic form of {instance}", file.display())]
    NonFinite {
        /// The file being written.
        file: PathBuf,
        /// Instance name.
        instance: String,
        /// Which coefficient, e.g. `A[3, 7]`.
        what: String,
        /// The value.
        value: f64,
    },
    /// The form has an objective constant, which Clarabel's file format cannot hold.
    #[error("{}: Clarabel's JSON has no objective constant, the form of {instance} has {constant}", file.display())]
    Constant {
        /// The file being written.
        file: PathBuf,
        /// Instance name.
        instance: String,
        /// The constant.
        constant: f64,
    },
    /// Clarabel refused the data (dimensions or settings).
    #[error("{}: Clarabel rejected the data of {instance}: {message}", file.display())]
    Clarabel {
        /// The file being written.
        file: PathBuf,
        /// Instance name.
        instance: String,
        /// Clarabel's message.
        message: String,
    },
    /// The output folder could not be made.
    #[error(transparent)]
    Dir(#[from] handforce_problems::io::DirError),
    /// Writing an instance file failed (its error names the file).
    #[error(transparent)]
    Instance(#[from] ProblemError),
    /// The polyhedral QP of the instance could not be built, or not stored.
    #[error("{}: cannot write the QP of {instance}: {message}", file.display())]
    Qp {
        /// The file being written.
        file: PathBuf,
        /// Instance name.
        instance: String,
        /// What went wrong.
        message: String,
    },
    /// Creating or writing the file failed.
    #[error("{}: cannot write: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// Which barrier-term scales the exported form carries (module docs). The optimal value
/// and the minimiser are the same for both; only the conditioning differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scaling {
    /// `c = d = kappa` for every term ([`ConicForm::min_v`]).
    Uniform,
    /// Balanced at newton-ls's minimiser y*: `TermScale::at_sigma(sigma_i(y*))` for every
    /// term ([`ConicForm::min_v_scaled`] with [`ConicForm::term_scales_at`]). Falls back to
    /// the uniform scales if newton-ls returns a non-finite y.
    #[default]
    AtMinimiser,
}

impl Scaling {
    /// One line for the files' comments.
    fn describe(self) -> &'static str {
        match self {
            Scaling::Uniform => "uniform barrier-term scales c = d = kappa (ConicForm::min_v)",
            Scaling::AtMinimiser => {
                "barrier-term scales balanced at newton-ls's minimiser (TermScale::at_sigma); \
                 any positive scales give the same optimum"
            }
        }
    }
}

/// The form an export writes, with what its comments say.
struct Exported {
    form: ConicForm,
    /// The scaling actually used (AtMinimiser falls back to Uniform).
    scaling: Scaling,
    /// newton-ls's V, when it was run.
    reference_value: Option<f64>,
}

fn exported(problem: &InternalForceProblem, scaling: Scaling) -> Result<Exported, ProblemError> {
    if scaling == Scaling::AtMinimiser && problem.num_constraints() > 0 {
        let sol = NewtonLineSearch::default().solve(problem, None);
        if sol.y.iter().all(|v| v.is_finite()) {
            let scales = ConicForm::term_scales_at(problem, &sol.y)?;
            let form = ConicForm::min_v_scaled(problem, &scales)?;
            return Ok(Exported { form, scaling, reference_value: Some(sol.objective) });
        }
    }
    Ok(Exported { form: ConicForm::min_v(problem)?, scaling: Scaling::Uniform, reference_value: None })
}

/// The exact conic form of `min_y V(y)` (eq. 30) that the exporters write with `scaling`:
/// the same data a [`write_cbf_with`] or [`write_clarabel_json_with`] file holds (for
/// reading y back with [`ConicForm::extract_y`], or a feasible point with
/// [`ConicForm::lift`]).
pub fn conic_form(problem: &InternalForceProblem, scaling: Scaling) -> Result<ConicForm, ProblemError> {
    exported(problem, scaling).map(|e| e.form)
}

fn check_finite(form: &ConicForm, file: &Path, instance: &str) -> Result<(), ExportError> {
    let bad = |what: String, value: f64| ExportError::NonFinite {
        file: file.to_path_buf(),
        instance: instance.to_string(),
        what,
        value,
    };
    if !form.constant.is_finite() {
        return Err(bad("objective constant".into(), form.constant));
    }
    if let Some((j, &v)) = form.q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(bad(format!("q[{j}]"), v));
    }
    if let Some((i, &v)) = form.b.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(bad(format!("b[{i}]"), v));
    }
    if let Some((i, j, v)) = form.A.triplets().find(|t| !t.2.is_finite()) {
        return Err(bad(format!("A[{i}, {j}]"), v));
    }
    Ok(())
}

fn cbf_cone(kind: ConeKind) -> &'static str {
    match kind {
        ConeKind::Zero => "L=",
        ConeKind::Nonnegative => "L+",
        ConeKind::SecondOrder => "Q",
    }
}

/// The CBF text of `ex` (module docs), after the finiteness check.
fn cbf_text(problem: &InternalForceProblem, ex: &Exported, file: &Path) -> Result<String, ExportError> {
    let form = &ex.form;
    check_finite(form, file, problem.name())?;
    let (n, m) = (form.num_vars(), form.num_rows());
    let mut s = String::new();
    // `write!` into a String cannot fail.
    let mut line = |text: std::fmt::Arguments| {
        let _ = s.write_fmt(text);
        s.push('\n');
    };
    line(format_args!("VER"));
    line(format_args!("3"));
    line(format_args!(""));
    line(format_args!("# handforce instance {}", problem.name().replace(['\n', '\r'], " ")));
    line(format_args!("# instance digest {}", handforce_problems::problem::instance::digest(problem)));
    line(format_args!("# exact conic form of min_y V(y) (handforce's barrier cost, eq. 30 of Gabiccini et al.):"));
    line(format_args!("# the optimal value of this program equals min V, its y variables are the minimiser"));
    line(format_args!("# {}", ex.scaling.describe()));
    if let Some(v) = ex.reference_value {
        line(format_args!("# reference: newton-ls V = {v:e}"));
    }
    line(format_args!("# {n} variables, {m} constraint rows, dim(y) = {}", form.y_indices.len()));
    let ys: Vec<String> = form.y_indices.iter().map(|i| i.to_string()).collect();
    line(format_args!("# y indices (0-based, x[y_indices[j]] = y[j]): {}", ys.join(" ")));
    for (j, v) in form.variables.iter().enumerate() {
        line(format_args!("# x[{j}] {}", v.name.replace(['\n', '\r'], " ")));
    }
    line(format_args!(""));
    line(format_args!("OBJSENSE"));
    line(format_args!("MIN"));
    line(format_args!(""));
    line(format_args!("VAR"));
    line(format_args!("{n} 1"));
    line(format_args!("F {n}"));
    line(format_args!(""));
    let cones: Vec<_> = form.cones.iter().filter(|c| c.dim > 0).collect();
    if !cones.is_empty() {
        line(format_args!("CON"));
        line(format_args!("{m} {}", cones.len()));
        for c in &cones {
            line(format_args!("{} {}", cbf_cone(c.kind), c.dim));
        }
        line(format_args!(""));
    }
    let obj: Vec<(usize, f64)> = form.q.iter().copied().enumerate().filter(|(_, v)| *v != 0.0).collect();
    if !obj.is_empty() {
        line(format_args!("OBJACOORD"));
        line(format_args!("{}", obj.len()));
        for (j, v) in obj {
            line(format_args!("{j} {v:e}"));
        }
        line(format_args!(""));
    }
    if form.constant != 0.0 {
        line(format_args!("OBJBCOORD"));
        line(format_args!("{:e}", form.constant));
        line(format_args!(""));
    }
    let a: Vec<(usize, usize, f64)> = form.A.triplets().filter(|t| t.2 != 0.0).collect();
    if !a.is_empty() {
        line(format_args!("ACOORD"));
        line(format_args!("{}", a.len()));
        for (i, j, v) in a {
            line(format_args!("{i} {j} {:e}", -v));
        }
        line(format_args!(""));
    }
    let b: Vec<(usize, f64)> = form.b.iter().copied().enumerate().filter(|(_, v)| *v != 0.0).collect();
    if !b.is_empty() {
        line(format_args!("BCOORD"));
        line(format_args!("{}", b.len()));
        for (i, v) in b {
            line(format_args!("{i} {v:e}"));
        }
        line(format_args!(""));
    }
    Ok(s)
}

fn form_error(file: &Path, problem: &InternalForceProblem, source: ProblemError) -> ExportError {
    ExportError::Form { file: file.to_path_buf(), instance: problem.name().to_string(), source }
}

/// The CBF (version 3) text of the exact conic form of `min_y V(y)` (eq. 30) with
/// `scaling` (module docs). Errors name the file [`IN_MEMORY`].
pub fn cbf_string_with(problem: &InternalForceProblem, scaling: Scaling) -> Result<String, ExportError> {
    let file = Path::new(IN_MEMORY);
    let ex = exported(problem, scaling).map_err(|e| form_error(file, problem, e))?;
    cbf_text(problem, &ex, file)
}

/// [`cbf_string_with`] with the default [`Scaling::AtMinimiser`].
pub fn cbf_string(problem: &InternalForceProblem) -> Result<String, ExportError> {
    cbf_string_with(problem, Scaling::default())
}

/// Write the CBF file of `problem` (see [`cbf_string_with`]) to `path`.
pub fn write_cbf_with(problem: &InternalForceProblem, path: &Path, scaling: Scaling) -> Result<(), ExportError> {
    let ex = exported(problem, scaling).map_err(|e| form_error(path, problem, e))?;
    let text = cbf_text(problem, &ex, path)?;
    handforce_problems::io::write_atomic(path, text.as_bytes())
        .map_err(|source| ExportError::Io { file: path.to_path_buf(), source })
}

/// [`write_cbf_with`] with the default [`Scaling::AtMinimiser`].
pub fn write_cbf(problem: &InternalForceProblem, path: &Path) -> Result<(), ExportError> {
    write_cbf_with(problem, path, Scaling::default())
}

/// Write the exact conic form of `min_y V(y)` (eq. 30) with `scaling` as the JSON file of
/// Clarabel's `DefaultSolver::save_to_file` (module docs), with handforce's tight Clarabel
/// settings ([`ClarabelSettings::default`]) stored in it.
pub fn write_clarabel_json_with(
    problem: &InternalForceProblem,
    path: &Path,
    scaling: Scaling,
) -> Result<(), ExportError> {
    let ex = exported(problem, scaling).map_err(|e| form_error(path, problem, e))?;
    let form = &ex.form;
    check_finite(form, path, problem.name())?;
    if form.constant != 0.0 {
        return Err(ExportError::Constant {
            file: path.to_path_buf(),
            instance: problem.name().to_string(),
            constant: form.constant,
        });
    }
    let solver = ClarabelData::new(form).solver(ClarabelSettings::default().to_clarabel()).map_err(|e| {
        ExportError::Clarabel {
            file: path.to_path_buf(),
            instance: problem.name().to_string(),
            message: e.to_string().replace('\n', " "),
        }
    })?;
    let io = |source| ExportError::Io { file: path.to_path_buf(), source };
    let raw = clarabel_file_text(&solver, path).map_err(io)?;
    let text = with_metadata(&raw, clarabel_metadata(problem, &ex)).map_err(io)?;
    handforce_problems::io::write_atomic(path, text.as_bytes()).map_err(io)
}

/// What Clarabel's `save_to_file` writes for `solver`: it only writes to a `File`, so it
/// writes to a scratch file beside `path` (removed after) and the text is read back.
fn clarabel_file_text(solver: &clarabel::solver::DefaultSolver<f64>, path: &Path) -> std::io::Result<String> {
    use std::io::{Read, Seek};
    let name = path.file_name().map_or("export".into(), |n| n.to_string_lossy().into_owned());
    let scratch = path.with_file_name(format!(".{name}.{}.clarabel-raw", std::process::id()));
    let result = (|| {
        let mut file = std::fs::OpenOptions::new().read(true).write(true).create(true).truncate(true).open(&scratch)?;
        solver.save_to_file(&mut file)?;
        file.rewind()?;
        let mut text = String::new();
        file.read_to_string(&mut text)?;
        Ok(text)
    })();
    let _ = std::fs::remove_file(&scratch);
    result
}

/// Key of the metadata object in a Clarabel-JSON export (module docs).
pub const CLARABEL_METADATA_KEY: &str = "handforce";

/// What a Clarabel-JSON export says about itself (module docs): the instance, which
/// variables are y, the scaling, newton-ls's V.
fn clarabel_metadata(problem: &InternalForceProblem, ex: &Exported) -> serde_json::Value {
    serde_json::json!({
        "instance": problem.name(),
        "instance_digest": handforce_problems::problem::instance::digest(problem),
        "optimum": "the optimal value of this program equals min V; its y variables are the minimiser",
        "y_indices": ex.form.y_indices,
        "scaling": ex.scaling.describe(),
        "reference_v_newton_ls": ex.reference_value.filter(|v| v.is_finite()),
    })
}

/// `text`, a JSON object, with `metadata` added under [`CLARABEL_METADATA_KEY`].
fn with_metadata(text: &str, metadata: serde_json::Value) -> std::io::Result<String> {
    let mut value: serde_json::Value = serde_json::from_str(text).map_err(std::io::Error::other)?;
    let object = value.as_object_mut().ok_or_else(|| std::io::Error::other("Clarabel wrote no JSON object"))?;
    object.insert(CLARABEL_METADATA_KEY.to_string(), metadata);
    serde_json::to_string(&value).map_err(std::io::Error::other)
}

/// [`write_clarabel_json_with`] with the default [`Scaling::AtMinimiser`].
pub fn write_clarabel_json(problem: &InternalForceProblem, path: &Path) -> Result<(), ExportError> {
    write_clarabel_json_with(problem, path, Scaling::default())
}

/// The file formats of `handforce export`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// The documented handforce instance JSON (`.json`).
    Json,
    /// The exact conic form of min V in the Conic Benchmark Format (`.cbf`).
    Cbf,
    /// The same conic form in the file format of Clarabel's `save_to_file` (`.clarabel.json`).
    ClarabelJson,
    /// The polyhedral QP of `osqp-qp` in qpsolvers' `Problem.save` container (`.npz`).
    Qp,
}

impl Format {
    /// File extension, without the leading dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Json => "json",
            Format::Cbf => CBF_EXTENSION,
            Format::ClarabelJson => CLARABEL_JSON_EXTENSION,
            Format::Qp => QP_EXTENSION,
        }
    }
}

/// The file of `instance` in an export folder: its name with `/` replaced by `_`, then the
/// extension of `format`.
pub fn file_name(instance: &str, format: Format) -> String {
    format!("{}.{}", instance.replace('/', "_"), format.extension())
}

/// `handforce export`: write every problem to `dir` (created if missing) in `format`, one
/// file per instance named by [`file_name`]; returns the number of files written.
pub fn export_all(problems: &[InternalForceProblem], format: Format, dir: &Path) -> Result<usize, ExportError> {
    handforce_problems::io::ensure_dir(dir)?;
    for p in problems {
        let path = dir.join(file_name(p.name(), format));
        match format {
            Format::Json => handforce_problems::problem::instance::write_instance(p, &path)?,
            Format::Cbf => write_cbf(p, &path)?,
            Format::ClarabelJson => write_clarabel_json(p, &path)?,
            Format::Qp => write_qp(p, &path)?,
        }
    }
    Ok(problems.len())
}

/// The bytes of the `.npz` file of the polyhedral QP of `osqp-qp` (its default
/// [`QpFormulation`]) for `problem` (module docs, "QP"). Errors name `file`.
pub fn qp_npz_bytes(problem: &InternalForceProblem, file: &Path) -> Result<Vec<u8>, ExportError> {
    let error =
        |message: String| ExportError::Qp { file: file.to_path_buf(), instance: problem.name().to_string(), message };
    let qp = PolyhedralQp::build(problem, &QpFormulation::default()).map_err(|e| error(e.to_string()))?;
    let (e, m) = (qp.num_variables(), qp.num_rows());
    // nalgebra stores columns; the file wants rows
    let P: Vec<f64> = qp.P.transpose().iter().copied().collect();
    let G: Vec<f64> = qp.A.transpose().iter().copied().collect();
    let values = [("P", &P[..]), ("q", qp.q.as_slice()), ("G", &G[..]), ("h", qp.u.as_slice())];
    if let Some((name, v)) = values.iter().find_map(|(n, d)| d.iter().find(|v| !v.is_finite()).map(|v| (n, v))) {
        return Err(error(format!("non-finite entry {v} in {name}")));
    }
    let constant = [qp.constant];
    crate::npz::npz_bytes(&[
        ("P", NpyArray::F64 { shape: vec![e, e], data: &P }),
        ("q", NpyArray::F64 { shape: vec![e], data: qp.q.as_slice() }),
        ("G", NpyArray::F64 { shape: vec![m, e], data: &G }),
        ("h", NpyArray::F64 { shape: vec![m], data: qp.u.as_slice() }),
        ("A", NpyArray::None),
        ("b", NpyArray::None),
        ("lb", NpyArray::None),
        ("ub", NpyArray::None),
        ("instance", NpyArray::Str(problem.name())),
        ("instance_digest", NpyArray::Str(&handforce_problems::problem::instance::digest(problem))),
        ("objective_constant", NpyArray::F64 { shape: vec![], data: &constant }),
    ])
    .map_err(error)
}

/// Write the `.npz` file of the polyhedral QP of `problem` (see [`qp_npz_bytes`]) to `path`.
pub fn write_qp(problem: &InternalForceProblem, path: &Path) -> Result<(), ExportError> {
    let bytes = qp_npz_bytes(problem, path)?;
    handforce_problems::io::write_atomic(path, &bytes)
        .map_err(|source| ExportError::Io { file: path.to_path_buf(), source })
}
