//! The instance file: the public, documented JSON form of an [`InternalForceProblem`].
//!
//! ```text
//! {
//!   "format": "handforce.instance", "version": 1, "name": "finger/000",
//!   "particular": [..N..],                 // f_p = G_K^R F^B (eq. 21)
//!   "internal_basis": [[..e..], ..N rows], // E (eq. 23)
//!   "kappa": 0.05, "norm_smoothing": 1e-3, // margin (N); eps of ||x||_eps (0 = none)
//!   "contacts": [{"name", "force": [ix,iy,iz], "moment": [..], "normal": iz,
//!                 "mu", "torsion_mu" (or null), "f_min", "f_max",
//!                 "weights": [max force, min normal, friction]}],
//!   "tendons": [{"name", "index", "t_min", "t_max", "weights": [max, min]}],
//!   "grasp_matrix": [[..N..], ..6n rows],  // provenance: Gbar
//!   "stiffness": [..N..] or [[..N..]..],   // provenance: Kbar (diagonal or full)
//!   "wrench": [..6n..]                     // provenance: F^B
//! }
//! ```
//! Indices are 0-based into fbar. More keys are allowed and ignored (for example
//! `reference_optimum`, which [`Instance::reference`] reads when present). Non-finite
//! numbers written as `NaN`/`Infinity` (as Python's `json` does) are recognised so that the
//! error can name the field.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use crate::error::ProblemError;
use crate::problem::{ContactLimits, InternalForceProblem, ProblemData, Provenance, Stiffness, TendonLimits};

/// The `format` key.
pub const FORMAT: &str = "handforce.instance";
/// The `version` key.
pub const VERSION: i64 = 1;

/// An optimum recorded in the file by an outside solver (`reference_optimum`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceOptimum {
    /// min V.
    pub objective: f64,
    /// argmin V.
    pub y: Vec<f64>,
    /// How it was computed.
    #[serde(default)]
    pub how: String,
}

/// A loaded instance file.
#[derive(Debug, Clone)]
pub struct Instance {
    /// The validated problem.
    pub problem: InternalForceProblem,
    /// `reference_optimum`, when the file has one.
    pub reference: Option<ReferenceOptimum>,
}

/// A number that may also have been written as `NaN` / `Infinity` / `-Infinity`.
#[derive(Debug, Clone, Copy)]
struct Num(f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            N(f64),
            S(String),
        }
        match Either::deserialize(d)? {
            Either::N(v) => Ok(Num(v)),
            Either::S(s) => match s.as_str() {
                "NaN" => Ok(Num(f64::NAN)),
                "Infinity" => Ok(Num(f64::INFINITY)),
                "-Infinity" => Ok(Num(f64::NEG_INFINITY)),
                _ => Err(serde::de::Error::custom(format!("expected a number, found string {s:?}"))),
            },
        }
    }
}

#[derive(Deserialize)]
struct RawContact {
    name: String,
    force: Vec<usize>,
    #[serde(default)]
    moment: Vec<usize>,
    normal: usize,
    mu: Num,
    #[serde(default)]
    torsion_mu: Option<Num>,
    f_min: Num,
    f_max: Num,
    weights: [Num; 3],
}

#[derive(Deserialize)]
struct RawTendon {
    name: String,
    index: usize,
    t_min: Num,
    t_max: Num,
    weights: [Num; 2],
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawStiffness {
    Diagonal(Vec<Num>),
    Full(Vec<Vec<Num>>),
}

#[derive(Deserialize)]
struct RawInstance {
    name: String,
    particular: Vec<Num>,
    internal_basis: Vec<Vec<Num>>,
    kappa: Num,
    norm_smoothing: Num,
    contacts: Vec<RawContact>,
    #[serde(default)]
    tendons: Vec<RawTendon>,
    #[serde(default)]
    grasp_matrix: Option<Vec<Vec<Num>>>,
    #[serde(default)]
    stiffness: Option<RawStiffness>,
    #[serde(default)]
    wrench: Option<Vec<Num>>,
    #[serde(default)]
    reference_optimum: Option<ReferenceOptimum>,
}

/// Replace bare `NaN`, `Infinity`, `-Infinity` tokens (outside strings) by strings, so that
/// the typed reader can report which field holds them.
fn quote_non_finite(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 16);
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if in_string {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
            rest = &rest[c.len_utf8()..];
            continue;
        }
        if c == '"' {
            in_string = true;
            out.push(c);
            rest = &rest[1..];
            continue;
        }
        let token = ["-Infinity", "Infinity", "NaN"].into_iter().find(|t| rest.starts_with(t));
        match token {
            Some(t) => {
                out.push('"');
                out.push_str(t);
                out.push('"');
                rest = &rest[t.len()..];
            }
            None => {
                out.push(c);
                rest = &rest[c.len_utf8()..];
            }
        }
    }
    out
}

