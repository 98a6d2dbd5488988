//! The benchmark harness behind `handforce bench` and the report: every solver on every
//! instance, solve time as the median of N interleaved repeats, and the metrics that
//! answer "how good, how safe": V, the gap to the best V any solver found, the violation of
//! the true constraints, the smallest margin, iterations.

use std::collections::BTreeMap;
use std::path::Path;

use handforce_problems::{Harness, InternalForceProblem, Solution, SolveLimits, Start, Status, WarmChain};
use handforce_solvers::registry::Registry;
use serde::Serialize;

pub use handforce_problems::stats::{median, percentile};

use crate::progress::Progress;
use crate::Error;

mod csv_rows;
mod summary;

pub use csv_rows::{records_csv, CSV_COLUMNS};
pub use summary::{summarise, summary_table, SummaryRow, SUMMARY_LEGEND};

/// What to run.
#[derive(Debug, Clone)]
pub struct BenchConfig {
    /// Solver names (of the registry the run is given).
    pub solvers: Vec<String>,
    /// Solves per (solver, instance); the reported time is their median. A solve slower than
    /// [`REPEAT_BELOW_SECONDS`] is done once.
    pub repeat: usize,
    /// Warm start every solve from the same solver's answer on the previous instance of the
    /// set (a trajectory); the first instance is solved cold, or from [`Self::warm_seed`].
    pub warm: bool,
    /// With `warm`: the forces fbar every solver's first solve starts from (the answer of
    /// the tick before the set's first, as a controller that starts at the optimum has it);
    /// `None`: the first solve is cold. Only the chunk that holds the first instance uses it.
    pub warm_seed: Option<nalgebra::DVector<f64>>,
    /// With `warm`: from the third instance of a chunk on, start from the linear
    /// extrapolation of the same solver's two previous answers' forces
    /// ([`Start::Predicted`], `2 f_k-1 - f_k-2` projected), not from the last one's alone.
    pub predict: bool,
    /// Worker threads, 1..=256 (see [`run_set`]).
    pub threads: usize,
    /// Run every solver at this tolerance ([`SolverEntry::with_tolerance`]); `None`: each
    /// solver's default settings.
    ///
    /// [`SolverEntry::with_tolerance`]: handforce_solvers::registry::SolverEntry::with_tolerance
    pub tolerance: Option<f64>,
    /// The limits of every solve: the wall-clock limit (a solve that reaches it ends
    /// `time_limit`) and an optional iteration budget per solve (with `warm`, a real-time
    /// iteration scheme: each tick's solve stops after that many iterations and the next
    /// tick starts from what it returned).
    pub limits: SolveLimits,
}

impl Default for BenchConfig {
    /// No solvers, one repeat, cold, one thread, default tolerances and limits.
    fn default() -> Self {
        Self {
            solvers: Vec::new(),
            repeat: 1,
            warm: false,
            threads: 1,
            tolerance: None,
            limits: SolveLimits::default(),
            warm_seed: None,
            predict: false,
        }
    }
}

/// One (solver, instance) result.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRecord {
    /// Problem set.
    pub set: String,
    /// Instance name.
    pub instance: String,
    /// Position of the instance in its set.
    pub index: usize,
    /// e, number of free parameters.
    pub dim: usize,
    /// N, length of fbar.
    pub len: usize,
    /// Barrier terms (constraints): 3 per contact, 2 per tendon.
    pub constraints: usize,
    /// Solver name.
    pub solver: String,
    /// The tolerance the solver ran at (`bench --tolerances`), `null` for its defaults.
    pub tolerance: Option<f64>,
    /// Status.
    pub status: Status,
    /// V at the returned y.
    pub objective: f64,
    /// (V - V_best) / max(1, |V_best|), V_best the smallest V any solver found on this instance.
    pub gap: f64,
    /// Violation of the true constraints (no kappa).
    pub max_violation: f64,
    /// Smallest margin.
    pub min_margin: f64,
    /// Iterations.
    pub iterations: usize,
    /// Setup seconds (median over repeats, [`Solution::setup_seconds`]); with `--warm` they
    /// include the projection of the previous answer onto this instance's basis
    /// ([`InternalForceProblem::warm_start_into`]), both timed by [`Harness::solve`].
    pub setup_seconds: f64,
    /// Solve seconds (median over repeats, [`Solution::solve_seconds`]).
    pub solve_seconds: f64,
    /// Seconds of the work after the answer for the next solve (median over repeats,
    /// [`Solution::after_seconds`]): not in the answer's latency, in the tick's work.
    pub after_seconds: f64,
    /// Heap allocations inside the timed solve (the largest over repeats), for the solvers
    /// that count them (the Newton family); `null` otherwise.
    pub allocations: Option<u64>,
    /// The flop rate of a Newton solve of at least one iteration; `null` for other solvers.
    pub flops: Option<FlopRate>,
    /// Passes of the solver's inner method, for solvers that solve in passes
    /// ([`Solution::passes`]: the Clarabel solvers); `null` otherwise. `iterations` is the
    /// sum over the passes.
    pub passes: Option<usize>,
    /// The free vector y.
    pub y: Vec<f64>,
}

