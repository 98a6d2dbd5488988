//! Dolan-More performance profiles of solve time (E. D. Dolan, J. J. More, "Benchmarking
//! optimization software with performance profiles", Math. Program. 91, 2002).
//!
//! For instance p and solver s with solve time t_{p,s}, the performance ratio is
//! r_{p,s} = t_{p,s} / min_s' t_{p,s'}, the minimum taken over the solvers that *succeeded*
//! on p, and r_{p,s} = infinity when s did not succeed. The profile of s is
//! rho_s(tau) = |{p : r_{p,s} <= tau}| / n_p over all n_p instances, so rho_s(1) is the
//! fraction of instances on which s was fastest and rho_s(tau) for large tau the fraction it
//! solved at all.
//!
//! **Success** (decided here, stated in the report's caption): status `optimal`, or, on an
//! instance where no solver returned `optimal`, status `infeasible` (a certificate) or
//! `violated` (the minimiser of V, which is the right answer of a V-minimiser there). A
//! certificate or a violated answer contradicted by another solver's feasible optimum is not
//! a success; `max_iterations` and `numerical_error` never are. A
//! solver without a record for an instance counts as failed on it. Instances are identified
//! by (set, instance name, index); times below a floor (the timer's resolution) are raised to
//! it so that a ratio is never 0/0.

use handforce_problems::Status;
use indexmap::IndexSet;

use crate::bench::BenchRecord;

/// Whether a record with `status` is a success, given whether any solver found a feasible
/// optimum (`optimal`) on the same instance. See the module documentation.
pub fn is_success(status: Status, feasible_found: bool) -> bool {
    status == Status::Optimal || (matches!(status, Status::Infeasible | Status::Violated) && !feasible_found)
}

/// Performance ratios r_{p,s} of every solver on every instance.
#[derive(Debug, Clone, PartialEq)]
pub struct PerformanceProfile {
    /// Solvers, in the order of their first record.
    pub solvers: Vec<String>,
    /// Instances as (set, instance name, index), in the order of their first record.
    pub instances: Vec<(String, String, usize)>,
    /// `ratios[s][p]` = r_{p,s} (>= 1), `f64::INFINITY` when solver s did not succeed on p.
    pub ratios: Vec<Vec<f64>>,
}

impl PerformanceProfile {
    /// Ratios from bench records, solve times raised to `time_floor_s` first. If a solver has
    /// several records for one instance, the last one counts.
    pub fn from_records(records: &[BenchRecord], time_floor_s: f64) -> Self {
        let floor = if time_floor_s.is_finite() && time_floor_s > 0.0 { time_floor_s } else { f64::MIN_POSITIVE };
        let key = |r: &'_ BenchRecord| (r.set.clone(), r.instance.clone(), r.index);
        let solvers: IndexSet<String> = records.iter().map(|r| r.solver.clone()).collect();
        let instances: IndexSet<(String, String, usize)> = records.iter().map(key).collect();
        let (ns, np) = (solvers.len(), instances.len());
        // status and time per (solver, instance)
        let mut cell: Vec<Vec<Option<(Status, f64)>>> = vec![vec![None; np]; ns];
        for r in records {
            if let (Some(s), Some(p)) = (solvers.get_index_of(&r.solver), instances.get_index_of(&key(r))) {
                cell[s][p] = Some((r.status, r.solve_seconds));
            }
        }
        let feasible: Vec<bool> =
            (0..np).map(|p| (0..ns).any(|s| matches!(cell[s][p], Some((Status::Optimal, _))))).collect();
        let time = |s: usize, p: usize| -> Option<f64> {
            match cell[s][p] {
                Some((status, t)) if is_success(status, feasible[p]) && !t.is_nan() => Some(t.max(floor)),
                _ => None,
            }
        };
        let best: Vec<f64> =
            (0..np).map(|p| (0..ns).filter_map(|s| time(s, p)).fold(f64::INFINITY, f64::min)).collect();
        let ratios = (0..ns)
            .map(|s| {
                (0..np)
                    .map(|p| match time(s, p) {
                        Some(t) if best[p].is_finite() => (t / best[p]).max(1.0),
                        _ => f64::INFINITY,
                    })
                    .collect()
            })
            .collect();
        Self { solvers: solvers.into_iter().collect(), instances: instances.into_iter().collect(), ratios }
    }

    /// rho_s(tau): the fraction of all instances on which solver `s` (index into
    /// [`Self::solvers`]) succeeded within a factor `tau` of the best time; with
    /// `tau = f64::INFINITY`, the fraction it solved. 0 when there are no instances or `s` is
    /// out of range.
    pub fn rho(&self, s: usize, tau: f64) -> f64 {
        match self.ratios.get(s) {
            // a failure (ratio infinity) is never within tau, not even tau = infinity
            Some(r) if !r.is_empty() => {
                r.iter().filter(|&&x| x.is_finite() && x <= tau).count() as f64 / r.len() as f64
            }
            _ => 0.0,
        }
    }

    /// Index of a solver by name.
    pub fn solver_index(&self, name: &str) -> Option<usize> {
        self.solvers.iter().position(|s| s == name)
    }

    /// The largest finite ratio of any solver (1 when none is finite).
    pub fn max_finite_ratio(&self) -> f64 {
        self.ratios.iter().flatten().copied().filter(|r| r.is_finite()).fold(1.0, f64::max)
    }

    /// Instances on which no solver succeeded.
    pub fn unsolved_instances(&self) -> usize {
        (0..self.instances.len()).filter(|&p| self.ratios.iter().all(|r| !r[p].is_finite())).count()
    }

    /// The step function rho_s as its corner points (tau, rho), from tau = 1 to `tau_max`:
    /// horizontal to each jump, vertical at it. Empty when `s` is out of range.
    pub fn curve(&self, s: usize, tau_max: f64) -> Vec<(f64, f64)> {
        let Some(r) = self.ratios.get(s) else { return Vec::new() };
        let n = r.len().max(1) as f64;
        let mut finite: Vec<f64> = r.iter().copied().filter(|x| x.is_finite()).collect();
        finite.sort_by(|a, b| a.total_cmp(b));
        let mut pts = Vec::with_capacity(2 * finite.len() + 2);
        let mut count = finite.iter().filter(|&&x| x <= 1.0).count();
        pts.push((1.0, count as f64 / n));
        for &x in finite.iter().filter(|&&x| x > 1.0 && x <= tau_max) {
            pts.push((x, count as f64 / n));
            count += 1;
            pts.push((x, count as f64 / n));
        }
        pts.push((tau_max.max(1.0), count as f64 / n));
        pts
    }
}
