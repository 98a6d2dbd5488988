//! Problems and checks shared by the solver tests (`qp_formulation.rs`, without OSQP,
//! `osqp.rs`, feature `osqp`, `clarabel_qp.rs` and `clarabel.rs`); random problems come from
//! the one generator, [`synthetic_problem`].
#![allow(dead_code, non_snake_case)]

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector};

use handforce_problems::problem::instance::read_instance;
#[allow(unused_imports)]
pub use handforce_problems::problem::synthetic::{synthetic_problem, SyntheticRng, SyntheticShape};
use handforce_problems::{ContactLimits, InternalForceProblem, ProblemData, Provenance, TendonLimits};
use handforce_solvers::qp::PolyhedralQp;

pub fn reference(name: &str) -> InternalForceProblem {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems/tests/data").join(name);
    read_instance(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).problem
}

pub fn reference_with_optimum(name: &str) -> (InternalForceProblem, DVector<f64>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems/tests/data").join(name);
    let inst = read_instance(&path).unwrap();
    let y = DVector::from_vec(inst.reference.expect("reference_optimum").y);
    (inst.problem, y)
}

/// A [`synthetic_problem`] but with E = I (every component of fbar free), so that the
/// polyhedra are large: `y = f - f_p` reaches any force.
pub fn free_problem(seed: u64, contacts: usize, moments: usize, tendons: usize, eps: f64) -> InternalForceProblem {
    let base = synthetic_problem(seed, SyntheticShape::new(contacts, moments, tendons, 1, eps));
    let mut data = base.data().clone();
    data.internal_basis = DMatrix::identity(base.len(), base.len());
    data.name = format!("free/{seed}");
    InternalForceProblem::new(data).unwrap()
}

/// For a [`free_problem`]: the y giving every contact f = (0, 0, 5) with zero moments and
/// every tendon t = 5, deep inside both polyhedra.
pub fn free_interior(p: &InternalForceProblem) -> DVector<f64> {
    let mut f = DVector::zeros(p.len());
    for c in p.contacts() {
        f[c.normal] = 5.0;
    }
    for t in p.tendons() {
        f[t.index] = 5.0;
    }
    f - p.particular()
}

/// A problem from explicit data with unit weights.
pub fn problem(
    fp: Vec<f64>,
    E: DMatrix<f64>,
    kappa: f64,
    contacts: Vec<ContactLimits>,
    tendons: Vec<TendonLimits>,
) -> InternalForceProblem {
    try_problem(fp, E, kappa, contacts, tendons).unwrap()
}

/// [`problem`], returning the constructor's error.
pub fn try_problem(
    fp: Vec<f64>,
    E: DMatrix<f64>,
    kappa: f64,
    contacts: Vec<ContactLimits>,
    tendons: Vec<TendonLimits>,
) -> Result<InternalForceProblem, handforce_problems::ProblemError> {
    parts("hand-built", DVector::from_vec(fp), E, kappa, 0.0, contacts, tendons)
}

/// A problem from all its parts.
pub fn parts(
    name: &str,
    fp: DVector<f64>,
    E: DMatrix<f64>,
    kappa: f64,
    eps: f64,
    contacts: Vec<ContactLimits>,
    tendons: Vec<TendonLimits>,
) -> Result<InternalForceProblem, handforce_problems::ProblemError> {
    InternalForceProblem::new(ProblemData {
        name: name.into(),
        particular: fp,
        internal_basis: E,
        kappa,
        norm_smoothing: eps,
        contacts,
        tendons,
        provenance: Provenance::default(),
    })
}

/// One point contact on fbar[0..3] (normal fbar[2]), f_max = 10 N, unit weights.
pub fn point_contact(mu: f64, f_min: f64) -> ContactLimits {
    ContactLimits {
        name: "c".into(),
        force: vec![0, 1, 2],
        moment: vec![],
        normal: 2,
        mu,
        torsion_mu: None,
        f_min,
        f_max: 10.0,
        weights: [1.0; 3],
    }
}

