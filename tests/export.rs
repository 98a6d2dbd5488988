//! Acceptance of the exporters (issue 4): export, read back (Clarabel's own loader for
//! Clarabel JSON, the small CBF reader below for CBF, which shares no code with the
//! writer), solve with Clarabel, and find newton-ls's optimum to 1e-6 relative; the CBF
//! objective at a lifted point is V(y) computed by handforce's own evaluator.

#![allow(non_snake_case)]

mod common;
use common::tmpdir;

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverJSONReadWrite, SolverStatus, SupportedConeT,
};
use handforce::export::{self, ExportError, Scaling};
use handforce::sets;
use handforce_problems::problem::conic::ConeKind;
use handforce_problems::problem::instance::{digest, fnv1a64, read_instance};
use handforce_problems::{ForceSolver, InternalForceProblem};
use handforce_solvers::clarabel::ClarabelSettings as ClarabelSettingsTight;
use handforce_solvers::newton::NewtonLineSearch;
use nalgebra::DVector;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// The first three regular instances of sphere3 and finger, and the two golden files.
fn instances() -> Vec<InternalForceProblem> {
    let mut out = Vec::new();
    for set in ["sphere3", "finger"] {
        out.extend(sets::load(set).unwrap().into_iter().filter(|p| !p.name().contains("infeasible")).take(3));
    }
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/tests/data");
    let mut golden: Vec<PathBuf> = std::fs::read_dir(&data)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().to_string();
            n.starts_with("reference-") && n.ends_with(".json")
        })
        .collect();
    golden.sort();
    assert_eq!(golden.len(), 2, "the two golden files");
    out.extend(golden.iter().map(|p| read_instance(p).unwrap().problem));
    out
}

fn file_for(dir: &Path, p: &InternalForceProblem, ext: &str) -> PathBuf {
    dir.join(format!("{}.{ext}", p.name().replace('/', "_")))
}

fn newton_v(p: &InternalForceProblem) -> f64 {
    NewtonLineSearch::default().solve(p, None).objective
}

fn v_at(p: &InternalForceProblem, y: &DVector<f64>) -> f64 {
    p.value(y, &mut p.workspace())
}

// ---------------------------------------------------------------- a small CBF reader

/// What a CBF file says, read section by section.
#[derive(Debug, Default)]
struct Cbf {
    version: Option<i64>,
    sense: Option<String>,
    nvar: usize,
    var_cones: Vec<(String, usize)>,
    ncon: usize,
    con_cones: Vec<(String, usize)>,
    obj_a: BTreeMap<usize, f64>,
    obj_b: f64,
    a: Vec<(usize, usize, f64)>,
    b: BTreeMap<usize, f64>,
    comments: Vec<String>,
}

/// Data lines (comments and blank lines dropped), read one at a time.
struct Lines<'a> {
    lines: Vec<&'a str>,
    at: usize,
}

impl<'a> Lines<'a> {
    fn next(&mut self, what: &str) -> Result<&'a str, String> {
        let l = self.lines.get(self.at).copied().ok_or_else(|| format!("file ends inside {what}"))?;
        self.at += 1;
        Ok(l)
    }

    /// The next line split into exactly `k` fields.
    fn fields(&mut self, k: usize, what: &str) -> Result<Vec<&'a str>, String> {
        let l = self.next(what)?;
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() != k {
            return Err(format!("{what}: expected {k} fields, found {l:?}"));
        }
        Ok(f)
    }
}

fn num<T: std::str::FromStr>(s: &str, what: &str) -> Result<T, String> {
    s.parse().map_err(|_| format!("{what}: cannot parse {s:?}"))
}

/// `total k` then k lines `NAME dim`.
fn cone_list(l: &mut Lines, what: &str) -> Result<(usize, Vec<(String, usize)>), String> {
    let h = l.fields(2, what)?;
    let (total, k): (usize, usize) = (num(h[0], what)?, num(h[1], what)?);
    let mut cones = Vec::new();
    for _ in 0..k {
        let c = l.fields(2, what)?;
        cones.push((c[0].to_string(), num(c[1], what)?));
    }
    if cones.iter().map(|c| c.1).sum::<usize>() != total {
        return Err(format!("{what}: cone dims do not sum to {total}"));
    }
    Ok((total, cones))
}

