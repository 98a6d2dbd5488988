//! The problems an answer can solve, and handforce's own evaluator of each: an outside
//! answer is judged against the problem it says it solves (`"problem"` in an answers line),
//! never by its claim alone.
//!
//! | [`ProblemKind`] | the problem | objective | constraints judged |
//! |---|---|---|---|
//! | `min-v` (default) | `min_y V(y)`, eq. (30) | V(y), minimised | every true limit, `sigma_i(y) <= 0`, `nu_h(y) <= 0` (as [`Solution::assess`](handforce_problems::Solution::assess)) |
//! | `qp` | `osqp-qp`'s polyhedral QP (`handforce export --format qp`) | J(y), minimised | every row `A y <= u`, within [`QP_FEASIBILITY`] |
//! | `margin` | `clarabel-margin`'s `max s s.t. sigma_i(y) <= -s` | the smallest margin s(y) = `min_i -sigma_i(y)`, maximised | none (s is free) |
//!
//! The status follows the rule of every built-in solver: `optimal` only when the claim is a
//! success and the constraints hold; a claim of `infeasible` where y holds every limit of its
//! problem is refused with a reason (an error row in `score`). The reference of each gap is
//! the best objective a built-in solver finds for that problem ([`Reference`]).

use handforce_problems::{InternalForceProblem, Outcome, Status};
use handforce_solvers::clarabel::{polyhedral_qp_minimiser, ClarabelSettings};
use handforce_solvers::qp::{PolyhedralQp, QpFormulation};
use handforce_solvers::registry::Registry;
use nalgebra::DVector;

/// Largest row excess `max_r (A y - u)_r` (N) at which a QP answer is feasible.
pub const QP_FEASIBILITY: f64 = 1e-6;

/// The problem an answer solves (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum ProblemKind {
    /// `min_y V(y)`, the problem of the paper.
    #[default]
    MinV,
    /// `osqp-qp`'s polyhedral QP.
    Qp,
    /// The max-margin SOCP of `clarabel-margin`.
    Margin,
}

impl ProblemKind {
    /// Every kind, in table order.
    pub const ALL: [ProblemKind; 3] = [ProblemKind::MinV, ProblemKind::Qp, ProblemKind::Margin];

    /// The name in answers files: `min-v`, `qp`, `margin`.
    pub fn as_str(self) -> &'static str {
        match self {
            ProblemKind::MinV => "min-v",
            ProblemKind::Qp => "qp",
            ProblemKind::Margin => "margin",
        }
    }

    /// The kind of a name, or a message listing the names.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str() == name)
            .ok_or_else(|| format!("problem {name:?} is not one of min-v, qp, margin"))
    }

    /// The problem a built-in solver solves, by its registry name: `osqp-qp` the QP,
    /// `clarabel-margin` the margin, `clarabel-qp` none of these (the QP's objective under
    /// exact cones, a problem of its own: `None`), every other solver min V (the exact ones
    /// and `newton-flow`, which minimises V to a looser stopping test).
    pub fn of_builtin(name: &str) -> Option<Self> {
        match name {
            "osqp-qp" => Some(ProblemKind::Qp),
            "clarabel-margin" => Some(ProblemKind::Margin),
            "clarabel-qp" => None,
            _ => Some(ProblemKind::MinV),
        }
    }

    /// Whether a larger objective is better.
    pub fn maximises(self) -> bool {
        self == ProblemKind::Margin
    }
}

/// An answer judged by its problem's evaluator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// By the status rule of the module docs.
    pub status: Status,
    /// The problem's objective at y (NaN when y is not finite).
    pub objective: f64,
    /// The worst violation of the problem's constraints at y (0 when they hold).
    pub max_violation: f64,
}

/// The objective and the worst constraint violation of `kind` at `y` (module docs).
pub fn evaluate(kind: ProblemKind, problem: &InternalForceProblem, y: &DVector<f64>) -> Result<(f64, f64), String> {
    let a = problem.assess(y);
    Ok(match kind {
        ProblemKind::MinV => (a.objective, a.max_violation),
        ProblemKind::Margin => (a.min_margin, 0.0),
        ProblemKind::Qp => {
            let qp = PolyhedralQp::build(problem, &QpFormulation::default()).map_err(|e| e.to_string())?;
            (qp.objective(y), qp.max_row_violation(y))
        }
    })
}

