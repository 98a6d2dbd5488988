//! Every solver on a per-tick budget along a trajectory (real-time iteration, issue 21): the
//! consecutive ticks of a recorded motion, each solve started from the forces the same
//! solver returned at the previous tick ([`BenchConfig::warm`]) and stopped after K
//! iterations ([`SolveLimits::max_iterations`]) or a wall-clock budget
//! ([`SolveLimits::time_limit`]), whatever it had reached then; the next tick carries on
//! from that answer. Each answer is judged against V* of a converged newton-ls on the same
//! tick, measured beside the runs and never fed to them.
//!
//! This is the open-loop view: the ticks are those the converged controller recorded, so
//! a poor answer does not move the object. The closed loop on a budget (the forces a
//! budgeted solver returns drive the plant) is `record --iterations K` ([`crate::dynamic`]).

use handforce_problems::{InternalForceProblem, ProblemError, SolveLimits};
use handforce_solvers::registry::Registry;

use crate::bench::{run_set, BenchConfig, BenchRecord};
use crate::progress::Progress;
use crate::report::{BudgetData, BudgetRuns, BudgetSeries};
use crate::Error;

/// The iteration budgets per tick the report runs.
pub const ITERATION_BUDGETS: [usize; 3] = [1, 2, 3];

/// The time budget per tick the report runs (s): a tenth of a 1 kHz control period.
pub const TIME_BUDGET_S: f64 = 100e-6;

/// The reference solver whose converged answers give V*.
pub const REFEREE: &str = "newton-ls";

/// A per-tick budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// No budget beyond the solve limits: each solver to its own stopping test.
    Converged,
    /// At most this many iterations per tick (>= 1).
    Iterations(usize),
    /// At most this many seconds per tick (finite, > 0).
    Seconds(f64),
}

impl Budget {
    /// The budgets of the report: converged, [`ITERATION_BUDGETS`], [`TIME_BUDGET_S`].
    pub fn report_set() -> Vec<Budget> {
        let mut out = vec![Budget::Converged];
        out.extend(ITERATION_BUDGETS.iter().map(|&k| Budget::Iterations(k)));
        out.push(Budget::Seconds(TIME_BUDGET_S));
        out
    }

    /// Column label, e.g. `1 iteration`, `100 us`.
    pub fn label(&self) -> String {
        match *self {
            Budget::Converged => "converged".into(),
            Budget::Iterations(1) => "1 iteration".into(),
            Budget::Iterations(k) => format!("{k} iterations"),
            Budget::Seconds(s) => format!("{} us", handforce_problems::number::fmt_num(s * 1e6, Some(3))),
        }
    }

    /// `base` with this budget on top (the tighter of the two where both bound the same).
    pub fn limits(&self, base: &SolveLimits) -> Result<SolveLimits, Error> {
        let limits = match *self {
            Budget::Converged => *base,
            Budget::Iterations(k) => {
                SolveLimits { max_iterations: Some(base.max_iterations.map_or(k, |m| m.min(k))), ..*base }
            }
            Budget::Seconds(s) => SolveLimits { time_limit: base.time_limit.min(s), ..*base },
        };
        limits.validate().map_err(|e| ProblemError::invalid("budget", e.to_string()))?;
        Ok(limits)
    }
}

/// `(V - V*) / max(1, |V*|)`, NaN when either is not finite.
fn gap_to(v: f64, v_star: f64) -> f64 {
    if v.is_finite() && v_star.is_finite() {
        (v - v_star) / v_star.abs().max(1.0)
    } else {
        f64::NAN
    }
}

/// Consecutive ticks of one set, with their times.
#[derive(Debug, Clone, Copy)]
pub struct Ticks<'a> {
    /// The set's name.
    pub set: &'a str,
    /// The ticks, in order.
    pub problems: &'a [InternalForceProblem],
    /// Time of every tick (s).
    pub time_s: &'a [f64],
}

