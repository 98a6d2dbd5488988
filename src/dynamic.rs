//! The paper's dynamic optimisation measured (issue 21): the closed loop with y integrated
//! by eq. (32) (`record --forces flow`) at several zeta, and on an iteration budget
//! (`record --iterations K`), against the converged run: the `flow-sweep` verb and the
//! report's dynamic-optimisation figures ([`dynamic_data`]).

use std::path::PathBuf;

use handforce_problems::hand::Hand;
use handforce_problems::sim::{Recording, RunSummary, SimulationOptions};
use handforce_problems::ForceSolver;
use handforce_solvers::registry::Registry;
use serde::Serialize;

use crate::record::{loop_solvers, simulate_with_progress, Forces, RecordOptions};
use crate::report::{DynamicData, DynamicRun};
use crate::Error;

/// How one run of a sweep chooses y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Variant {
    /// newton-ls to convergence at every tick (the default run), with V* beside it.
    Converged,
    /// The flow of eq. (32) with this zeta (1/s).
    Flow(f64),
    /// newton-ls stopped after this many iterations per tick.
    Budget(usize),
}

impl Variant {
    /// Legend entry.
    pub fn label(&self) -> String {
        match self {
            Variant::Converged => "converged newton-ls".to_string(),
            Variant::Flow(z) => format!("flow, zeta = {z} 1/s"),
            Variant::Budget(1) => "newton-ls, 1 iteration per tick".to_string(),
            Variant::Budget(k) => format!("newton-ls, {k} iterations per tick"),
        }
    }
}

/// Run the hand's closed loop for `duration` s (the hand file's when `None`) with `variant`
/// and a converged newton-ls as referee, without the reference check.
pub fn run_variant(
    hand: &Hand,
    duration: Option<f64>,
    variant: Variant,
    registry: &Registry,
) -> Result<Recording, Error> {
    let (forces, zeta, iterations) = match variant {
        Variant::Converged => (Forces::Solve, None, None),
        Variant::Flow(z) => (Forces::Flow, Some(z), None),
        Variant::Budget(k) => (Forces::Solve, None, Some(k)),
    };
    let opts = RecordOptions {
        hand: None,
        duration,
        rate_hz: None,
        solver: crate::record::REFEREE.to_string(),
        out: PathBuf::new(),
        summary_json: None,
        forces,
        zeta,
        iterations,
    };
    let (law, mut solver, referee) = loop_solvers(&opts, registry)?;
    // the converged run measures its own gap too (zero up to rounding): same keys everywhere
    let mut referee = match referee {
        Some(r) => Some(r),
        None if variant == Variant::Converged => Some(registry.create(crate::record::REFEREE)?),
        None => None,
    };
    let mut options = SimulationOptions::from_hand(hand);
    if let Some(d) = duration {
        options.duration = d;
    }
    options.check_reference = false;
    options.y_law = law;
    simulate_with_progress(
        hand,
        &options,
        solver.as_mut(),
        referee.as_deref_mut().map(|r| r as &mut dyn ForceSolver),
        &mut crate::progress::Silent,
    )
}

/// One row of `handforce flow-sweep`: the variant and the run's summary, or why it failed
/// (a diverged flow).
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// Legend entry of the variant.
    pub variant: String,
    /// zeta (1/s), for the flow.
    pub zeta_per_s: Option<f64>,
    /// `h zeta`, the step of the discrete flow in units of the Newton step.
    pub step_times_zeta: Option<f64>,
    /// The run's summary (with the gap keys); `None` when it failed.
    pub summary: Option<RunSummary>,
    /// The error that ended a failed run.
    pub error: Option<String>,
}

/// Run every variant on `hand` and return one row each; a run that fails (the flow
/// diverged, the plant left its model) is a row with `error`, not an error.
pub fn sweep(hand: &Hand, duration: Option<f64>, variants: &[Variant], registry: &Registry) -> Vec<SweepRow> {
    let options = SimulationOptions::from_hand(hand);
    let h = 1.0 / (options.rate_hz * options.substeps as f64);
    variants
        .iter()
        .map(|&v| {
            let zeta = match v {
                Variant::Flow(z) => Some(z),
                _ => None,
            };
            let (summary, error) = match run_variant(hand, duration, v, registry) {
                Ok(rec) => (Some(rec.summary(hand)), None),
                Err(e) => (None, Some(e.to_string())),
            };
            SweepRow { variant: v.label(), zeta_per_s: zeta, step_times_zeta: zeta.map(|z| z * h), summary, error }
        })
        .collect()
}