fn parse_cbf(text: &str) -> Result<Cbf, String> {
    let mut cbf = Cbf::default();
    let mut lines = Vec::new();
    for l in text.lines() {
        let t = l.trim();
        if let Some(c) = t.strip_prefix('#') {
            cbf.comments.push(c.trim().to_string());
        } else if !t.is_empty() {
            lines.push(t);
        }
    }
    let mut l = Lines { lines, at: 0 };
    while l.at < l.lines.len() {
        let key = l.next("")?;
        match key {
            "VER" => cbf.version = Some(num(l.next(key)?, key)?),
            "OBJSENSE" => cbf.sense = Some(l.next(key)?.to_string()),
            "VAR" => (cbf.nvar, cbf.var_cones) = cone_list(&mut l, key)?,
            "CON" => (cbf.ncon, cbf.con_cones) = cone_list(&mut l, key)?,
            "OBJACOORD" => {
                let k: usize = num(l.next(key)?, key)?;
                for _ in 0..k {
                    let t = l.fields(2, key)?;
                    let j: usize = num(t[0], key)?;
                    if cbf.obj_a.insert(j, num(t[1], key)?).is_some() {
                        return Err(format!("OBJACOORD: duplicate {j}"));
                    }
                }
            }
            "OBJBCOORD" => cbf.obj_b = num(l.next(key)?, key)?,
            "ACOORD" => {
                let k: usize = num(l.next(key)?, key)?;
                for _ in 0..k {
                    let t = l.fields(3, key)?;
                    cbf.a.push((num(t[0], key)?, num(t[1], key)?, num(t[2], key)?));
                }
            }
            "BCOORD" => {
                let k: usize = num(l.next(key)?, key)?;
                for _ in 0..k {
                    let t = l.fields(2, key)?;
                    let i: usize = num(t[0], key)?;
                    if cbf.b.insert(i, num(t[1], key)?).is_some() {
                        return Err(format!("BCOORD: duplicate {i}"));
                    }
                }
            }
            other => return Err(format!("unknown keyword {other:?}")),
        }
    }
    let (n, m) = (cbf.nvar, cbf.ncon);
    if cbf.a.iter().any(|&(i, j, _)| i >= m || j >= n)
        || cbf.b.keys().any(|&i| i >= m)
        || cbf.obj_a.keys().any(|&j| j >= n)
    {
        return Err("an index out of range".into());
    }
    Ok(cbf)
}

impl Cbf {
    /// The y indices from the comment `y indices (...): i0 i1 ...`.
    fn y_indices(&self) -> Vec<usize> {
        let c = self.comments.iter().find(|c| c.starts_with("y indices")).expect("a y-indices comment");
        c.split(':').nth(1).unwrap().split_whitespace().map(|s| s.parse().unwrap()).collect()
    }

    /// `c'x + c0` from the file.
    fn objective(&self, x: &[f64]) -> f64 {
        self.obj_a.iter().map(|(&j, v)| v * x[j]).sum::<f64>() + self.obj_b
    }

    /// `g = A' x + b'`.
    fn rows(&self, x: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.ncon];
        for (&i, v) in &self.b {
            g[i] += v;
        }
        for &(i, j, v) in &self.a {
            g[i] += v * x[j];
        }
        g
    }

    /// Largest violation of `A' x + b' in K'` (CBF's cones).
    fn violation(&self, x: &[f64]) -> f64 {
        let g = self.rows(x);
        let mut k = 0;
        let mut worst: f64 = 0.0;
        for (name, d) in &self.con_cones {
            let s = &g[k..k + d];
            worst = worst.max(match name.as_str() {
                "L=" => s.iter().fold(0.0f64, |m, v| m.max(v.abs())),
                "L+" => s.iter().fold(0.0f64, |m, v| m.max(-v)),
                "Q" => s[1..].iter().map(|v| v * v).sum::<f64>().sqrt() - s[0],
                other => panic!("unexpected cone {other}"),
            });
            k += d;
        }
        worst
    }

    /// A Clarabel solver for `min c'x s.t. A x + s = b, s in K` with `A = -A'`, `b = b'`.
    fn solver(&self, settings: DefaultSettings<f64>) -> DefaultSolver<f64> {
        let n = self.nvar;
        let mut q = vec![0.0; n];
        for (&j, &v) in &self.obj_a {
            q[j] = v;
        }
        let mut t = self.a.clone();
        t.sort_by_key(|&(i, j, _)| (j, i));
        let mut col_ptr = vec![0usize; n + 1];
        for &(_, j, _) in &t {
            col_ptr[j + 1] += 1;
        }
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        let A =
            CscMatrix::new(self.ncon, n, col_ptr, t.iter().map(|x| x.0).collect(), t.iter().map(|x| -x.2).collect());
        let mut b = vec![0.0; self.ncon];
        for (&i, &v) in &self.b {
            b[i] = v;
        }
        let cones: Vec<SupportedConeT<f64>> = self
            .con_cones
            .iter()
            .map(|(name, d)| match name.as_str() {
                "L=" => SupportedConeT::ZeroConeT(*d),
                "L+" => SupportedConeT::NonnegativeConeT(*d),
                "Q" => SupportedConeT::SecondOrderConeT(*d),
                other => panic!("unexpected cone {other}"),
            })
            .collect();
        DefaultSolver::new(&CscMatrix::zeros((n, n)), &q, &A, &b, &cones, settings)
            .expect("Clarabel accepts the parsed data")
    }
}