fn matrix(field: &str, rows: &[Vec<Num>], ncols: Option<usize>) -> Result<DMatrix<f64>, ProblemError> {
    let nc = ncols.unwrap_or_else(|| rows.first().map_or(0, |r| r.len()));
    for (i, r) in rows.iter().enumerate() {
        if r.len() != nc {
            return Err(ProblemError::Dimension {
                field: format!("{field}[{i}]"),
                expected: format!("{nc} entries"),
                found: format!("{} entries", r.len()),
            });
        }
        for (j, v) in r.iter().enumerate() {
            if !v.0.is_finite() {
                return Err(ProblemError::NonFinite { field: format!("{field}[{i}][{j}]"), value: v.0 });
            }
        }
    }
    Ok(DMatrix::from_fn(rows.len(), nc, |i, j| rows[i][j].0))
}

fn vector(field: &str, v: &[Num]) -> Result<DVector<f64>, ProblemError> {
    for (i, x) in v.iter().enumerate() {
        if !x.0.is_finite() {
            return Err(ProblemError::NonFinite { field: format!("{field}[{i}]"), value: x.0 });
        }
    }
    Ok(DVector::from_iterator(v.len(), v.iter().map(|x| x.0)))
}

/// Parse and validate an instance from JSON text.
pub fn parse_instance(text: &str) -> Result<Instance, ProblemError> {
    let value: Value = serde_json::from_str(&quote_non_finite(text))
        .map_err(|e| ProblemError::Malformed { path: String::new(), message: e.to_string() })?;
    match value.get("format") {
        Some(Value::String(s)) if s == FORMAT => {}
        Some(Value::String(s)) => return Err(ProblemError::Format { found: s.clone() }),
        Some(other) => return Err(ProblemError::Format { found: other.to_string() }),
        None => return Err(ProblemError::Format { found: "nothing (key missing)".into() }),
    }
    match value.get("version").and_then(Value::as_i64) {
        Some(VERSION) => {}
        Some(v) => return Err(ProblemError::Version { found: v }),
        None => {
            return Err(ProblemError::Malformed { path: "version".into(), message: "missing or not an integer".into() })
        }
    }
    let raw: RawInstance = serde_path_to_error::deserialize(value)
        .map_err(|e| ProblemError::Malformed { path: e.path().to_string(), message: e.inner().to_string() })?;
    let n = raw.particular.len();
    let particular = vector("particular", &raw.particular)?;
    let e = raw.internal_basis.first().map_or(0, |r| r.len());
    let internal_basis = matrix("internal_basis", &raw.internal_basis, Some(e))?;
    if raw.internal_basis.len() != n {
        return Err(ProblemError::Dimension {
            field: "internal_basis".into(),
            expected: format!("{n} rows (the length of `particular`)"),
            found: format!("{} rows", raw.internal_basis.len()),
        });
    }
    let contacts = raw
        .contacts
        .into_iter()
        .map(|c| ContactLimits {
            name: c.name,
            force: c.force,
            moment: c.moment,
            normal: c.normal,
            mu: c.mu.0,
            torsion_mu: c.torsion_mu.map(|m| m.0),
            f_min: c.f_min.0,
            f_max: c.f_max.0,
            weights: [c.weights[0].0, c.weights[1].0, c.weights[2].0],
        })
        .collect();
    let tendons = raw
        .tendons
        .into_iter()
        .map(|t| TendonLimits {
            name: t.name,
            index: t.index,
            t_min: t.t_min.0,
            t_max: t.t_max.0,
            weights: [t.weights[0].0, t.weights[1].0],
        })
        .collect();
    let grasp_matrix = match &raw.grasp_matrix {
        Some(g) => {
            let m = matrix("grasp_matrix", g, Some(n))?;
            Some(m)
        }
        None => None,
    };
    let stiffness = match &raw.stiffness {
        Some(RawStiffness::Diagonal(d)) => {
            if d.len() != n {
                return Err(ProblemError::Dimension {
                    field: "stiffness".into(),
                    expected: format!("{n} entries"),
                    found: format!("{} entries", d.len()),
                });
            }
            Some(Stiffness::Diagonal(vector("stiffness", d)?))
        }
        Some(RawStiffness::Full(rows)) => {
            if rows.len() != n {
                return Err(ProblemError::Dimension {
                    field: "stiffness".into(),
                    expected: format!("{n} rows"),
                    found: format!("{} rows", rows.len()),
                });
            }
            Some(Stiffness::Full(matrix("stiffness", rows, Some(n))?))
        }
        None => None,
    };
    let wrench = match &raw.wrench {
        Some(w) => {
            let w = vector("wrench", w)?;
            if let Some(g) = &grasp_matrix {
                if g.nrows() != w.len() {
                    return Err(ProblemError::Dimension {
                        field: "wrench".into(),
                        expected: format!("{} entries (rows of `grasp_matrix`)", g.nrows()),
                        found: format!("{} entries", w.len()),
                    });
                }
            }
            Some(w)
        }
        None => None,
    };
    if let Some(r) = &raw.reference_optimum {
        if r.y.len() != e {
            return Err(ProblemError::Dimension {
                field: "reference_optimum.y".into(),
                expected: format!("{e} entries"),
                found: format!("{} entries", r.y.len()),
            });
        }
    }
    let problem = InternalForceProblem::new(ProblemData {
        name: raw.name,
        particular,
        internal_basis,
        kappa: raw.kappa.0,
        norm_smoothing: raw.norm_smoothing.0,
        contacts,
        tendons,
        provenance: Provenance { grasp_matrix, stiffness, wrench },
    })?;
    Ok(Instance { problem, reference: raw.reference_optimum })
}

