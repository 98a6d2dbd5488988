//! The report's motion data from a recording ([`trajectory_data`]): the barycenter in the
//! ellipse plane, the tensions and contact margins of every finger, and snapshots of the
//! hand (the paper's Figs. 3-6).

use handforce_problems::hand::{Finger, Hand};
use handforce_problems::mechanics::surface::Surface;
use handforce_problems::sim::{Recording, TickRecord};

use super::{NamedSeries, Plane, Segment, SegmentKind, Snapshot, Sphere, SphereKind, TrajectoryData};

/// The report's trajectory figures from a recording: the barycenter in the ellipse plane,
/// the tensions and the contact margins of every finger, the flexor ratio of `finger3` (or
/// the last finger), and `frames` snapshots of the hand evenly spread over the motion (the
/// paper's Fig. 3 shows four).
pub fn trajectory_data(hand: &Hand, rec: &Recording, frames: usize) -> TrajectoryData {
    let o = hand.object - 1;
    let arr = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
    let finger = hand.finger("finger3").or(hand.fingers.last());
    let tendons: Vec<&str> = hand.tendons.iter().map(|t| t.name.as_str()).collect();
    let tensions = by_finger(hand, &tendons, |f| &f.tendons, |ti| rec.ticks.iter().map(|t| t.tensions[ti]).collect());
    let connections: Vec<&str> = hand.connections.iter().map(|c| c.name.as_str()).collect();
    let contact_margins_n = by_finger(
        hand,
        &connections,
        |f| &f.connections,
        |c| rec.ticks.iter().map(|t| t.connection_margins[c]).collect(),
    );
    // what any controller could do at best: the distribution along the reference motion
    let (reference_margin_n, reference_limit) = if rec.reference.len() == rec.ticks.len() {
        rec.reference
            .iter()
            .map(|r| (r.min_margin, r.tightest.first().map(|l| l.limit.clone()).unwrap_or_default()))
            .unzip()
    } else {
        (Vec::new(), Vec::new())
    };
    let e = &rec.ellipse;
    let n = rec.ticks.len();
    let snapshots = if n == 0 || frames == 0 {
        Vec::new()
    } else {
        (0..frames)
            .map(|f| if frames == 1 { 0 } else { f * (n - 1) / (frames - 1) })
            .map(|k| snapshot(hand, &rec.ticks[k]))
            .collect()
    };
    TrajectoryData {
        time_s: rec.ticks.iter().map(|t| t.time).collect(),
        reference_m: rec.ticks.iter().map(|t| arr(&t.reference_object)).collect(),
        actual_m: rec.ticks.iter().map(|t| arr(&t.state.poses[o].translation.vector)).collect(),
        plane: Some(Plane {
            origin_m: arr(&e.start),
            u: arr(&e.axis_a),
            v: arr(&e.axis_b),
            u_label: axis_label(&e.axis_a),
            v_label: axis_label(&e.axis_b),
        }),
        tensions,
        tension_min_n: hand.tendons.iter().map(|t| t.bounds.t_min).reduce(f64::min),
        contact_margins_n,
        reference_margin_n,
        reference_limit,
        flexor_ratio: finger.and_then(|f| rec.flexor_ratio(hand, &f.name)),
        flexor_finger: finger.map(|f| f.name.clone()).unwrap_or_default(),
        snapshots,
        ..Default::default()
    }
}

/// One series per entry of `names` (the hand's tendons or connections), in their order, grouped
/// by the finger whose `members` hold it: `group` the finger's name and `name` the hand
/// file's name within it (the full name less `finger/`); an entry of no finger keeps its
/// full name and no group.
fn by_finger(
    hand: &Hand,
    names: &[&str],
    members: fn(&Finger) -> &[usize],
    values: impl Fn(usize) -> Vec<f64>,
) -> Vec<NamedSeries> {
    names
        .iter()
        .enumerate()
        .map(|(k, full)| {
            let finger = hand.fingers.iter().find(|f| members(f).contains(&k));
            let (group, name) = match finger {
                Some(f) => {
                    let short = full.strip_prefix(&format!("{}/", f.name)).unwrap_or(full);
                    (f.name.clone(), short.to_string())
                }
                None => (String::new(), full.to_string()),
            };
            NamedSeries { group, name, values: values(k) }
        })
        .collect()
}

fn axis_label(a: &nalgebra::Vector3<f64>) -> String {
    let names = ["x", "y", "z"];
    match (0..3).find(|&i| (a[i].abs() - 1.0).abs() < 1e-9) {
        Some(i) => names[i].to_string(),
        None => format!("({:.2}, {:.2}, {:.2})", a.x, a.y, a.z),
    }
}

/// The hand at one tick: each finger as the polyline through its connections' contact
/// points (palm -> MCP -> PIP -> DIP -> pad), the tendon paths, the object and the pads.
fn snapshot(hand: &Hand, t: &TickRecord) -> Snapshot {
    let poses = t.state.poses_with_ground();
    let point = |c: usize| -> Option<[f64; 3]> {
        let conn = &hand.connections[c];
        let g = conn.surface_other.geometry(&t.state.contacts[c].alpha_k).ok()?.pose();
        let p = (poses[conn.other] * g).translation.vector;
        Some([p.x, p.y, p.z])
    };
    let mut segments = Vec::new();
    let mut spheres = Vec::new();
    for f in &hand.fingers {
        let pts: Vec<[f64; 3]> = f.connections.iter().filter_map(|&c| point(c)).collect();
        for w in pts.windows(2) {
            segments.push(Segment { a_m: w[0], b_m: w[1], kind: SegmentKind::Link });
        }
        for &ti in &f.tendons {
            let route: Vec<[f64; 3]> = hand.tendons[ti]
                .route
                .iter()
                .map(|rp| {
                    let p = poses[rp.body] * nalgebra::Point3::from(rp.point);
                    [p.x, p.y, p.z]
                })
                .collect();
            for w in route.windows(2) {
                segments.push(Segment { a_m: w[0], b_m: w[1], kind: SegmentKind::Tendon });
            }
        }
        if let Some(&pad) = f.connections.last() {
            let conn = &hand.connections[pad];
            let centre = (poses[conn.body] * conn.surface_body.pose).translation.vector;
            let radius = match &conn.surface_body.surface {
                handforce_problems::mechanics::surface::AnySurface::Sphere(s) => s.radius,
                _ => 0.0,
            };
            spheres.push(Sphere {
                center_m: [centre.x, centre.y, centre.z],
                radius_m: radius,
                kind: SphereKind::Fingerpad,
            });
        }
    }
    let c = poses[hand.object].translation.vector;
    spheres.push(Sphere { center_m: [c.x, c.y, c.z], radius_m: hand.object_radius, kind: SphereKind::Object });
    Snapshot { time_s: t.time, segments, spheres }
}