fn tight() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .max_step_fraction(0.95)
        .max_iter(200)
        .build()
        .unwrap()
}

// ---------------------------------------------------------------- tests

#[test]
fn cbf_export_parses_and_solves_to_newton_optimum() {
    let dir = tmpdir("export-cbf");
    for p in instances() {
        let path = file_for(&dir, &p, export::CBF_EXTENSION);
        export::write_cbf(&p, &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("VER\n3\n"), "VER first");
        let cbf = parse_cbf(&text).unwrap_or_else(|e| panic!("{}: {e}", p.name()));
        // structure against the form it was written from
        let form = export::conic_form(&p, Scaling::AtMinimiser).unwrap();
        assert_eq!(cbf.version, Some(3));
        assert_eq!(cbf.sense.as_deref(), Some("MIN"));
        assert_eq!(cbf.nvar, form.num_vars());
        assert_eq!(cbf.var_cones, vec![("F".to_string(), form.num_vars())]);
        assert_eq!(cbf.ncon, form.num_rows());
        let want: Vec<(String, usize)> = form
            .cones
            .iter()
            .map(|c| {
                let k = match c.kind {
                    ConeKind::Zero => "L=",
                    ConeKind::Nonnegative => "L+",
                    ConeKind::SecondOrder => "Q",
                };
                (k.to_string(), c.dim)
            })
            .collect();
        assert_eq!(cbf.con_cones, want);
        // CBF lists the nonzero coefficients; the form also stores structural zeros
        assert_eq!(cbf.a.len(), form.A.values.iter().filter(|v| **v != 0.0).count());
        assert!(cbf.a.iter().all(|t| t.2 != 0.0) && cbf.b.values().all(|v| *v != 0.0));
        assert!(cbf.obj_a.values().all(|v| *v != 0.0));
        assert_eq!(cbf.y_indices(), form.y_indices);
        assert!(cbf.comments.iter().any(|c| c.contains(p.name())), "instance name in a comment");
        assert!(cbf.comments.iter().any(|c| c.contains("equals min V")));
        // solve the parsed program with Clarabel directly
        let mut solver = cbf.solver(tight());
        solver.solve();
        let sol = &solver.solution;
        let v = newton_v(&p);
        let obj = sol.obj_val + cbf.obj_b;
        let y = DVector::from_iterator(p.dim(), cbf.y_indices().iter().map(|&i| sol.x[i]));
        println!(
            "cbf {:<28} {:?} iterations {} |obj - V_newton|/V {:.1e}  |V(y) - V_newton|/V {:.1e}",
            p.name(),
            sol.status,
            sol.iterations,
            rel(obj, v),
            rel(v_at(&p, &y), v)
        );
        assert!(rel(obj, v) <= 1e-6, "{}: Clarabel on the CBF file {obj} vs newton-ls {v}", p.name());
        assert!(rel(v_at(&p, &y), v) <= 1e-6, "{}: V at the file's y", p.name());
    }
}