/// Read a whole regular text file ([`crate::io::read_text`]); an error names it.
fn read_text(path: &Path) -> Result<String, ProblemError> {
    crate::io::read_text(path).map_err(|e| ProblemError::io(path, e))
}

/// Read and validate an instance file; an error names the file.
pub fn read_instance(path: &Path) -> Result<Instance, ProblemError> {
    parse_instance(&read_text(path)?).map_err(|e| e.in_file(path, None))
}

/// Read a JSON-lines file of instances (one instance object per line, blank lines
/// skipped), in file order; an error names the file and the line (a file truncated in the
/// middle of its last line is a malformed last line).
pub fn read_instances_jsonl(path: &Path) -> Result<Vec<Instance>, ProblemError> {
    let text = read_text(path)?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| parse_instance(l).map_err(|e| e.in_file(path, Some(k + 1))))
        .collect()
}

/// The digest of an instance: FNV-1a (64 bit) of its compact JSON ([`to_json`], as
/// [`to_jsonl_line`] writes it without the newline), as `fnv1a64:` and 16 hex digits. Two
/// instances with the same name but different data (a set re-simulated by a newer
/// handforce, say) have different digests, so an answer that carries the digest of the
/// instance it solved can be checked against the instance it is judged on. FNV-1a is
/// specified (offset 0xcbf29ce484222325, prime 0x100000001b3), so the digest is the same on
/// every machine and Rust version; it guards against stale files, not against forgery.
///
/// ```
/// use handforce_problems::problem::instance::{digest, fnv1a64};
/// assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
/// assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
/// let p = handforce_problems::sets::sphere3::instances().unwrap().remove(0);
/// assert!(digest(&p).starts_with("fnv1a64:") && digest(&p).len() == 24);
/// ```
pub fn digest(problem: &InternalForceProblem) -> String {
    format!("fnv1a64:{:016x}", fnv1a64(to_json(problem).to_string().as_bytes()))
}

/// FNV-1a, 64 bit, of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100000001b3))
}

/// One instance per line: the compact JSON of [`to_json`], ending in a newline.
pub fn to_jsonl_line(problem: &InternalForceProblem) -> String {
    to_json(problem).to_string() + "\n"
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| m.row(i).iter().cloned().collect()).collect()
}

/// The instance file of `problem` as a JSON value (keys in the documented order).
pub fn to_json(problem: &InternalForceProblem) -> Value {
    let d = problem.data();
    let contacts: Vec<Value> = d
        .contacts
        .iter()
        .map(|c| {
            json!({
                "name": c.name, "force": c.force, "moment": c.moment, "normal": c.normal,
                "mu": c.mu, "torsion_mu": c.torsion_mu, "f_min": c.f_min, "f_max": c.f_max,
                "weights": c.weights,
            })
        })
        .collect();
    let tendons: Vec<Value> = d
        .tendons
        .iter()
        .map(|t| json!({"name": t.name, "index": t.index, "t_min": t.t_min, "t_max": t.t_max, "weights": t.weights}))
        .collect();
    let mut obj = serde_json::Map::new();
    obj.insert("format".into(), json!(FORMAT));
    obj.insert("version".into(), json!(VERSION));
    obj.insert("name".into(), json!(d.name));
    obj.insert("particular".into(), json!(d.particular.as_slice()));
    obj.insert("internal_basis".into(), json!(rows(&d.internal_basis)));
    obj.insert("kappa".into(), json!(d.kappa));
    obj.insert("norm_smoothing".into(), json!(d.norm_smoothing));
    obj.insert("contacts".into(), Value::Array(contacts));
    obj.insert("tendons".into(), Value::Array(tendons));
    if let Some(g) = &d.provenance.grasp_matrix {
        obj.insert("grasp_matrix".into(), json!(rows(g)));
    }
    match &d.provenance.stiffness {
        Some(Stiffness::Diagonal(k)) => {
            obj.insert("stiffness".into(), json!(k.as_slice()));
        }
        Some(Stiffness::Full(k)) => {
            obj.insert("stiffness".into(), json!(rows(k)));
        }
        None => {}
    }
    if let Some(w) = &d.provenance.wrench {
        obj.insert("wrench".into(), json!(w.as_slice()));
    }
    Value::Object(obj)
}

/// Write `problem` as a pretty-printed instance file (atomically: [`crate::io::AtomicFile`]).
pub fn write_instance(problem: &InternalForceProblem, path: &Path) -> Result<(), ProblemError> {
    let text = serde_json::to_string_pretty(&to_json(problem)).expect("JSON of finite numbers");
    crate::io::write_atomic(path, (text + "\n").as_bytes()).map_err(|e| ProblemError::io(path, e))
}