/// One line of the `flow-sweep` table: the variant, then the gap, tracking, margin and
/// limits of its run, or its error.
pub fn row_text(row: &SweepRow) -> String {
    let hz = row.step_times_zeta.map(|a| format!(" (h zeta = {a:.3})")).unwrap_or_default();
    match (&row.summary, &row.error) {
        (Some(s), _) => {
            let m = s.measured.as_ref();
            let g = |f: fn(&handforce_problems::sim::recording::GapSummary) -> f64| m.map_or(f64::NAN, f);
            format!(
                "{}{hz}: gap settled {:.3e}, max {:.3e}; tracking RMS {:.3} mm, max {:.3} mm; smallest margin {:.3} N, \
                 tension {:.3}..{:.3} N; {} of {} ticks within every limit; lost contacts {}; flexor ratio {:.2}; {:.2} iterations per tick",
                row.variant,
                g(|m| m.gap_settled),
                g(|m| m.gap_max),
                1e3 * s.tracking_rms_m,
                1e3 * s.tracking_max_m,
                g(|m| m.min_margin_n),
                s.min_tension_n,
                s.max_tension_n,
                m.map_or(0, |m| m.within_limits_ticks),
                s.ticks,
                s.lost_contacts,
                s.flexor_ratios.values().last().copied().unwrap_or(f64::NAN),
                s.mean_iterations,
            )
        }
        (None, e) => format!("{}{hz}: failed: {}", row.variant, e.as_deref().unwrap_or("?")),
    }
}

/// The report's dynamic-optimisation data: the converged run, the flow at each of `zetas`
/// and newton-ls at `budget` iterations per tick, on `hand` for `duration` s, with the
/// tensions of finger 3's flexors t1 and t3 (or of the last finger's first two tendons).
/// A variant that fails is left out (its error is returned beside the data).
pub fn dynamic_data(
    hand: &Hand,
    duration: Option<f64>,
    zetas: &[f64],
    budget: usize,
    registry: &Registry,
) -> Result<(DynamicData, Vec<String>), Error> {
    let finger = hand.finger("finger3").or(hand.fingers.last());
    let tendons: Vec<(String, usize)> = finger
        .map(|f| {
            ["t1", "t3"]
                .iter()
                .filter_map(|t| {
                    let name = format!("{}/{t}", f.name);
                    hand.tendon_index(&name).map(|i| (name, i))
                })
                .collect()
        })
        .unwrap_or_default();
    let mut variants = vec![Variant::Converged];
    variants.extend(zetas.iter().map(|&z| Variant::Flow(z)));
    variants.push(Variant::Budget(budget));
    let mut data = DynamicData { tendons: tendons.iter().map(|(n, _)| n.clone()).collect(), ..Default::default() };
    let mut failed = Vec::new();
    for v in variants {
        let rec = match run_variant(hand, duration, v, registry) {
            Ok(rec) => rec,
            Err(e) if v != Variant::Converged => {
                failed.push(format!("{}: {e}", v.label()));
                continue;
            }
            Err(e) => return Err(e),
        };
        let s = rec.summary(hand);
        if data.time_s.is_empty() {
            data.time_s = rec.ticks.iter().map(|t| t.time).collect();
        }
        let m = s.measured.as_ref();
        data.runs.push(DynamicRun {
            label: v.label(),
            gap: if v == Variant::Converged { Vec::new() } else { rec.ticks.iter().filter_map(|t| t.gap()).collect() },
            tensions_n: tendons.iter().map(|&(_, i)| rec.ticks.iter().map(|t| t.tensions[i]).collect()).collect(),
            tracking_rms_m: s.tracking_rms_m,
            min_margin_n: m.map_or(f64::NAN, |m| m.min_margin_n),
            within_limits_ticks: m.map_or(0, |m| m.within_limits_ticks),
        });
    }
    Ok((data, failed))
}
