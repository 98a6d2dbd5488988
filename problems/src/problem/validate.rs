//! Validation of [`ProblemData`]: every field checked, errors that name it.

use super::{ContactLimits, InternalForceProblem, ProblemData, TendonLimits};
use crate::bounds;
use crate::error::ProblemError;
pub use crate::mechanics::distribution::numerical_rank;
use crate::number::fmt_num;

/// Relative singular-value tolerance below which a basis or grasp matrix is rank deficient:
/// a singular value `s_i` counts when `s_i > RANK_TOLERANCE * s_max`.
pub const RANK_TOLERANCE: f64 = 1e-9;

fn check_finite(field: &str, v: f64) -> Result<(), ProblemError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ProblemError::NonFinite { field: field.to_string(), value: v })
    }
}

fn check_index(field: String, index: usize, len: usize) -> Result<(), ProblemError> {
    if index < len {
        Ok(())
    } else {
        Err(ProblemError::IndexOutOfRange { field, index, len })
    }
}

impl InternalForceProblem {
    /// Validate `data` and build the evaluator.
    ///
    /// Errors name the offending field: non-finite numbers, indices outside fbar, a basis
    /// whose row count differs from `particular`, `kappa <= 0`, `mu <= 0`, `f_min > f_max`,
    /// non-positive weights, and an internal basis E without full column rank. Sizes are
    /// bounded first ([`crate::bounds`]): N, e and N e, and at most three distinct force and
    /// three distinct moment indices per contact (a contact transmits one wrench), so that
    /// the evaluator's memory stays proportional to the data.
    pub fn new(data: ProblemData) -> Result<Self, ProblemError> {
        let n = data.particular.len();
        let e = data.internal_basis.ncols();
        if n > bounds::MAX_COMPONENTS {
            return Err(ProblemError::invalid(
                "particular",
                format!("{n} components, at most {}", bounds::MAX_COMPONENTS),
            ));
        }
        if e > bounds::MAX_FREE || n.saturating_mul(e) > bounds::MAX_BASIS_ENTRIES {
            return Err(ProblemError::invalid(
                "internal_basis",
                format!("{n} x {e}: at most {} columns and {} entries", bounds::MAX_FREE, bounds::MAX_BASIS_ENTRIES),
            ));
        }
        for (i, v) in data.particular.iter().enumerate() {
            check_finite(&format!("particular[{i}]"), *v)?;
        }
        if data.internal_basis.nrows() != n {
            return Err(ProblemError::Dimension {
                field: "internal_basis".into(),
                expected: format!("{n} rows (the length of `particular`)"),
                found: format!("{} rows", data.internal_basis.nrows()),
            });
        }
        for i in 0..n {
            for j in 0..data.internal_basis.ncols() {
                check_finite(&format!("internal_basis[{i}][{j}]"), data.internal_basis[(i, j)])?;
            }
        }
        check_finite("kappa", data.kappa)?;
        if data.kappa <= 0.0 {
            return Err(ProblemError::invalid("kappa", format!("must be > 0, found {}", fmt_num(data.kappa, None))));
        }
        check_finite("norm_smoothing", data.norm_smoothing)?;
        if data.norm_smoothing < 0.0 {
            return Err(ProblemError::invalid(
                "norm_smoothing",
                format!("must be >= 0, found {}", fmt_num(data.norm_smoothing, None)),
            ));
        }
        for (c, ct) in data.contacts.iter().enumerate() {
            validate_contact(c, ct, n)?;
        }
        for (h, t) in data.tendons.iter().enumerate() {
            validate_tendon(h, t, n)?;
        }
        let e = data.internal_basis.ncols();
        if e > 0 {
            let rank = numerical_rank(&data.internal_basis)?;
            if rank < e {
                return Err(ProblemError::RankDeficient {
                    field: "internal_basis".into(),
                    rank,
                    expected: e,
                    tolerance: RANK_TOLERANCE,
                });
            }
        }
        Ok(Self::build(data))
    }
}

