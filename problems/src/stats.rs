//! The one median and percentile of handforce, used by the run summary and by the bench
//! harness and report of the root crate.

/// Median: the middle value of a sorted copy, or the mean of the two middle values when the
/// count is even; NaN when empty. NaN entries sort last (`f64::total_cmp`).
///
/// ```
/// use handforce_problems::stats::median;
/// assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
/// assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
/// assert!(median(&[]).is_nan());
/// ```
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let s = sorted(v);
    let m = s.len() / 2;
    if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    }
}

/// The p-th percentile by the nearest-rank rule (the smallest value with at least p % of
/// the values at or below it) on a sorted copy; NaN when empty.
///
/// ```
/// use handforce_problems::stats::percentile;
/// let v: Vec<f64> = (1..=100).map(f64::from).collect();
/// assert_eq!(percentile(&v, 95.0), 95.0);
/// assert_eq!(percentile(&v, 0.0), 1.0);
/// ```
pub fn percentile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let s = sorted(v);
    let rank = ((p / 100.0) * s.len() as f64).ceil().max(1.0) as usize;
    s[rank.min(s.len()) - 1]
}

fn sorted(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    s
}
