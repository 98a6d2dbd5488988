//! Axes: linear and logarithmic scales, ranges, tick positions and labels, equal aspect.

use plotters::coord::ranged1d::{BoldPoints, KeyPointHint, LightPoints, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;

use handforce_problems::number::fmt_num;

use crate::report::stats::LogClamp;

/// How an axis maps data values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// log10, values at or below the floor drawn at the floor.
    Log10 {
        /// Clamp floor (> 0).
        floor: f64,
    },
    /// log2 (performance ratios), values at or below the floor drawn at the floor.
    Log2 {
        /// Clamp floor (> 0).
        floor: f64,
    },
}

impl Scale {
    pub(crate) fn forward(self, v: f64, clamp: &mut LogClamp) -> Option<f64> {
        match self {
            Scale::Linear => {
                if v.is_finite() {
                    Some(v)
                } else {
                    clamp.dropped += 1;
                    None
                }
            }
            Scale::Log10 { .. } => clamp.apply(v).map(f64::log10),
            Scale::Log2 { .. } => clamp.apply(v).map(f64::log2),
        }
    }
    pub(crate) fn floor(self) -> f64 {
        match self {
            Scale::Linear => f64::MIN_POSITIVE,
            Scale::Log10 { floor } | Scale::Log2 { floor } => floor,
        }
    }
    pub(crate) fn is_log(self) -> bool {
        !matches!(self, Scale::Linear)
    }
    /// Tick label of a transformed value.
    pub(crate) fn label(self, t: f64) -> String {
        let near_int = (t - t.round()).abs() < 1e-9;
        match self {
            Scale::Linear => fmt_num(t, Some(6)),
            Scale::Log10 { .. } => {
                let k = t.round() as i32;
                if near_int && (-3..=4).contains(&k) {
                    fmt_num(10f64.powi(k), Some(6))
                } else if near_int {
                    format!("1e{k}")
                } else {
                    fmt_num(10f64.powf(t), Some(3))
                }
            }
            Scale::Log2 { .. } => {
                if near_int && t.round() >= 0.0 && t.round() <= 40.0 {
                    format!("{}", 2u64.pow(t.round() as u32))
                } else {
                    fmt_num(2f64.powf(t), Some(3))
                }
            }
        }
    }
}

/// One axis of a chart.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Description with units, e.g. `solve time [us]`.
    pub label: String,
    /// Mapping.
    pub scale: Scale,
    /// Force the range to include these data values (e.g. 0, or 1 for a fraction).
    pub include: Vec<f64>,
    /// Use exactly this data range (overrides `include` and the data).
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: impl Into<String>) -> Self {
        Self { label: label.into(), scale: Scale::Linear, include: Vec::new(), range: None }
    }
    /// A log10 axis clamped at `floor`.
    pub fn log10(label: impl Into<String>, floor: f64) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Log10 { floor: LogClamp::new(floor).floor },
            include: Vec::new(),
            range: None,
        }
    }
    /// A log2 axis clamped at `floor`.
    pub fn log2(label: impl Into<String>, floor: f64) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Log2 { floor: LogClamp::new(floor).floor },
            include: Vec::new(),
            range: None,
        }
    }
    /// Include `v` in the range.
    pub fn including(mut self, v: f64) -> Self {
        self.include.push(v);
        self
    }
    /// Fix the range.
    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
}

/// Range of transformed values, widened to something drawable: 5 % padding (4 % on log
/// axes, at least half a decade wide), a unit interval around a single linear value.
pub(crate) fn axis_range(values: impl Iterator<Item = f64>, axis: &Axis) -> (f64, f64) {
    if let Some((lo, hi)) = axis.range {
        let mut c = LogClamp::new(axis.scale.floor());
        let a = axis.scale.forward(lo, &mut c);
        let b = axis.scale.forward(hi, &mut c);
        if let (Some(a), Some(b)) = (a, b) {
            if b > a {
                return (a, b);
            }
        }
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut c = LogClamp::new(axis.scale.floor());
    let include: Vec<f64> = axis.include.iter().filter_map(|&v| axis.scale.forward(v, &mut c)).collect();
    for v in values.chain(include) {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let d = hi - lo;
    if axis.scale.is_log() {
        let pad = 0.04 * d + if d < 0.5 { (0.5 - d) / 2.0 } else { 0.0 };
        (lo - pad, hi + pad)
    } else if d <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let w = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - w, hi + w)
    } else {
        (lo - 0.05 * d, hi + 0.05 * d)
    }
}