fn validate_contact(c: usize, ct: &ContactLimits, n: usize) -> Result<(), ProblemError> {
    let f = |name: &str| format!("contacts[{c}].{name}");
    if ct.force.is_empty() {
        return Err(ProblemError::invalid(f("force"), "must list at least one index"));
    }
    let most = bounds::MAX_CONTACT_COMPONENTS;
    for (what, list) in [("force", &ct.force), ("moment", &ct.moment)] {
        if list.len() > most {
            return Err(ProblemError::invalid(f(what), format!("{} indices, at most {most} (one wrench)", list.len())));
        }
    }
    let all: Vec<usize> = ct.force.iter().chain(&ct.moment).copied().collect();
    if let Some(k) = (1..all.len()).find(|&k| all[..k].contains(&all[k])) {
        let what = if k < ct.force.len() { "force" } else { "moment" };
        return Err(ProblemError::invalid(f(what), format!("index {} is listed twice in the contact", all[k])));
    }
    for (i, &ix) in ct.force.iter().enumerate() {
        check_index(format!("contacts[{c}].force[{i}]"), ix, n)?;
    }
    for (i, &ix) in ct.moment.iter().enumerate() {
        check_index(format!("contacts[{c}].moment[{i}]"), ix, n)?;
    }
    check_index(f("normal"), ct.normal, n)?;
    if !ct.force.contains(&ct.normal) {
        return Err(ProblemError::invalid(f("normal"), "must be one of the `force` indices"));
    }
    check_finite(&f("mu"), ct.mu)?;
    if ct.mu <= 0.0 {
        return Err(ProblemError::invalid(f("mu"), format!("must be > 0, found {}", fmt_num(ct.mu, None))));
    }
    match ct.torsion_mu {
        Some(mt) => {
            check_finite(&f("torsion_mu"), mt)?;
            if mt <= 0.0 {
                return Err(ProblemError::invalid(
                    f("torsion_mu"),
                    format!("must be > 0, found {}", fmt_num(mt, None)),
                ));
            }
        }
        None if !ct.moment.is_empty() => {
            return Err(ProblemError::invalid(f("torsion_mu"), "required when `moment` is not empty"));
        }
        None => {}
    }
    check_finite(&f("f_min"), ct.f_min)?;
    check_finite(&f("f_max"), ct.f_max)?;
    if ct.f_min > ct.f_max {
        return Err(ProblemError::invalid(
            f("f_min"),
            format!("f_min = {} exceeds f_max = {}", fmt_num(ct.f_min, None), fmt_num(ct.f_max, None)),
        ));
    }
    for (i, w) in ct.weights.iter().enumerate() {
        check_finite(&format!("contacts[{c}].weights[{i}]"), *w)?;
        if *w <= 0.0 {
            return Err(ProblemError::invalid(
                format!("contacts[{c}].weights[{i}]"),
                format!("must be > 0, found {}", fmt_num(*w, None)),
            ));
        }
    }
    Ok(())
}

fn validate_tendon(h: usize, t: &TendonLimits, n: usize) -> Result<(), ProblemError> {
    let f = |name: &str| format!("tendons[{h}].{name}");
    check_index(f("index"), t.index, n)?;
    check_finite(&f("t_min"), t.t_min)?;
    check_finite(&f("t_max"), t.t_max)?;
    if t.t_min > t.t_max {
        return Err(ProblemError::invalid(
            f("t_min"),
            format!("t_min = {} exceeds t_max = {}", fmt_num(t.t_min, None), fmt_num(t.t_max, None)),
        ));
    }
    for (i, w) in t.weights.iter().enumerate() {
        check_finite(&format!("tendons[{h}].weights[{i}]"), *w)?;
        if *w <= 0.0 {
            return Err(ProblemError::invalid(
                format!("tendons[{h}].weights[{i}]"),
                format!("must be > 0, found {}", fmt_num(*w, None)),
            ));
        }
    }
    Ok(())
}