/// The flop rate of one Newton solve against the core's peak, measured in the same run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlopRate {
    /// Flops of one iteration ([`iteration_flops`](handforce_solvers::newton::iteration_flops)).
    pub iteration_flops: f64,
    /// Achieved GFLOP/s: `iteration_flops * iterations / solve_seconds`.
    pub gflops: f64,
    /// The core's peak GFLOP/s ([`crate::peak::peak_gflops`]), measured once per process.
    pub peak_gflops: f64,
}

/// Solves slower than this (seconds, the first of an instance) are not repeated: machine
/// noise is small against them, and repeating them is what made the main job long (the
/// slowest solver on the longest set, every solve three times). Faster solves are repeated
/// `BenchConfig::repeat` times and their median is reported.
pub const REPEAT_BELOW_SECONDS: f64 = 2e-3;

/// Run `config` on the instances of one set with the solvers of `registry`; `progress` is
/// told after every instance (with several threads, after every chunk of a warm run and at
/// the end of a cold one).
///
/// With `config.threads = k > 1` the instances are solved in parallel (rayon, a pool of k
/// threads). A warm run cuts them into k contiguous chunks, each starting cold and with
/// solvers of its own ([`chunk_size`]). A cold run's solves are independent of each other,
/// so every thread takes the next instance left, one at a time, with one set of solvers
/// (one workspace each) for all the instances it takes. Records come back in instance order
/// either way.
pub fn run_set(
    set: &str,
    problems: &[InternalForceProblem],
    config: &BenchConfig,
    registry: &Registry,
    progress: &mut dyn Progress,
) -> Result<Vec<BenchRecord>, Error> {
    use handforce_problems::bounds;
    bounds::count("repeat", config.repeat, bounds::MAX_REPEAT)?;
    bounds::count("threads", config.threads, bounds::MAX_THREADS)?;
    for n in &config.solvers {
        registry.get(n)?;
    }
    progress.start(set, problems.len() as u64);
    let per_instance = config.solvers.len().max(1);
    let out = if config.threads == 1 || problems.len() < 2 {
        let mut worker = Worker::new(config, registry, config.warm_seed.clone())?;
        worker.solve_chunk(set, problems, 0, config, &mut |k| progress.advance(k as u64))
    } else if config.warm {
        use rayon::prelude::*;
        let size = chunk_size(problems.len(), config.threads);
        let chunks: Vec<Result<Vec<BenchRecord>, Error>> = pool(config.threads)?.install(|| {
            problems
                .par_chunks(size)
                .enumerate()
                .map(|(c, chunk)| {
                    let seed = if c == 0 { config.warm_seed.clone() } else { None };
                    let mut worker = Worker::new(config, registry, seed)?;
                    Ok(worker.solve_chunk(set, chunk, c * size, config, &mut |_| {}))
                })
                .collect()
        });
        let mut out = Vec::with_capacity(problems.len() * per_instance);
        for chunk in chunks {
            out.extend(chunk?);
            progress.advance((out.len() / per_instance) as u64);
        }
        out
    } else {
        // one worker a thread, each taking the next instance left: solves along a motion
        // differ in cost from one part of it to another
        let next = std::sync::atomic::AtomicUsize::new(0);
        let parts: Vec<Result<Vec<BenchRecord>, Error>> = pool(config.threads)?.broadcast(|_| {
            let mut worker = Worker::new(config, registry, None)?;
            let mut mine = Vec::new();
            loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(p) = problems.get(k) else { break };
                worker.solve(set, p, k, config, &mut mine);
            }
            Ok(mine)
        });
        let mut out = Vec::with_capacity(problems.len() * per_instance);
        for part in parts {
            out.extend(part?);
        }
        // a stable sort: each instance's records stay in the solvers' order
        out.sort_by_key(|r| r.index);
        progress.advance(problems.len() as u64);
        out
    };
    progress.finish();
    Ok(out)
}

