//! The one number formatter of handforce, for error messages, tables, captions and tick
//! labels alike: [`fmt_num`].

/// `v` for a reader: rounded to `digits` significant digits (`None`: not rounded, the
/// shortest form that reads back as `v`), written plainly when 1e-4 <= |v| < 1e15 and in
/// scientific notation otherwise (so that a subnormal prints as `1e-310`, not as 310 digits),
/// never with trailing zeros; NaN and the infinities as `NaN`, `inf`, `-inf`.
///
/// ```
/// use handforce_problems::number::fmt_num;
/// assert_eq!(fmt_num(0.25, None), "0.25");
/// assert_eq!(fmt_num(1e-310, None), "1e-310");
/// assert_eq!(fmt_num(3e300, None), "3e300");
/// assert_eq!(fmt_num(f64::NAN, None), "NaN");
/// assert_eq!(fmt_num(12.345, Some(3)), "12.3");
/// assert_eq!(fmt_num(0.30000000000000004, Some(6)), "0.3");
/// assert_eq!(fmt_num(2.5e-10, Some(3)), "2.5e-10");
/// assert_eq!(fmt_num(1234567.0, Some(3)), "1230000");
/// ```
pub fn fmt_num(v: f64, digits: Option<usize>) -> String {
    let v = match digits {
        // the round trip through `{:e}` rounds to nearest in decimal, as printing does
        Some(d) if v.is_finite() && v != 0.0 => format!("{v:.*e}", d.max(1) - 1).parse().unwrap_or(v),
        _ => v,
    };
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
