//! Small statistics behind the plots: five-number summaries, empirical CDFs, and the clamp
//! that puts zero or negative values on a logarithmic axis.

use handforce_problems::number::fmt_num;

use crate::bench::{median, percentile};

/// Five-number summary of a sample (box plot: box from `q1` to `q3`, line at `median`,
/// whiskers to `min` and `max`). Quartiles are nearest-rank percentiles
/// ([`crate::bench::percentile`]), the median is [`crate::bench::median`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxStats {
    /// Smallest value.
    pub min: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest value.
    pub max: f64,
    /// Sample size.
    pub n: usize,
}

impl BoxStats {
    /// Summary of the finite values of `v`; `None` when there is none.
    pub fn of(v: &[f64]) -> Option<Self> {
        let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        if f.is_empty() {
            return None;
        }
        Some(Self {
            min: f.iter().copied().fold(f64::INFINITY, f64::min),
            q1: percentile(&f, 25.0),
            median: median(&f),
            q3: percentile(&f, 75.0),
            max: f.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            n: f.len(),
        })
    }
}

/// Empirical CDF of the finite values of `v` as step corners (x, F(x)): F jumps by 1/n at
/// every sorted value, starting from (x_min, 0). Empty when no value is finite.
pub fn ecdf(v: &[f64]) -> Vec<(f64, f64)> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len() as f64;
    let mut pts = Vec::with_capacity(2 * s.len());
    for (i, &x) in s.iter().enumerate() {
        pts.push((x, i as f64 / n));
        pts.push((x, (i + 1) as f64 / n));
    }
    pts
}

/// Values headed for a logarithmic axis: everything at or below `floor` (zero, negative,
/// tiny) is drawn at `floor`; NaN and infinities cannot be drawn and are dropped. Counts
/// both, so that captions can say what happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogClamp {
    /// The floor (> 0).
    pub floor: f64,
    /// Values raised to the floor so far.
    pub clamped: usize,
    /// Non-finite values dropped so far.
    pub dropped: usize,
}

impl LogClamp {
    /// A clamp at `floor`; a floor that is not finite and positive becomes
    /// `f64::MIN_POSITIVE`.
    pub fn new(floor: f64) -> Self {
        let floor = if floor.is_finite() && floor > 0.0 { floor } else { f64::MIN_POSITIVE };
        Self { floor, clamped: 0, dropped: 0 }
    }

    /// `v` made drawable on a log axis, or `None` (counted as dropped) when it is NaN or
    /// infinite.
    pub fn apply(&mut self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            self.dropped += 1;
            None
        } else if v <= self.floor {
            if v < self.floor {
                self.clamped += 1;
            }
            Some(self.floor)
        } else {
            Some(v)
        }
    }

    /// A caption sentence about clamped and dropped values (empty when there were none).
    pub fn note(&self, what: &str) -> String {
        let mut s = String::new();
        if self.clamped > 0 {
            s.push_str(&format!(
                " {} {what} below {} (zero or negative included) are drawn at {} on the log axis.",
                self.clamped,
                fmt_num(self.floor, Some(3)),
                fmt_num(self.floor, Some(3))
            ));
        }
        if self.dropped > 0 {
            s.push_str(&format!(" {} non-finite {what} are not drawn.", self.dropped));
        }
        s
    }
}

/// The item with the smallest finite value (the first of equal ones), `None` if none is
/// finite.
pub fn first_min<T>(items: impl IntoIterator<Item = (f64, T)>) -> Option<(f64, T)> {
    items.into_iter().filter(|p| p.0.is_finite()).fold(None, |best, p| match best {
        Some(b) if b.0 <= p.0 => Some(b),
        _ => Some(p),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_numbers() {
        let b = BoxStats::of(&[4.0, 1.0, f64::NAN, 3.0, 2.0]).unwrap();
        assert_eq!((b.min, b.q1, b.median, b.q3, b.max, b.n), (1.0, 1.0, 2.5, 3.0, 4.0, 4));
        assert!(BoxStats::of(&[f64::NAN]).is_none());
    }

    #[test]
    fn ecdf_steps() {
        let e = ecdf(&[2.0, 1.0]);
        assert_eq!(e, vec![(1.0, 0.0), (1.0, 0.5), (2.0, 0.5), (2.0, 1.0)]);
    }

    #[test]
    fn clamp_counts() {
        let mut c = LogClamp::new(1e-16);
        assert_eq!(c.apply(0.0), Some(1e-16));
        assert_eq!(c.apply(-3.0), Some(1e-16));
        assert_eq!(c.apply(1e-16), Some(1e-16));
        assert_eq!(c.apply(f64::NAN), None);
        assert_eq!(c.apply(2.0), Some(2.0));
        assert_eq!((c.clamped, c.dropped), (2, 1));
        assert!(c.note("gaps").contains("2 gaps"));
    }
}