/// The instances per chunk of a warm [`run_set`] with `threads > 1` workers: the set in
/// `threads` contiguous chunks (each starts cold, so more chunks would change its answers).
/// A cold run is not cut into chunks: its instances go one by one to whichever thread is
/// free.
///
/// ```
/// use handforce::bench::chunk_size;
/// assert_eq!(chunk_size(1500, 2), 750);
/// assert_eq!(chunk_size(3, 2), 2);
/// assert_eq!(chunk_size(1, 4), 1);
/// ```
pub fn chunk_size(instances: usize, threads: usize) -> usize {
    instances.div_ceil(threads.max(1)).max(1)
}

/// The rayon pool of `threads` workers, built on first use and kept for the process (a
/// throughput measurement runs the same set many times: spawning the threads for every
/// run would be timed with it).
fn pool(threads: usize) -> Result<std::sync::Arc<rayon::ThreadPool>, Error> {
    use std::sync::{Arc, Mutex};
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(t, _)| *t == threads) {
        return Ok(p.clone());
    }
    let p = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::io("(thread pool)", std::io::Error::other(e.to_string())))?,
    );
    pools.push((threads, p.clone()));
    Ok(p)
}

/// The solvers of one thread of [`run_set`] and their state along the instances it solves
/// in order: each solver's harness (which times every solve) and its last two answers (the
/// warm start and the predictor).
struct Worker {
    solvers: Vec<Box<dyn handforce_problems::ForceSolver>>,
    chains: Vec<WarmChain>,
    harnesses: Vec<Harness>,
}

