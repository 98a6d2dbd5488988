//! Reading a recording folder back ([`load_recording`]): the hand, the ticks and the
//! layout that `handforce record` wrote, as the [`Recording`] the report draws.

use std::path::{Path, PathBuf};

use handforce_problems::hand::{Hand, HandState};
use handforce_problems::sim::{ContactEvents, Recording, ReferenceTick, TickRecord, YLaw, Zeta};
use serde_json::Value;

use crate::Error;

/// One line of `states.jsonl`, as [`load_recording`] reads it back.
#[derive(serde::Deserialize)]
struct StateLine {
    tick: usize,
    time_s: f64,
    poses: Vec<[f64; 7]>,
    twists: Vec<[f64; 6]>,
    contacts: Vec<[f64; 5]>,
    reference_object_m: [f64; 3],
    wrench: Vec<Option<f64>>,
    tensions_n: Vec<Option<f64>>,
    motor_forces_n: Vec<Option<f64>>,
    planned_contact_forces: Vec<Option<f64>>,
    contact_forces: Vec<Option<f64>>,
    status: handforce_problems::Status,
    iterations: usize,
    objective: Option<f64>,
    max_violation: Option<f64>,
    min_margin: Option<f64>,
    connection_margins_n: Vec<Option<f64>>,
    #[serde(default)]
    reference_status: Option<handforce_problems::Status>,
    #[serde(default)]
    reference_min_margin_n: Option<f64>,
    #[serde(default)]
    reference_tightest_limit: Option<String>,
    #[serde(default)]
    y: Vec<Option<f64>>,
    #[serde(default)]
    objective_optimal: Option<f64>,
    #[serde(default)]
    tendon_margin_n: Option<f64>,
}

/// A JSON number that may have been written as `null` (not finite): NaN.
fn num(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

fn dvec(v: &[Option<f64>]) -> nalgebra::DVector<f64> {
    nalgebra::DVector::from_iterator(v.len(), v.iter().map(|x| num(*x)))
}

/// Read a recording folder written by `handforce record` (module documentation): its hand
/// (`hand.toml`), its ticks (`states.jsonl`), its layout and its contact events, as the
/// [`Recording`] the report draws. The problems themselves are not loaded (they are the
/// folder's `problems.jsonl`, read as a target). A missing or malformed file is an error
/// naming it (and the line, for `states.jsonl`).
pub fn load_recording(dir: &Path) -> Result<(Hand, Recording), Error> {
    let read = |name: &str| -> Result<(PathBuf, String), Error> {
        let path = dir.join(name);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        Ok((path, text))
    };
    let malformed = |path: &Path, line: Option<usize>, message: String| {
        Error::from(handforce_problems::ProblemError::Malformed { path: String::new(), message }.in_file(path, line))
    };
    let (hand_path, hand_text) = read("hand.toml")?;
    let hand = Hand::from_toml_str(&hand_text).map_err(|e| Error::from(e.in_file(&hand_path, None)))?;
    let (layout_path, layout_text) = read("layout.json")?;
    let layout: Value = serde_json::from_str(&layout_text).map_err(|e| malformed(&layout_path, None, e.to_string()))?;
    let field = |key: &str| {
        layout.get(key).cloned().ok_or_else(|| malformed(&layout_path, None, format!("missing key `{key}`")))
    };
    let dt = field("dt_s")?.as_f64().ok_or_else(|| malformed(&layout_path, None, "`dt_s` is not a number".into()))?;
    let step = field("integration_step_s")?.as_f64().unwrap_or(f64::NAN);
    let solver = field("solver")?.as_str().unwrap_or_default().to_string();
    let referee = layout.get("referee").and_then(Value::as_str).map(str::to_string);
    let y_law = match layout.get("zeta_per_s").and_then(Value::as_f64) {
        Some(z) => YLaw::Flow(Zeta::new(z).map_err(|e| malformed(&layout_path, None, e.to_string()))?),
        None => YLaw::Solve,
    };
    let (states_path, states_text) = read("states.jsonl")?;
    let (n, m) = (hand.num_bodies(), hand.connections.len());
    let mut ticks = Vec::new();
    let mut reference = Vec::new();
    for (k, line) in states_text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let bad = |message: String| malformed(&states_path, Some(k + 1), message);
        let l: StateLine = serde_json::from_str(line).map_err(|e| bad(e.to_string()))?;
        if l.poses.len() != n || l.twists.len() != n || l.contacts.len() != m {
            return Err(bad(format!("{n} bodies and {m} connections expected (hand.toml)")));
        }
        let state = HandState {
            poses: l
                .poses
                .iter()
                .map(|p| {
                    let q = nalgebra::Quaternion::new(p[3], p[4], p[5], p[6]);
                    handforce_problems::mechanics::geometry::Pose::from_parts(
                        nalgebra::Translation3::new(p[0], p[1], p[2]),
                        nalgebra::UnitQuaternion::from_quaternion(q),
                    )
                })
                .collect(),
            twists: l.twists.iter().map(|w| handforce_problems::mechanics::geometry::Vec6::from_row_slice(w)).collect(),
            contacts: l
                .contacts
                .iter()
                .map(|c| {
                    handforce_problems::mechanics::rolling::ContactCoordinates::new(
                        nalgebra::Vector2::new(c[0], c[1]),
                        nalgebra::Vector2::new(c[2], c[3]),
                        c[4],
                    )
                })
                .collect(),
        };
        if let (Some(status), Some(margin)) = (l.reference_status, l.reference_min_margin_n) {
            let tightest = l
                .reference_tightest_limit
                .iter()
                .map(|limit| handforce_problems::problem::TightLimit { limit: limit.clone(), margin_n: margin })
                .collect();
            reference.push(ReferenceTick { time: l.time_s, status, min_margin: margin, tightest });
        }
        let r = l.reference_object_m;
        ticks.push(TickRecord {
            tick: l.tick,
            time: l.time_s,
            state,
            reference_object: nalgebra::Vector3::new(r[0], r[1], r[2]),
            wrench: dvec(&l.wrench),
            tensions: dvec(&l.tensions_n),
            motor_forces: dvec(&l.motor_forces_n),
            planned_contact_forces: dvec(&l.planned_contact_forces),
            contact_forces: dvec(&l.contact_forces),
            status: l.status,
            iterations: l.iterations,
            objective: num(l.objective),
            max_violation: num(l.max_violation),
            min_margin: num(l.min_margin),
            connection_margins: l.connection_margins_n.iter().map(|x| num(*x)).collect(),
            tendon_margin: num(l.tendon_margin_n),
            y: dvec(&l.y),
            optimal_objective: l.objective_optimal,
        });
    }
    if reference.len() != ticks.len() {
        reference.clear();
    }
    let events: Vec<ContactEvents> = match read("summary.json") {
        Ok((path, text)) => {
            let v: Value = serde_json::from_str(&text).map_err(|e| malformed(&path, None, e.to_string()))?;
            serde_json::from_value(v.get("contact_events").cloned().unwrap_or(Value::Array(vec![])))
                .map_err(|e| malformed(&path, None, format!("contact_events: {e}")))?
        }
        Err(_) => Vec::new(),
    };
    let ellipse = handforce_problems::sim::task::Ellipse::new(&hand.task, &hand.nominal.poses[hand.object - 1]);
    let rec = Recording {
        hand: hand.name.clone(),
        dt,
        step,
        ellipse,
        ticks,
        problems: Vec::new(),
        events,
        solver,
        referee,
        y_law,
        reference,
        wall_seconds: 0.0,
    };
    Ok((hand, rec))
}