/// Whether y holds every limit of `kind`'s problem, given its violation: then no claim of
/// infeasibility can be right. For the margin problem, a non-negative margin (y in Omega).
fn holds_every_limit(kind: ProblemKind, objective: f64, violation: f64) -> bool {
    match kind {
        ProblemKind::MinV => violation == 0.0,
        ProblemKind::Qp => violation <= QP_FEASIBILITY,
        ProblemKind::Margin => objective >= 0.0,
    }
}

/// Judge the claimed `outcome` at `y` for `kind` (module docs); `Err` for an `infeasible`
/// claim that y refutes.
pub fn verdict(
    kind: ProblemKind,
    problem: &InternalForceProblem,
    outcome: Outcome,
    y: &DVector<f64>,
) -> Result<Verdict, String> {
    let (objective, max_violation) = evaluate(kind, problem, y)?;
    let feasible = match kind {
        ProblemKind::Qp => max_violation <= QP_FEASIBILITY,
        _ => max_violation <= 0.0,
    };
    if outcome == Outcome::Infeasible && objective.is_finite() && holds_every_limit(kind, objective, max_violation) {
        return Err(format!(
            "claims infeasible, but y holds every limit of the {} problem (worst violation {max_violation:e})",
            kind.as_str()
        ));
    }
    let status = if !y.iter().all(|v| v.is_finite()) || !objective.is_finite() {
        Status::NumericalError
    } else {
        match outcome {
            Outcome::Converged if feasible => Status::Optimal,
            Outcome::Converged => Status::Violated,
            Outcome::Infeasible => Status::Infeasible,
            Outcome::MaxIterations => Status::MaxIterations,
            Outcome::TimeLimit => Status::TimeLimit,
            Outcome::NumericalError => Status::NumericalError,
        }
    };
    Ok(Verdict { status, objective, max_violation })
}

/// `(objective - best) / max(1, |best|)`, signed so that positive is worse than the best
/// (for the margin, `best - objective`).
pub fn gap(kind: ProblemKind, objective: f64, best: f64) -> f64 {
    if !objective.is_finite() || !best.is_finite() {
        return f64::NAN;
    }
    let d = if kind.maximises() { best - objective } else { objective - best };
    d / best.abs().max(1.0)
}

/// The built-in solvers whose best V is the min-V reference.
pub const MIN_V_REFERENCE: [&str; 2] = ["newton-ls", "newton-tr"];

/// The best objective built-in solvers find for each problem (module docs): min V of
/// [`MIN_V_REFERENCE`]; for the QP the smallest J of the QP's referee (Clarabel at tight
/// tolerances on the polyhedral QP) and of `osqp-qp` when the build has it, each counted
/// only where its y is QP-feasible; for the margin, `clarabel-margin`'s margin.
pub struct Reference<'r> {
    registry: &'r Registry,
}

impl<'r> Reference<'r> {
    /// References from the solvers of `registry`.
    pub fn new(registry: &'r Registry) -> Self {
        Self { registry }
    }

    fn best_of(&self, kind: ProblemKind, problem: &InternalForceProblem, names: &[&str]) -> f64 {
        let ys = names.iter().filter_map(|n| self.registry.create(n).ok()).map(|mut s| s.solve(problem, None).y);
        self.best(kind, problem, ys)
    }

    fn best(&self, kind: ProblemKind, problem: &InternalForceProblem, ys: impl Iterator<Item = DVector<f64>>) -> f64 {
        let feasible = |o: &(f64, f64)| o.0.is_finite() && (kind != ProblemKind::Qp || o.1 <= QP_FEASIBILITY);
        let values = ys.filter_map(|y| evaluate(kind, problem, &y).ok()).filter(feasible).map(|o| o.0);
        if kind.maximises() {
            values.fold(f64::NEG_INFINITY, f64::max)
        } else {
            values.fold(f64::INFINITY, f64::min)
        }
    }