#[test]
fn clarabel_json_loads_and_solves_to_newton_optimum() {
    let dir = tmpdir("export-clarabel");
    for p in instances() {
        let path = file_for(&dir, &p, export::CLARABEL_JSON_EXTENSION);
        export::write_clarabel_json(&p, &path).unwrap();
        let form = export::conic_form(&p, Scaling::AtMinimiser).unwrap();
        // the file is JSON with the data and the tight settings the solver will use
        let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(json["A"]["m"].as_u64(), Some(form.num_rows() as u64));
        assert_eq!(json["A"]["n"].as_u64(), Some(form.num_vars() as u64));
        assert_eq!(json["q"].as_array().unwrap().len(), form.num_vars());
        assert_eq!(json["settings"]["tol_gap_rel"].as_f64(), Some(1e-10));
        // the metadata key says which variables are y, as the CBF comments do
        let meta = &json[export::CLARABEL_METADATA_KEY];
        assert_eq!(meta["instance"].as_str(), Some(p.name()));
        assert_eq!(meta["instance_digest"].as_str(), Some(digest(&p).as_str()));
        let y_meta: Vec<usize> =
            meta["y_indices"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
        assert_eq!(y_meta, form.y_indices);
        // save_to_file undoes Clarabel's equilibration: the data are the form's up to rounding
        let close = |file: &serde_json::Value, ours: &[f64], what: &str| {
            let file: Vec<f64> = file.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            assert_eq!(file.len(), ours.len(), "{what}");
            for (a, b) in file.iter().zip(ours) {
                assert!((a - b).abs() <= 1e-13 * b.abs().max(1e-300), "{}: {what} {a} vs {b}", p.name());
            }
        };
        close(&json["q"], &form.q, "q");
        close(&json["b"], &form.b, "b");
        close(&json["A"]["nzval"], &form.A.values, "A");
        let ints = |v: &serde_json::Value| -> Vec<usize> {
            v.as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect()
        };
        assert_eq!(ints(&json["A"]["colptr"]), form.A.col_ptr);
        assert_eq!(ints(&json["A"]["rowval"]), form.A.row_idx);
        // Clarabel's own loader, with the settings stored in the file
        let mut solver = DefaultSolver::<f64>::load_from_file(&mut File::open(&path).unwrap(), None).unwrap();
        solver.solve();
        let sol = &solver.solution;
        let v = newton_v(&p);
        // Clarabel's format has no objective constant; the min-V form has none
        assert_eq!(form.constant, 0.0);
        let y = form.extract_y(&sol.x);
        println!(
            "clarabel-json {:<28} {:?} iterations {} |obj - V_newton|/V {:.1e}  |V(y) - V_newton|/V {:.1e}",
            p.name(),
            sol.status,
            sol.iterations,
            rel(sol.obj_val, v),
            rel(v_at(&p, &y), v)
        );
        assert!(
            matches!(sol.status, SolverStatus::Solved | SolverStatus::AlmostSolved),
            "{}: {:?}",
            p.name(),
            sol.status
        );
        assert!(rel(sol.obj_val, v) <= 1e-6, "{}: loaded file {} vs newton-ls {v}", p.name(), sol.obj_val);
        assert!(rel(v_at(&p, &y), v) <= 1e-6, "{}: V at the loaded solution's y", p.name());
    }
}

#[test]
fn uniform_scaling_exports_the_same_program_value_on_sphere3() {
    // The uniform form solves well on sphere3 (module docs of handforce::export): same optimum.
    for p in sets::load("sphere3").unwrap().into_iter().filter(|p| !p.name().contains("infeasible")).take(2) {
        let text = export::cbf_string_with(&p, Scaling::Uniform).unwrap();
        let cbf = parse_cbf(&text).unwrap();
        assert!(cbf.comments.iter().any(|c| c.contains("uniform")));
        let mut solver = cbf.solver(tight());
        solver.solve();
        let v = newton_v(&p);
        assert!(rel(solver.solution.obj_val, v) <= 1e-6, "{}: {} vs {v}", p.name(), solver.solution.obj_val);
    }
}

#[test]
fn cbf_objective_at_a_lifted_point_is_v() {
    for p in instances().into_iter().take(4) {
        for scaling in [Scaling::Uniform, Scaling::AtMinimiser] {
            let cbf = parse_cbf(&export::cbf_string_with(&p, scaling).unwrap()).unwrap();
            let form = export::conic_form(&p, scaling).unwrap();
            let ystar = NewtonLineSearch::default().solve(&p, None).y;
            let wiggle = DVector::from_fn(p.dim(), |i, _| 0.3 * ((i as f64) * 1.7).sin());
            for y in [DVector::zeros(p.dim()), ystar.clone(), &ystar + wiggle] {
                let x = form.lift(&p, &y).unwrap();
                let v = v_at(&p, &y);
                let obj = cbf.objective(&x);
                assert!(rel(obj, v) <= 1e-12, "{} {scaling:?}: file objective {obj} vs V(y) {v}", p.name());
                let viol = cbf.violation(&x);
                assert!(viol <= 1e-9 * x.iter().fold(1.0f64, |m, v| m.max(v.abs())), "{}: violation {viol}", p.name());
                // the file's y indices pick y out of the lifted x
                for (j, &i) in cbf.y_indices().iter().enumerate() {
                    assert_eq!(x[i], y[j]);
                }
            }
        }
    }
}

#[test]
fn errors_name_the_file_on_one_line() {
    let p = sets::load("sphere3").unwrap().remove(0);
    let path = Path::new("/nonexistent-handforce-dir/sub/x.cbf");
    let e = export::write_cbf(&p, path).unwrap_err();
    assert!(matches!(e, ExportError::Io { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.starts_with("/nonexistent-handforce-dir/sub/x.cbf: "), "{msg}");
    assert!(!msg.contains('\n'));
    let e = export::write_clarabel_json(&p, &path.with_extension("clarabel.json")).unwrap_err();
    assert!(e.to_string().contains("x.clarabel.json") && !e.to_string().contains('\n'), "{e}");
}

/// The digest names one version of an instance: an instance read back from its export has
/// the digest it was written with, and a change of one number changes it.
#[test]
fn the_digest_survives_the_round_trip_and_changes_with_the_data() {
    // FNV-1a 64 test vectors of its specification
    assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
    let dir = tmpdir("export-digest");
    let all = instances();
    let mut seen = std::collections::HashSet::new();
    for p in &all {
        let path = file_for(&dir, p, "json");
        handforce_problems::problem::instance::write_instance(p, &path).unwrap();
        let back = read_instance(&path).unwrap().problem;
        assert_eq!(digest(&back), digest(p), "{}", p.name());
        assert!(seen.insert(digest(p)), "{}: two instances with one digest", p.name());
    }
    let text = std::fs::read_to_string(file_for(&dir, &all[0], "json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let kappa = v["kappa"].as_f64().unwrap();
    v["kappa"] = serde_json::json!(kappa * (1.0 + 1e-15));
    let changed = dir.join("changed.json");
    std::fs::write(&changed, v.to_string()).unwrap();
    assert_ne!(digest(&read_instance(&changed).unwrap().problem), digest(&all[0]));
}

// ---------------------------------------------------------------- the QP (.npz)

/// One float64 array of an `.npy` member: shape and entries (row-major); `None` for an
/// object array (`np.array(None)`). A reader written from NumPy's format description, sharing
/// nothing with the writer.
/// An npy array: its shape and its float64 values in C order.
type Npy = (Vec<usize>, Vec<f64>);

fn parse_npy(bytes: &[u8]) -> Result<Option<Npy>, String> {
    if bytes.len() < 10 || &bytes[..8] != b"\x93NUMPY\x01\x00" {
        return Err("not an npy 1.0 member".into());
    }
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + len]).map_err(|e| e.to_string())?;
    if header.contains("'descr': '|O'") {
        return Ok(None);
    }
    if !header.contains("'descr': '<f8'") || !header.contains("'fortran_order': False") {
        return Err(format!("not a C-order float64 array: {header}"));
    }
    let shape_text = header.split("'shape': (").nth(1).and_then(|s| s.split(')').next()).ok_or("no shape")?;
    let shape: Vec<usize> =
        shape_text.split(',').map(str::trim).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect();
    let data: Vec<f64> = bytes[10 + len..].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
    if data.len() != shape.iter().product::<usize>() {
        return Err(format!("shape {shape:?} but {} entries", data.len()));
    }
    Ok(Some((shape, data)))
}

/// The members of a stored (uncompressed) ZIP archive, walked by local headers.
fn parse_zip(bytes: &[u8]) -> BTreeMap<String, Vec<u8>> {
    let u16_at = |i: usize| u16::from_le_bytes([bytes[i], bytes[i + 1]]) as usize;
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    let mut out = BTreeMap::new();
    let mut at = 0;
    while u32_at(at) == 0x0403_4b50 {
        assert_eq!(u16_at(at + 8), 0, "members are stored, as np.savez stores them");
        let size = u32_at(at + 18);
        let (name_len, extra_len) = (u16_at(at + 26), u16_at(at + 28));
        let name = String::from_utf8(bytes[at + 30..at + 30 + name_len].to_vec()).unwrap();
        let start = at + 30 + name_len + extra_len;
        out.insert(name, bytes[start..start + size].to_vec());
        at = start + size;
    }
    out
}

#[test]
fn qp_export_reads_back_and_solves_to_the_qp_solvers_optimum() {
    let dir = tmpdir("export-qp");
    let registry = handforce_solvers::registry::Registry::builtin();
    let mut checked = 0;
    for p in instances() {
        let path = file_for(&dir, &p, export::QP_EXTENSION);
        export::write_qp(&p, &path).unwrap();
        let members = parse_zip(&std::fs::read(&path).unwrap());
        let keys: Vec<&str> = members.keys().map(String::as_str).collect();
        for k in ["P", "q", "G", "h", "A", "b", "lb", "ub"] {
            assert!(keys.contains(&format!("{k}.npy").as_str()), "{}: member {k} missing from {keys:?}", p.name());
        }
        let array = |k: &str| parse_npy(&members[&format!("{k}.npy")]).unwrap();
        for k in ["A", "b", "lb", "ub"] {
            assert!(array(k).is_none(), "{k} is None: the QP has inequalities only");
        }
        let (ps, P) = array("P").unwrap();
        let (_, q) = array("q").unwrap();
        let (gs, G) = array("G").unwrap();
        let (_, h) = array("h").unwrap();
        let (_, constant) = array("objective_constant").unwrap();
        let e = p.dim();
        assert_eq!(ps, vec![e, e]);
        assert_eq!(gs[1], e);
        let m = gs[0];
        // the file's QP, solved by handforce's QP referee (Clarabel, tight tolerances)
        let qp = handforce_solvers::qp::PolyhedralQp {
            P: nalgebra::DMatrix::from_row_slice(e, e, &P),
            q: DVector::from_column_slice(&q),
            constant: constant[0],
            A: nalgebra::DMatrix::from_row_slice(m, e, &G),
            u: DVector::from_column_slice(&h),
            rows: Vec::new(),
        };
        let Some(y) = handforce_solvers::clarabel::polyhedral_qp_minimiser(&qp, &ClarabelSettingsTight::default())
        else {
            // the golden instances are QP-infeasible (module docs of handforce_solvers::qp);
            // the count below says the regular ones are not
            continue;
        };
        let j_file = qp.objective(&y);
        // the file's J is osqp-qp's: its y (solved by OSQP to its tolerance) has the same J
        if let Ok(mut osqp) = registry.create("osqp-qp") {
            let sol = osqp.solve(&p, None);
            let jo = qp.objective(&sol.y);
            assert!(rel(jo, j_file) <= 1e-3, "{}: osqp-qp J {jo} vs the file's optimum {j_file}", p.name());
            let worst = qp.max_row_violation(&sol.y);
            assert!(worst <= 1e-3, "{}: osqp-qp's y violates a row of the file by {worst}", p.name());
        }
        // clarabel-qp solves the same J over the exact cones, a superset of the polyhedron
        let mut cqp = registry.create("clarabel-qp").unwrap();
        let jc = qp.objective(&cqp.solve(&p, None).y);
        assert!(
            jc <= j_file + 1e-6 * j_file.abs().max(1.0),
            "{}: clarabel-qp J {jc} above the QP's {j_file}",
            p.name()
        );
        // the QP's minimiser keeps every true limit with margin kappa
        let margin = p.assess(&y).min_margin;
        assert!(margin >= p.kappa() - 1e-6, "{}: margin {margin} at the QP's minimiser", p.name());
        checked += 1;
    }
    assert!(checked >= 6, "the sphere3 and finger instances are QP-feasible ({checked})");
}