/// A linear coordinate over transformed values with chosen major ticks (grid lines with
/// labels) and minor ticks (light grid lines): on linear axes plotters' own key points
/// ([`linear_ticks`]); on log axes decades with 2..9 subdivisions, 1-2-5 labels over a few
/// decades, every k-th decade over many, and ordinary ticks under one decade
/// ([`log_ticks`]: plotters' `LogCoord` labels only powers of the base, so a span under a
/// decade gets one label or none, and it works on untransformed values where these charts
/// clamp at a floor first); category positions on box plots.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticked {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

/// About `target` major intervals over [lo, hi] and 5 minor ones per major one, from
/// plotters' key points of a linear f64 range (steps 1, 2 and 5 times a power of ten; the
/// light points without the bold ones).
pub(crate) fn linear_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, Vec<f64>) {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return (Vec::new(), Vec::new());
    }
    let coord = RangedCoordf64::from(lo..hi);
    let bold = target + 1;
    let major = coord.key_points(BoldPoints(bold));
    let step = match major.as_slice() {
        [a, b, ..] => b - a,
        _ => hi - lo,
    };
    // plotters' sums can leave 1e-17 where 0 is meant
    let zero = |v: f64| if v.abs() < 1e-9 * step { 0.0 } else { v };
    let major: Vec<f64> = major.into_iter().map(zero).collect();
    let minor = coord
        .key_points(LightPoints::new(bold, 5 * bold))
        .into_iter()
        .map(zero)
        .filter(|m| major.iter().all(|x| (x - m).abs() > 1e-6 * step))
        .collect();
    (major, minor)
}