/// Run `solvers` (of `registry`) along `ticks` at every budget of `budgets`, warm-started
/// from tick to tick, once per tick, within `base`. V* per tick is [`REFEREE`]'s converged
/// answer (cold on the first tick, warm after). As a controller that starts at the optimum
/// (and as `record --iterations K` does), every budgeted run starts from the referee's
/// converged forces of the first tick: the runs, and the data, cover the ticks after it.
pub fn budget_data(
    ticks: Ticks,
    solvers: &[String],
    budgets: &[Budget],
    base: &SolveLimits,
    registry: &Registry,
    progress: &mut dyn Progress,
) -> Result<BudgetData, Error> {
    let Ticks { set, problems, time_s } = ticks;
    if time_s.len() != problems.len() {
        return Err(
            ProblemError::invalid("time_s", format!("{} times for {} ticks", time_s.len(), problems.len())).into()
        );
    }
    let config = |solvers: Vec<String>, limits: SolveLimits| BenchConfig {
        solvers,
        warm: true,
        repeat: 1,
        limits,
        ..Default::default()
    };
    let referee = run_set(set, problems, &config(vec![REFEREE.into()], *base), registry, progress)?;
    let v_star: Vec<f64> = referee
        .iter()
        .skip(1)
        .map(|r| if r.status == handforce_problems::Status::Optimal { r.objective } else { f64::NAN })
        .collect();
    let seed = match (referee.first(), problems.first()) {
        (Some(r), Some(p)) if r.status == handforce_problems::Status::Optimal => {
            Some(p.fbar(&nalgebra::DVector::from_column_slice(&r.y)))
        }
        _ => None,
    };
    let rest = problems.get(1..).unwrap_or_default();
    let mut out = BudgetData { set: set.into(), time_s: time_s.iter().skip(1).copied().collect(), budgets: Vec::new() };
    for budget in budgets {
        let c = BenchConfig { warm_seed: seed.clone(), ..config(solvers.to_vec(), budget.limits(base)?) };
        let records = run_set(set, rest, &c, registry, progress)?;
        out.budgets.push(BudgetRuns { label: budget.label(), series: series(solvers, &records, &v_star) });
    }
    Ok(out)
}

/// One series per solver from the records of one budget (in tick order per solver).
fn series(solvers: &[String], records: &[BenchRecord], v_star: &[f64]) -> Vec<BudgetSeries> {
    solvers
        .iter()
        .map(|name| {
            let mut s = BudgetSeries { solver: name.clone(), ..Default::default() };
            for (k, r) in records.iter().filter(|r| &r.solver == name).enumerate() {
                s.gap.push(gap_to(r.objective, v_star.get(k).copied().unwrap_or(f64::NAN)));
                s.violation_n.push(r.max_violation);
                s.margin_n.push(r.min_margin);
                s.solve_s.push(r.solve_seconds);
                s.iterations.push(r.iterations);
            }
            s
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_budget_tightens_the_base_limits_and_never_loosens_them() {
        let base = SolveLimits { time_limit: 1e-3, max_iterations: Some(2) };
        assert_eq!(Budget::Iterations(3).limits(&base).unwrap().max_iterations, Some(2));
        assert_eq!(Budget::Iterations(1).limits(&base).unwrap().max_iterations, Some(1));
        assert_eq!(Budget::Seconds(1e-4).limits(&base).unwrap().time_limit, 1e-4);
        assert_eq!(Budget::Seconds(1.0).limits(&base).unwrap().time_limit, 1e-3);
        assert_eq!(Budget::Converged.limits(&base).unwrap(), base);
        assert!(Budget::Seconds(0.0).limits(&base).is_err());
        assert!(Budget::Iterations(0).limits(&SolveLimits::default()).is_err());
    }

    #[test]
    fn labels_name_the_budget() {
        let labels: Vec<String> = Budget::report_set().iter().map(Budget::label).collect();
        assert_eq!(labels, ["converged", "1 iteration", "2 iterations", "3 iterations", "100 us"]);
    }

    #[test]
    fn the_gap_is_relative_above_one_and_absolute_below() {
        assert_eq!(gap_to(12.0, 10.0), 0.2);
        assert_eq!(gap_to(0.75, 0.5), 0.25);
        assert!(gap_to(f64::INFINITY, 1.0).is_nan());
        assert!(gap_to(1.0, f64::NAN).is_nan());
    }
}
