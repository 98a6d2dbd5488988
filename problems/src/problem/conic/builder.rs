//! Assembling a [`super::ConicForm`]: variables, rows and cones in order, the `y` part and
//! the norm epigraphs shared by the min-V and max-margin programs.

use super::*;

/// One row `s = sum_j c_j x_j + constant` of the slack, before assembly (A = -c, b = constant).
pub(super) struct SlackRow {
    terms: Vec<(usize, f64)>,
    constant: f64,
    name: String,
}

/// Collects variables, the linear inequalities and the second-order cones.
pub(super) struct Builder {
    variables: Vec<Variable>,
    q: Vec<f64>,
    quadratic: Vec<(usize, f64)>,
    nonneg: Vec<SlackRow>,
    socs: Vec<Vec<SlackRow>>,
}

impl Builder {
    pub(super) fn new() -> Self {
        Self { variables: Vec::new(), q: Vec::new(), quadratic: Vec::new(), nonneg: Vec::new(), socs: Vec::new() }
    }

    pub(super) fn var(&mut self, name: String, role: VariableRole, cost: f64) -> usize {
        self.variables.push(Variable { name, role });
        self.q.push(cost);
        self.variables.len() - 1
    }

    /// Adds `p x_j^2 / 2` to the objective (a diagonal entry of P; one per variable).
    pub(super) fn quadratic(&mut self, j: usize, p: f64) {
        self.quadratic.push((j, p));
    }

    pub(super) fn row(terms: Vec<(usize, f64)>, constant: f64, name: String) -> SlackRow {
        SlackRow { terms, constant, name }
    }

    /// `sum c_j x_j + constant >= 0`.
    pub(super) fn nonneg(&mut self, terms: Vec<(usize, f64)>, constant: f64, name: String) {
        self.nonneg.push(Self::row(terms, constant, name));
    }

    pub(super) fn soc(&mut self, rows: Vec<SlackRow>) {
        self.socs.push(rows);
    }

    pub(super) fn finish(
        self,
        kind: ConicKind,
        y_indices: Vec<usize>,
        margin_index: Option<usize>,
    ) -> Result<ConicForm, ProblemError> {
        let n = self.variables.len();
        let mut cones = Vec::new();
        let mut b = Vec::new();
        let mut row_names = Vec::new();
        let mut trip = Vec::new();
        let mut push = |r: SlackRow, b: &mut Vec<f64>, names: &mut Vec<String>| {
            let i = b.len();
            for (j, c) in r.terms {
                trip.push((i, j, -c));
            }
            b.push(r.constant);
            names.push(r.name);
        };
        if !self.nonneg.is_empty() {
            cones.push(Cone { kind: ConeKind::Nonnegative, dim: self.nonneg.len() });
            for r in self.nonneg {
                push(r, &mut b, &mut row_names);
            }
        }
        for c in self.socs {
            cones.push(Cone { kind: ConeKind::SecondOrder, dim: c.len() });
            for r in c {
                push(r, &mut b, &mut row_names);
            }
        }
        let m = b.len();
        let A = SparseMatrix::from_triplets(m, n, &trip)?;
        Ok(ConicForm {
            kind,
            q: self.q,
            P_diagonal: self.quadratic,
            constant: 0.0,
            objective_scale: 1.0,
            A,
            b,
            cones,
            y_indices,
            margin_index,
            variables: self.variables,
            row_names,
            term_scales: Vec::new(),
        })
    }
}

/// Snake-case name of a constraint kind, for variable and row names.
pub fn constraint_label(kind: ConstraintKind) -> &'static str {
    match kind {
        ConstraintKind::MaxForce => "max_force",
        ConstraintKind::MinNormal => "min_normal",
        ConstraintKind::Friction => "friction",
        ConstraintKind::MaxTension => "max_tension",
        ConstraintKind::MinTension => "min_tension",
    }
}

/// The affine part and norm coefficients of one constraint row, in terms of x:
/// `sigma = sum terms + constant` where `terms` already include `alpha a_c + beta b_c`.
pub(super) struct ConstraintRow {
    pub(super) terms: Vec<(usize, f64)>,
    pub(super) constant: f64,
    pub(super) label: String,
}