/// Ticks of a log axis over transformed values [a, b] with the given base.
pub(crate) fn log_ticks(a: f64, b: f64, base: f64) -> (Vec<f64>, Vec<f64>) {
    let d = b - a;
    let lg = |v: f64| v.ln() / base.ln();
    if d < 1.0 {
        // less than one power of the base: ordinary ticks of the untransformed values
        let (va, vb) = (base.powf(a), base.powf(b));
        let (major, minor) = linear_ticks(va, vb, 5);
        let t = |v: Vec<f64>| v.into_iter().filter(|x| *x > 0.0).map(lg).collect::<Vec<_>>();
        return (t(major), t(minor));
    }
    let powers: Vec<i64> = ((a - 1e-9).ceil() as i64..=(b + 1e-9).floor() as i64).collect();
    let within = |v: f64| v >= a - 1e-9 && v <= b + 1e-9;
    let sub = |ms: &[f64]| -> Vec<f64> {
        ((a.floor() as i64)..=(b.floor() as i64))
            .flat_map(|j| ms.iter().map(move |m| lg(*m) + j as f64))
            .filter(|v| within(*v))
            .collect()
    };
    if base == 10.0 && d < 3.0 {
        let major = sub(&[1.0, 2.0, 5.0]);
        let minor = sub(&[3.0, 4.0, 6.0, 7.0, 8.0, 9.0]);
        return (major, minor);
    }
    let k = ((d / 10.0).ceil() as i64).max(1);
    let major: Vec<f64> = powers.iter().filter(|j| j.rem_euclid(k) == 0).map(|&j| j as f64).collect();
    let minor: Vec<f64> = if k > 1 {
        powers.iter().filter(|j| j.rem_euclid(k) != 0).map(|&j| j as f64).collect()
    } else if base == 10.0 {
        sub(&[2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    } else {
        Vec::new()
    };
    (major, minor)
}

impl Ticked {
    /// Ticks for `scale` over the transformed range.
    pub(crate) fn new(scale: Scale, (lo, hi): (f64, f64)) -> Self {
        let (major, minor) = match scale {
            Scale::Linear => linear_ticks(lo, hi, 8),
            Scale::Log10 { .. } => log_ticks(lo, hi, 10.0),
            Scale::Log2 { .. } => log_ticks(lo, hi, 2.0),
        };
        Self { lo, hi, major, minor }
    }
    /// Categories 0..n at integer positions, range -0.5..n-0.5.
    pub(crate) fn categories(n: usize) -> Self {
        Self { lo: -0.5, hi: n.max(1) as f64 - 0.5, major: (0..n).map(|k| k as f64).collect(), minor: Vec::new() }
    }
}

impl ValueFormatter<f64> for Ticked {
    /// The linear tick label (every chart sets its own formatter on top).
    fn format(value: &f64) -> String {
        fmt_num(*value, Some(6))
    }
}

impl Ranged for Ticked {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let p = limit.0 as f64 + t * (limit.1 - limit.0) as f64;
        if p.is_finite() {
            p.round().clamp(-1e6, 1e6) as i32
        } else {
            limit.0
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.max_num_points() == 0 {
            Vec::new()
        } else if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Widen the narrower range so that one data unit spans the same pixels on both axes.
/// Widen `xr` or `yr` about its centre so that one data unit spans as many pixels on both
/// axes of a plot area of `px` pixels (a plane plot).
pub(crate) fn equalise(xr: &mut (f64, f64), yr: &mut (f64, f64), px: (u32, u32)) {
    let (w, h) = (px.0.max(1) as f64, px.1.max(1) as f64);
    let (dx, dy) = (xr.1 - xr.0, yr.1 - yr.0);
    let sx = dx / w;
    let sy = dy / h;
    if sx > sy {
        let extra = sx * h - dy;
        *yr = (yr.0 - extra / 2.0, yr.1 + extra / 2.0);
    } else {
        let extra = sy * w - dx;
        *xr = (xr.0 - extra / 2.0, xr.1 + extra / 2.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_labels() {
        let s = Scale::Log10 { floor: 1e-16 };
        assert_eq!(s.label(2.0), "100");
        assert_eq!(s.label(-3.0), "0.001");
        assert_eq!(s.label(-16.0), "1e-16");
        assert_eq!(Scale::Log2 { floor: 1.0 }.label(3.0), "8");
        assert_eq!(fmt_num(0.30000000000000004, Some(6)), "0.3");
    }

    #[test]
    fn ranges_are_drawable() {
        assert_eq!(axis_range([5.0, 5.0].into_iter(), &Axis::linear("a")), (4.5, 5.5));
        assert_eq!(axis_range(std::iter::empty(), &Axis::linear("a")), (0.0, 1.0));
        let (a, b) = axis_range([-1.0, 2.0].into_iter(), &Axis::log10("a", 1e-3));
        assert!((a + 1.12).abs() < 1e-12 && (b - 2.12).abs() < 1e-12);
        // a single value on a log axis spans half a decade
        let (a, b) = axis_range([1.0].into_iter(), &Axis::log10("a", 1e-3));
        assert!((b - a - 0.5).abs() < 1e-12);
    }

    #[test]
    fn ticks() {
        let close = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
        // linear: 0..10 in steps of 2 (1-2-2.5-5 with about 8 intervals -> 2), minors at 0.5
        let t = Ticked::new(Scale::Linear, (-0.3, 10.2));
        assert!(close(&t.major, &[0.0, 2.0, 4.0, 6.0, 8.0, 10.0]), "{:?}", t.major);
        assert_eq!(t.minor.len(), 21 - 6);
        // log10 over 5 decades: majors at decades, minors at 2..9
        let t = Ticked::new(Scale::Log10 { floor: 1e-9 }, (-0.1, 4.1));
        assert!(close(&t.major, &[0.0, 1.0, 2.0, 3.0, 4.0]), "{:?}", t.major);
        assert!(t.minor.iter().any(|m| (m - 2f64.log10()).abs() < 1e-12));
        // log10 over 2 decades: 1, 2, 5 per decade
        let t = Ticked::new(Scale::Log10 { floor: 1e-9 }, (0.0, 2.0));
        let want: Vec<f64> = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0].iter().map(|v: &f64| v.log10()).collect();
        assert!(close(&t.major, &want), "{:?}", t.major);
        // log10 over 30 decades: every third decade
        let t = Ticked::new(Scale::Log10 { floor: 1e-30 }, (-20.0, 10.0));
        assert!(t.major.iter().all(|m| (m.rem_euclid(3.0)).abs() < 1e-9) && t.major.len() == 10, "{:?}", t.major);
        // less than a decade: ticks of the values themselves
        let t = Ticked::new(Scale::Log10 { floor: 1e-9 }, (6f64.log10(), 13f64.log10()));
        for v in &t.major {
            let x = 10f64.powf(*v);
            assert!((x - x.round()).abs() < 1e-9, "{x}");
        }
        // log2 performance ratios
        let t = Ticked::new(Scale::Log2 { floor: 1.0 }, (0.0, 3.1));
        assert!(close(&t.major, &[0.0, 1.0, 2.0, 3.0]), "{:?}", t.major);
        assert!(Ticked::new(Scale::Linear, (f64::NAN, 1.0)).major.is_empty());
    }

    #[test]
    fn equal_aspect() {
        let (mut x, mut y) = ((0.0, 1.0), (0.0, 1.0));
        equalise(&mut x, &mut y, (200, 100));
        assert!(((x.1 - x.0) / 200.0 - (y.1 - y.0) / 100.0).abs() < 1e-12);
    }
}