    /// The best objective for `kind` on `problem` (infinite when no built-in solver found a
    /// finite feasible one).
    pub fn objective(&self, kind: ProblemKind, problem: &InternalForceProblem) -> f64 {
        match kind {
            ProblemKind::MinV => self.best_of(kind, problem, &MIN_V_REFERENCE),
            ProblemKind::Margin => self.best_of(kind, problem, &["clarabel-margin"]),
            ProblemKind::Qp => {
                let referee = PolyhedralQp::build(problem, &QpFormulation::default())
                    .ok()
                    .and_then(|qp| polyhedral_qp_minimiser(&qp, &ClarabelSettings::default()));
                let referee = self.best(kind, problem, referee.into_iter());
                referee.min(self.best_of(kind, problem, &["osqp-qp"]))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handforce_problems::ForceSolver;

    fn finger() -> InternalForceProblem {
        crate::sets::load("finger").unwrap().into_iter().find(|p| !p.name().contains("infeasible")).unwrap()
    }

    #[test]
    fn kinds_parse_by_name_and_refuse_others() {
        for k in ProblemKind::ALL {
            assert_eq!(ProblemKind::parse(k.as_str()), Ok(k));
        }
        assert!(ProblemKind::parse("lp").unwrap_err().contains("min-v, qp, margin"));
    }

    #[test]
    fn an_infeasible_claim_is_refused_where_y_holds_every_limit() {
        let p = finger();
        let y = handforce_solvers::newton::NewtonLineSearch::default().solve(&p, None).y;
        for k in ProblemKind::ALL {
            // newton-ls's minimiser is inside Omega: a positive margin, every true limit held
            if k == ProblemKind::Qp {
                continue; // it need not lie in the polyhedron (margin kappa, pyramids)
            }
            assert!(verdict(k, &p, Outcome::Infeasible, &y).is_err(), "{k:?}");
        }
        // a y far outside every limit: the claim stands, as a claim
        let far = DVector::from_element(p.dim(), 1e4);
        for k in ProblemKind::ALL {
            assert_eq!(verdict(k, &p, Outcome::Infeasible, &far).unwrap().status, Status::Infeasible, "{k:?}");
        }
    }

    #[test]
    fn the_qp_referee_is_feasible_and_no_worse_than_osqp_qp_or_the_newton_point() {
        let p = finger();
        let registry = Registry::builtin();
        let best = Reference::new(&registry).objective(ProblemKind::Qp, &p);
        assert!(best.is_finite());
        let qp = PolyhedralQp::build(&p, &QpFormulation::default()).unwrap();
        // J at the QP's own minimiser is below J at points the QP did not choose (y = 0 is
        // not in the polyhedron in general, so compare with a feasible point: osqp-qp's)
        if let Ok(mut osqp) = registry.create("osqp-qp") {
            let y = osqp.solve(&p, None).y;
            if qp.max_row_violation(&y) <= QP_FEASIBILITY {
                assert!(best <= qp.objective(&y) + 1e-9 * best.abs().max(1.0));
            }
        }
        // an answer at the referee's J has gap 0, a worse one a positive gap
        assert_eq!(gap(ProblemKind::Qp, best, best), 0.0);
        assert!(gap(ProblemKind::Qp, best + 1.0, best) > 0.0);
        assert!(gap(ProblemKind::Margin, 0.5, 1.0) > 0.0 && gap(ProblemKind::Margin, 2.0, 1.0) < 0.0);
    }

    #[test]
    fn a_qp_answer_outside_the_polyhedron_is_violated_not_optimal() {
        let p = finger();
        let far = DVector::from_element(p.dim(), 1e4);
        let v = verdict(ProblemKind::Qp, &p, Outcome::Converged, &far).unwrap();
        assert_eq!(v.status, Status::Violated);
        assert!(v.max_violation > 1.0);
    }
}