impl Worker {
    /// The solvers of `config`; a warm chain starts from `seed` when there is one.
    fn new(
        config: &BenchConfig,
        registry: &Registry,
        seed: Option<nalgebra::DVector<f64>>,
    ) -> Result<Self, handforce_solvers::registry::SolverLookupError> {
        let solvers = config
            .solvers
            .iter()
            .map(|n| match config.tolerance {
                None => registry.create(n),
                Some(tol) => registry.create_at(n, tol),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let n = solvers.len();
        Ok(Self { solvers, chains: vec![WarmChain::seeded(seed); n], harnesses: vec![Harness::new(config.limits); n] })
    }

    /// [`Self::solve`] on each instance of a contiguous chunk of `set` in order, the first
    /// being instance number `offset`; `done(k)` after the chunk's first k.
    fn solve_chunk(
        &mut self,
        set: &str,
        problems: &[InternalForceProblem],
        offset: usize,
        config: &BenchConfig,
        done: &mut dyn FnMut(usize),
    ) -> Vec<BenchRecord> {
        let mut out = Vec::with_capacity(problems.len() * self.solvers.len());
        for (k, p) in problems.iter().enumerate() {
            self.solve(set, p, offset + k, config, &mut out);
            done(k + 1);
        }
        out
    }

    /// Every solver on instance number `index` of `set`, `config.repeat` times: one record
    /// per solver onto `out`, their gaps among themselves. Cold, the repeats are interleaved
    /// (every solver once per round), so that the machine's noise hits all alike. Warm, each
    /// solver's repeats come one after another, as a controller runs one solver with its
    /// data in cache: interleaved warm solves of a few microseconds read up to 2x slow for the
    /// solver that follows one whose millisecond solves flush the caches (newton-ls after
    /// clarabel-socp: 4.4-4.9 against 2.3-2.9 us second in line, on the same ticks).
    fn solve(
        &mut self,
        set: &str,
        p: &InternalForceProblem,
        index: usize,
        config: &BenchConfig,
        out: &mut Vec<BenchRecord>,
    ) {
        let n = self.solvers.len();
        let repeat = config.repeat;
        let mut times: Vec<Vec<[f64; 3]>> = vec![Vec::with_capacity(repeat); n];
        let mut last: Vec<Option<Solution>> = vec![None; n];
        let mut allocations: Vec<Option<u64>> = vec![None; n];
        // each repeat from the state the previous instance left (`save_state`: a copy of the
        // solver's state, so only when there are repeats); a solver whose first solve took
        // longer than REPEAT_BELOW_SECONDS is timed once
        if repeat > 1 {
            for s in &mut self.solvers {
                s.save_state();
            }
        }
        let order: Vec<(usize, usize)> = if config.warm {
            (0..n).flat_map(|k| (0..repeat).map(move |round| (round, k))).collect()
        } else {
            (0..repeat).flat_map(|round| (0..n).map(move |k| (round, k))).collect()
        };
        for (round, k) in order {
            if round > 0 && times[k][0][1] > REPEAT_BELOW_SECONDS {
                continue;
            }
            let s = &mut self.solvers[k];
            if round > 0 {
                s.restore_state();
            }
            // the projection of the previous answer is in the harness's setup_seconds
            let start = match (config.warm, config.predict) {
                (false, _) => Start::Cold,
                (true, true) => self.chains[k].start(),
                (true, false) => Start::along(self.chains[k].last(), None, None),
            };
            let sol = self.harnesses[k].solve(s.as_mut(), p, start);
            times[k].push([sol.setup_seconds, sol.solve_seconds, sol.after_seconds]);
            allocations[k] = sol.allocations.map(|a| a.max(allocations[k].unwrap_or(0)));
            last[k] = Some(sol);
        }
        let first = out.len();
        for (k, sol) in last.into_iter().enumerate() {
            let sol = sol.expect("repeat >= 1");
            let column = |i: usize| -> Vec<f64> { times[k].iter().map(|t| t[i]).collect() };
            let solve_seconds = median(&column(1));
            let newton = handforce_solvers::newton::NAMES.contains(&sol.solver.as_str());
            let flops = (newton && sol.iterations > 0 && solve_seconds > 0.0).then(|| {
                let iteration_flops = handforce_solvers::newton::iteration_flops(p);
                FlopRate {
                    iteration_flops,
                    gflops: iteration_flops * sol.iterations as f64 / solve_seconds * 1e-9,
                    peak_gflops: crate::peak::peak_gflops(),
                }
            });
            out.push(BenchRecord {
                set: set.to_string(),
                instance: p.name().to_string(),
                index,
                dim: p.dim(),
                len: p.len(),
                constraints: p.num_constraints(),
                solver: sol.solver.clone(),
                tolerance: config.tolerance,
                status: sol.status,
                objective: sol.objective,
                gap: f64::NAN,
                max_violation: sol.max_violation,
                min_margin: sol.min_margin,
                iterations: sol.iterations,
                setup_seconds: median(&column(0)),
                solve_seconds,
                after_seconds: median(&column(2)),
                allocations: allocations[k],
                flops,
                passes: sol.passes,
                y: sol.y.iter().cloned().collect(),
            });
            self.chains[k].push(sol.fbar.clone());
        }
        recompute_gaps(&mut out[first..]);
    }
}

/// Instances per second of one solver on one set with `threads` threads: the wall-clock
/// time of [`run_set`] over the set with that solver alone, cold, one repeat.
#[derive(Debug, Clone, Serialize)]
pub struct Throughput {
    /// Problem set.
    pub set: String,
    /// Solver.
    pub solver: String,
    /// Worker threads.
    pub threads: usize,
    /// Instances solved.
    pub instances: usize,
    /// Wall-clock seconds for all of them.
    pub wall_seconds: f64,
}

impl Throughput {
    /// Instances per second.
    pub fn per_second(&self) -> f64 {
        self.instances as f64 / self.wall_seconds
    }
}

/// How long the repeats of one solver's throughput measurement may take in all (s): fast
/// solvers are measured more often (up to the `repeat` asked for), slow ones at least twice.
/// On this 2-core virtual machine the second core is sometimes much slower for seconds at a
/// time, and only the fastest run of each thread count is kept: 1.5 s gives a fast solver
/// about ten rounds of its 0.05 s runs to find a quiet one.
pub const THROUGHPUT_BUDGET_SECONDS: f64 = 1.5;

/// The fewest instances of one throughput run ([`throughput`]): all of them when there are
/// fewer.
pub const THROUGHPUT_MIN_INSTANCES: usize = 100;

/// How long one single-thread throughput run should take (s), for [`throughput`] to choose
/// its instance count: a run of a few milliseconds measures the start and end of the
/// worker threads more than the solves (on 100 paper-ellipse ticks newton-ls read 1.54x with
/// 2 threads, 1.94x on all 1500).
pub const THROUGHPUT_RUN_SECONDS: f64 = 0.05;

/// [`Throughput`] of every solver of `solvers` on the first instances of `problems` with
/// every thread count of `threads`, the fastest of its runs kept (noise only slows a run
/// down; on a shared 2-core machine the second core is sometimes much slower for a while).
/// Each solver's instance count is chosen by a first single-thread run (not kept) on
/// [`THROUGHPUT_MIN_INSTANCES`]: as many as take about [`THROUGHPUT_RUN_SECONDS`] on one
/// thread, at least that many, at most all. The thread counts are interleaved round by
/// round, so that a slow period hits each alike; rounds continue up to `repeat` (at least 2)
/// while the solver's runs so far took less than [`THROUGHPUT_BUDGET_SECONDS`].
pub fn throughput(
    set: &str,
    problems: &[InternalForceProblem],
    solvers: &[String],
    threads: &[usize],
    repeat: usize,
    registry: &Registry,
) -> Result<Vec<Throughput>, Error> {
    let mut out = Vec::new();
    for s in solvers {
        let timed = |problems: &[InternalForceProblem], threads: usize| -> Result<f64, Error> {
            let config = BenchConfig { solvers: vec![s.clone()], threads, ..Default::default() };
            let t0 = std::time::Instant::now();
            run_set(set, problems, &config, registry, &mut crate::progress::Silent)?;
            Ok(t0.elapsed().as_secs_f64())
        };
        let first = problems.len().min(THROUGHPUT_MIN_INSTANCES);
        let per_instance = timed(&problems[..first], 1)? / first.max(1) as f64;
        let wanted = (THROUGHPUT_RUN_SECONDS / per_instance).ceil();
        let n = if wanted.is_finite() { (wanted as usize).clamp(first, problems.len()) } else { problems.len() };
        let mut best = vec![f64::INFINITY; threads.len()];
        let mut spent = 0.0;
        for round in 0..repeat.max(2) {
            if round >= 2 && spent >= THROUGHPUT_BUDGET_SECONDS {
                break;
            }
            for (k, &t) in threads.iter().enumerate() {
                let wall = timed(&problems[..n], t)?;
                spent += wall;
                best[k] = best[k].min(wall);
            }
        }
        out.extend(threads.iter().zip(best).map(|(&t, wall_seconds)| Throughput {
            set: set.into(),
            solver: s.clone(),
            threads: t,
            instances: n,
            wall_seconds,
        }));
    }
    Ok(out)
}

/// Set every record's `gap`: `(V - V_best) / max(1, |V_best|)` with `V_best` the smallest
/// finite V of the records of the same instance (set, name, index); NaN where V is not
/// finite. Used for the solvers of one run and again when outside answers join it.
pub fn recompute_gaps(records: &mut [BenchRecord]) {
    let mut best: BTreeMap<(String, String, usize), f64> = BTreeMap::new();
    for r in records.iter().filter(|r| r.objective.is_finite()) {
        let b = best.entry((r.set.clone(), r.instance.clone(), r.index)).or_insert(f64::INFINITY);
        *b = b.min(r.objective);
    }
    for r in records.iter_mut() {
        let b = best.get(&(r.set.clone(), r.instance.clone(), r.index)).copied().unwrap_or(f64::NAN);
        r.gap = if r.objective.is_finite() && b.is_finite() {
            ((r.objective - b) / b.abs().max(1.0)).max(0.0)
        } else {
            f64::NAN
        };
    }
}

/// `handforce bench`: [`run_set`] on every `(set name, instances)` in order.
pub fn run_bench(
    sets: &[(String, Vec<InternalForceProblem>)],
    config: &BenchConfig,
    registry: &Registry,
    progress: &mut dyn Progress,
) -> Result<Vec<BenchRecord>, Error> {
    let mut records = Vec::new();
    for (name, problems) in sets {
        records.extend(run_set(name, problems, config, registry, progress)?);
    }
    Ok(records)
}

/// The tolerances of the report's work-precision pass and the default of
/// `bench --tolerances` examples.
pub const SWEEP_TOLERANCES: [f64; 3] = [1e-3, 1e-6, 1e-9];

/// A work-precision sweep: [`run_bench`] once per tolerance with every solver of
/// `config.solvers` that has a tolerance knob (the others are left out), each at that
/// tolerance; the records carry it in `tolerance`, and gaps are recomputed over the whole
/// sweep (V_best the smallest V found at any tolerance).
pub fn tolerance_sweep(
    sets: &[(String, Vec<InternalForceProblem>)],
    config: &BenchConfig,
    tolerances: &[f64],
    registry: &Registry,
    progress: &mut dyn Progress,
) -> Result<Vec<BenchRecord>, Error> {
    let solvers: Vec<String> =
        config.solvers.iter().filter(|n| registry.get(n).is_ok_and(|e| e.with_tolerance.is_some())).cloned().collect();
    let mut records = Vec::new();
    if solvers.is_empty() {
        return Ok(records);
    }
    for &tol in tolerances {
        let at = BenchConfig { solvers: solvers.clone(), tolerance: Some(tol), ..config.clone() };
        records.extend(run_bench(sets, &at, registry, progress)?);
    }
    recompute_gaps(&mut records);
    Ok(records)
}

/// Write `bench.csv`, `bench.json`, `summary.json` and `summary.txt` of `records` to `dir`
/// (created if missing); `registry` says which solvers minimise V ([`summary_table`]).
pub fn write_bench_files(dir: &Path, records: &[BenchRecord], registry: &Registry) -> Result<(), Error> {
    handforce_problems::io::ensure_dir(dir)?;
    let summary = summarise(records);
    let write = |file: &str, text: String| -> Result<(), Error> {
        let path = dir.join(file);
        handforce_problems::io::write_atomic(&path, text.as_bytes()).map_err(|e| Error::io(path, e))
    };
    write("bench.csv", records_csv(records))?;
    write("bench.json", serde_json::to_string_pretty(records).expect("records serialise"))?;
    write("summary.json", serde_json::to_string_pretty(&summary).expect("summary serialises"))?;
    write("summary.txt", summary_table(&summary, registry))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cold run hands instances to threads one at a time and a warm run cuts the set into
    /// one chunk per thread: either way the records come back in instance order, with the
    /// answers of one thread (cold) or of one thread per chunk (warm, each chunk starting
    /// cold), also with more threads than instances.
    #[test]
    fn threads_keep_the_order_and_the_answers() {
        let problems = crate::sets::load("finger").unwrap();
        let problems = &problems[..7];
        let registry = Registry::builtin();
        let run = |threads: usize, warm: bool, part: &[InternalForceProblem]| {
            let config = BenchConfig {
                solvers: vec!["newton-ls".into(), "newton-tr".into()],
                threads,
                warm,
                repeat: 1,
                ..Default::default()
            };
            run_set("finger", part, &config, &registry, &mut crate::progress::Silent).unwrap()
        };
        let same = |a: &[BenchRecord], b: &[BenchRecord]| {
            assert_eq!(a.len(), b.len());
            for (a, b) in a.iter().zip(b) {
                assert_eq!((&a.instance, a.index, &a.solver, a.status), (&b.instance, b.index, &b.solver, b.status));
                assert_eq!((a.objective.to_bits(), &a.y), (b.objective.to_bits(), &b.y));
            }
        };
        let one = run(1, false, problems);
        assert_eq!(one.len(), 14);
        assert!(one.windows(2).all(|w| w[0].index <= w[1].index));
        same(&one, &run(2, false, problems));
        same(&one, &run(9, false, problems));
        // warm with 2 threads: chunks 0..4 and 4..7, each a warm chain of its own
        let size = chunk_size(problems.len(), 2);
        let two = run(2, true, problems);
        let mut chains = run(1, true, &problems[..size]);
        let mut rest = run(1, true, &problems[size..]);
        for r in &mut rest {
            r.index += size;
        }
        chains.extend(rest);
        same(&two, &chains);
    }
}