pub fn tendon(index: usize, t_min: f64, t_max: f64) -> TendonLimits {
    TendonLimits { name: format!("t{index}"), index, t_min, t_max, weights: [1.0, 1.0] }
}

/// The 1-norm rows written out in full from Table I: every sign of every force component
/// (the normal one included) and every moment sign; true when all hold at y.
pub fn full_one_norm_rows_hold(problem: &InternalForceProblem, y: &DVector<f64>, slack: f64) -> bool {
    let f = problem.fbar(y);
    let kappa = problem.kappa();
    let eps = problem.norm_smoothing();
    for c in problem.contacts() {
        for row in c.table_one() {
            let nf = if row.alpha != 0.0 { c.force.len() } else { 0 };
            let nm = if row.beta != 0.0 { c.moment.len() } else { 0 };
            for sf in 0..1usize << nf {
                for sm in 0..1usize << nm {
                    let sgn = |p: usize, j: usize| if (p >> j) & 1 == 1 { -1.0 } else { 1.0 };
                    let mut v = row.gamma * f[c.normal] + row.delta;
                    if nf > 0 {
                        v += row.alpha * (eps + (0..nf).map(|j| sgn(sf, j) * f[c.force[j]]).sum::<f64>());
                    }
                    if nm > 0 {
                        v += row.beta * (eps + (0..nm).map(|j| sgn(sm, j) * f[c.moment[j]]).sum::<f64>());
                    }
                    if v > -kappa + slack {
                        return false;
                    }
                }
            }
        }
    }
    problem.tendons().iter().all(|t| {
        let x = f[t.index];
        x <= t.t_max - kappa + slack && x >= t.t_min + kappa - slack
    })
}

/// Check a KKT certificate of `min 1/2 y'Py + q'y s.t. Ay <= u` at (y, lambda): primal and
/// dual feasibility, stationarity `P y + q + A' lambda = 0`, complementarity.
pub fn assert_kkt(qp: &PolyhedralQp, y: &DVector<f64>, lambda: &DVector<f64>, tol: f64) {
    let excess = qp.row_excess(y);
    let scale = 1.0 + lambda.amax();
    assert!(excess.max() <= tol, "primal infeasible: max excess {}", excess.max());
    assert!(lambda.min() >= -tol * scale, "negative multiplier {}", lambda.min());
    let stationarity = &qp.P * y + &qp.q + qp.A.transpose() * lambda;
    assert!(stationarity.amax() <= tol * scale, "stationarity residual {}", stationarity.amax());
    for r in 0..qp.num_rows() {
        let c = lambda[r].max(0.0) * excess[r].abs();
        assert!(c <= tol * scale, "complementarity at row {r}: lambda {} excess {}", lambda[r], excess[r]);
    }
}

/// The same QP solved by Clarabel (an interior-point method): status, y and J.
pub fn clarabel_qp(qp: &PolyhedralQp) -> (clarabel::solver::SolverStatus, DVector<f64>, f64) {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
    let rows =
        |M: &DMatrix<f64>| -> Vec<Vec<f64>> { (0..M.nrows()).map(|i| M.row(i).iter().copied().collect()).collect() };
    let P = CscMatrix::from(rows(&qp.P).iter().map(|r| r.iter())).to_triu();
    let A = CscMatrix::from(rows(&qp.A).iter().map(|r| r.iter()));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .unwrap();
    let cones = [SupportedConeT::NonnegativeConeT(qp.num_rows())];
    let mut solver = DefaultSolver::new(&P, qp.q.as_slice(), &A, qp.u.as_slice(), &cones, settings).unwrap();
    solver.solve();
    let y = DVector::from_vec(solver.solution.x.clone());
    let J = qp.objective(&y);
    (solver.solution.status, y, J)
}