/// Adds `y`, the norm variables and norm cones of every contact (shared by both programs),
/// and returns every sigma / nu row as an affine function of x (eqs. 25-26).
pub(super) fn add_y_and_norms(
    bld: &mut Builder,
    problem: &InternalForceProblem,
) -> Result<(Vec<usize>, Vec<ConstraintRow>), ProblemError> {
    let e = problem.dim();
    let eps = problem.norm_smoothing();
    let fp = problem.particular();
    let E = problem.internal_basis();
    let y: Vec<usize> = (0..e).map(|j| bld.var(format!("y[{j}]"), VariableRole::Y { index: j }, 0.0)).collect();
    // fbar_i(y) = fp_i + E_i y as slack terms: every entry of E_i, zero or not, so that the
    // sparsity pattern depends on the structure only (SparseMatrix type docs)
    let fbar_row = |i: usize| -> (Vec<(usize, f64)>, f64) {
        let terms = (0..e).map(|j| (y[j], E[(i, j)])).collect();
        (terms, fp[i])
    };
    // norm cone ||(x_1.., eps)|| <= a : slack (a, x_1, .., x_k, eps)
    let norm_cone = |bld: &mut Builder, a: usize, rows: &[usize], name: &str| {
        let mut cone = vec![Builder::row(vec![(a, 1.0)], 0.0, format!("{name}[bound]"))];
        for (k, &i) in rows.iter().enumerate() {
            let (t, c) = fbar_row(i);
            cone.push(Builder::row(t, c, format!("{name}[{k}]")));
        }
        if eps > 0.0 {
            cone.push(Builder::row(Vec::new(), eps, format!("{name}[eps]")));
        }
        bld.soc(cone);
    };
    let mut rows = Vec::with_capacity(problem.num_constraints());
    for (c, ct) in problem.contacts().iter().enumerate() {
        let a = bld.var(format!("{}/|f|", ct.name), VariableRole::ForceNorm { contact: c }, 0.0);
        norm_cone(bld, a, &ct.force, &format!("{}/force_norm", ct.name));
        let bvar = if ct.moment.is_empty() {
            None
        } else {
            let bv = bld.var(format!("{}/|m|", ct.name), VariableRole::MomentNorm { contact: c }, 0.0);
            norm_cone(bld, bv, &ct.moment, &format!("{}/moment_norm", ct.name));
            Some(bv)
        };
        let kinds = [ConstraintKind::MaxForce, ConstraintKind::MinNormal, ConstraintKind::Friction];
        for (row, kind) in ct.table_one().iter().zip(kinds) {
            if row.alpha < 0.0 || row.beta < 0.0 {
                return Err(ProblemError::invalid(
                    format!("contacts[{c}]"),
                    "Table I row with a negative norm coefficient has no exact conic form",
                ));
            }
            let (mut terms, fz0) = fbar_row(ct.normal);
            // gamma = 0 (the max-force row) is structural: no f_z terms
            if row.gamma == 0.0 {
                terms.clear();
            }
            for t in terms.iter_mut() {
                t.1 *= row.gamma;
            }
            if row.alpha != 0.0 {
                terms.push((a, row.alpha));
            }
            if row.beta != 0.0 {
                match bvar {
                    Some(bv) => terms.push((bv, row.beta)),
                    None => {
                        return Err(ProblemError::invalid(
                            format!("contacts[{c}]"),
                            "beta > 0 without moment components",
                        ));
                    }
                }
            }
            rows.push(ConstraintRow {
                terms,
                constant: row.gamma * fz0 + row.delta,
                label: format!("{}/{}", ct.name, constraint_label(kind)),
            });
        }
    }
    for t in problem.tendons() {
        let kinds = [ConstraintKind::MaxTension, ConstraintKind::MinTension];
        for (row, kind) in t.table_two().iter().zip(kinds) {
            let (mut terms, t0) = fbar_row(t.index);
            if row.rho == 0.0 {
                terms.clear();
            }
            for x in terms.iter_mut() {
                x.1 *= row.rho;
            }
            rows.push(ConstraintRow {
                terms,
                constant: row.at(t0),
                label: format!("{}/{}", t.name, constraint_label(kind)),
            });
        }
    }
    Ok((y, rows))
}
