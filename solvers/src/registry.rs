//! Solver lookup by name: one table of entries ([`BUILTIN`]) used by every CLI verb, the
//! benches, the report (colours, exactness, settings) and the agreement test.
//!
//! Adding a solver is one file (its module, implementing
//! [`handforce_problems::ForceSolver`]) plus one row of [`BUILTIN`]. A program can also
//! register its own solvers without touching this crate: [`Registry::with`] adds an entry to
//! a copy of the table, and every library function that takes a `&Registry` (bench, report)
//! then treats it like a built-in one.

use handforce_problems::ForceSolver;
use thiserror::Error;

use crate::clarabel::{
    ClarabelMargin, ClarabelMarginSettings, ClarabelQp, ClarabelQpSettings, ClarabelSocp, ClarabelSocpSettings,
};
use crate::newton::{
    FlowSettings, LineSearchSettings, NewtonFlow, NewtonLineSearch, NewtonTrustRegion, TrustRegionSettings,
};
#[cfg(feature = "osqp")]
use crate::qp::osqp::{OsqpQp, OsqpQpSettings};
use crate::settings::SettingsError;

/// A constructor of a solver at a given tolerance ([`SolverEntry::with_tolerance`]).
pub type WithTolerance = fn(f64) -> Result<Box<dyn ForceSolver>, SettingsError>;

/// One registered solver.
#[derive(Debug, Clone, Copy)]
pub struct SolverEntry {
    /// Name used on the command line, in bench rows and in the report.
    pub name: &'static str,
    /// What it optimises, in one line.
    pub description: &'static str,
    /// Whether it minimises V exactly (and so must agree with the other exact solvers to
    /// the agreement tolerance, in the tests and in the report).
    pub exact: bool,
    /// Its colour in every plot, `[r, g, b]`.
    pub colour: [u8; 3],
    /// Its default settings as `name = value` pairs (the report's settings table).
    pub settings: fn() -> Vec<(&'static str, String)>,
    /// A fresh solver with its default settings.
    pub create: fn() -> Box<dyn ForceSolver>,
    /// A fresh solver with its tolerance set to the argument (the knob of
    /// `bench --tolerances`: Newton's stopping test `lambda^2/2 <= tol max(1, |V|)`,
    /// Clarabel's gap and feasibility tolerances, OSQP's `eps_abs = eps_rel`); `None` for a
    /// solver without one. An out-of-range value is a [`SettingsError`].
    pub with_tolerance: Option<WithTolerance>,
}

/// Box a solver built by a checked constructor.
fn boxed<S: ForceSolver + 'static>(s: Result<S, SettingsError>) -> Result<Box<dyn ForceSolver>, SettingsError> {
    Ok(Box::new(s?))
}

/// An unknown solver name, or a `--solver` list that names none.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum SolverLookupError {
    /// No entry has this name.
    #[error("unknown solver {name:?} (known: {known})")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The names known, comma separated.
        known: String,
    },
    /// A solver of handforce that this build leaves out: it needs a cargo feature.
    #[error("solver {name:?} is not in this build: it needs the cargo feature `{feature}` (cargo build --release --features {feature}; see the README)")]
    NotBuilt {
        /// The name asked for.
        name: String,
        /// The feature that builds it.
        feature: String,
    },
    /// The list was empty (`--solver ""`, `--solver ","`).
    #[error("no solver named in {spec:?} (known: {known})")]
    Empty {
        /// The list as given.
        spec: String,
        /// The names known, comma separated.
        known: String,
    },
    /// A name was registered twice.
    #[error("solver {name:?} is registered already")]
    Duplicate {
        /// The name.
        name: String,
    },
    /// A tolerance was asked of a solver without a tolerance knob.
    #[error("solver {name:?} has no tolerance setting")]
    NoTolerance {
        /// The name.
        name: String,
    },
    /// The tolerance is out of the solver's range.
    #[error("solver {name:?}: {source}")]
    Settings {
        /// The name.
        name: String,
        /// What is wrong.
        source: SettingsError,
    },
}

/// The solvers of handforce that only a cargo feature builds, `(name, feature)`: asking for
/// one in a build without it is [`SolverLookupError::NotBuilt`].
pub const FEATURE_GATED: &[(&str, &str)] = &[("osqp-qp", "osqp")];

/// One colour per built-in solver, each of a different hue family so that no two read
/// alike on a white page: the Okabe-Ito blue, vermillion, green and reddish purple; the
/// slots named `SKY`, `YELLOW` and `ORANGE` hold a dark brown, a dark gold and a grey (the
/// Okabe-Ito sky blue and orange read as the blue and the vermillion, its yellow is
/// unreadable on white).
mod colours {
    pub const BLUE: [u8; 3] = [0, 114, 178];
    pub const VERMILLION: [u8; 3] = [213, 94, 0];
    pub const SKY: [u8; 3] = [120, 72, 32];
    pub const GREEN: [u8; 3] = [0, 158, 115];
    pub const PURPLE: [u8; 3] = [204, 121, 167];
    pub const YELLOW: [u8; 3] = [176, 148, 0];
    #[cfg(feature = "osqp")]
    pub const ORANGE: [u8; 3] = [96, 96, 96];
}

/// Every solver compiled into this build, in listing order.
pub const BUILTIN: &[SolverEntry] = &[
    SolverEntry {
        name: NewtonFlow::NAME,
        description: "the paper's Newton flow, eq. (32), fixed step zeta",
        exact: false,
        colour: colours::SKY,
        settings: || FlowSettings::default().describe(),
        create: || Box::new(NewtonFlow::default()),
        with_tolerance: Some(|tol| boxed(NewtonFlow::new(FlowSettings { tolerance: tol, ..Default::default() }))),
    },
    SolverEntry {
        name: NewtonLineSearch::NAME,
        description: "damped Newton, backtracking Armijo line search",
        exact: true,
        colour: colours::BLUE,
        settings: || LineSearchSettings::default().describe(),
        create: || Box::new(NewtonLineSearch::default()),
        with_tolerance: Some(|tol| {
            boxed(NewtonLineSearch::new(LineSearchSettings { tolerance: tol, ..Default::default() }))
        }),
    },
    SolverEntry {
        name: NewtonTrustRegion::NAME,
        description: "trust-region Newton, dogleg steps",
        exact: true,
        colour: colours::VERMILLION,
        settings: || TrustRegionSettings::default().describe(),
        create: || Box::new(NewtonTrustRegion::default()),
        with_tolerance: Some(|tol| {
            boxed(NewtonTrustRegion::new(TrustRegionSettings { tolerance: tol, ..Default::default() }))
        }),
    },
    SolverEntry {
        name: ClarabelSocp::NAME,
        description: "exact conic form of min V (model notes section 3), Clarabel",
        exact: true,
        colour: colours::GREEN,
        settings: || ClarabelSocpSettings::default().describe(),
        create: || Box::new(ClarabelSocp::default()),
        with_tolerance: Some(|tol| {
            let d = ClarabelSocpSettings::default();
            let clarabel = d.clarabel.at_accuracy(tol);
            let estimate_tolerance = d.estimate_tolerance.max(tol);
            boxed(ClarabelSocp::new(ClarabelSocpSettings { clarabel, estimate_tolerance, ..d }))
        }),
    },
    SolverEntry {
        name: ClarabelMargin::NAME,
        description: "max-margin SOCP: max s s.t. sigma_i(y) <= -s; certifies infeasibility",
        exact: false,
        colour: colours::PURPLE,
        settings: || ClarabelMarginSettings::default().describe(),
        create: || Box::new(ClarabelMargin::default()),
        with_tolerance: Some(|tol| {
            let d = ClarabelMarginSettings::default();
            boxed(ClarabelMargin::new(ClarabelMarginSettings { clarabel: d.clarabel.at_accuracy(tol), ..d }))
        }),
    },
    SolverEntry {
        name: ClarabelQp::NAME,
        description: "the osqp-qp objective with exact friction cones, Clarabel (one pass, its defaults)",
        exact: false,
        colour: colours::YELLOW,
        settings: || ClarabelQpSettings::default().describe(),
        create: || Box::new(ClarabelQp::default()),
        with_tolerance: Some(|tol| boxed(ClarabelQp::new(ClarabelQpSettings::default().with_tolerance(tol)))),
    },
    #[cfg(feature = "osqp")]
    SolverEntry {
        name: OsqpQp::NAME,
        description: "force-distribution QP (mid-range objective, inscribed friction pyramids), OSQP",
        exact: false,
        colour: colours::ORANGE,
        settings: || OsqpQpSettings::default().describe(),
        create: || Box::new(OsqpQp::default()),
        with_tolerance: Some(|tol| boxed(OsqpQp::new(OsqpQpSettings::default().with_tolerance(tol)))),
    },
];

/// A table of solvers: the built-in ones ([`Registry::builtin`]), possibly with more.
#[derive(Debug, Clone)]
pub struct Registry {
    entries: Vec<SolverEntry>,
}

impl Default for Registry {
    fn default() -> Self {
        Self::builtin()
    }
}

impl Registry {
    /// The solvers of this build ([`BUILTIN`]).
    pub fn builtin() -> Self {
        Self { entries: BUILTIN.to_vec() }
    }

    /// This table with `entry` added at the end; a name already present is an error.
    pub fn with(mut self, entry: SolverEntry) -> Result<Self, SolverLookupError> {
        if self.entries.iter().any(|e| e.name == entry.name) {
            return Err(SolverLookupError::Duplicate { name: entry.name.to_string() });
        }
        self.entries.push(entry);
        Ok(self)
    }

    /// Every entry, in listing order.
    pub fn entries(&self) -> &[SolverEntry] {
        &self.entries
    }

    /// Every name, in listing order.
    pub fn names(&self) -> Vec<&'static str> {
        self.entries.iter().map(|e| e.name).collect()
    }

    fn unknown(&self, name: &str) -> SolverLookupError {
        match FEATURE_GATED.iter().find(|(n, _)| *n == name) {
            Some((_, feature)) => SolverLookupError::NotBuilt { name: name.to_string(), feature: feature.to_string() },
            None => SolverLookupError::Unknown { name: name.to_string(), known: self.names().join(", ") },
        }
    }

    /// The entry called `name`.
    pub fn get(&self, name: &str) -> Result<&SolverEntry, SolverLookupError> {
        self.entries.iter().find(|e| e.name == name).ok_or_else(|| self.unknown(name))
    }

    /// A fresh solver `name` with default settings.
    pub fn create(&self, name: &str) -> Result<Box<dyn ForceSolver>, SolverLookupError> {
        Ok((self.get(name)?.create)())
    }

    /// A fresh solver `name` at tolerance `tol` ([`SolverEntry::with_tolerance`]).
    ///
    /// ```
    /// use handforce_solvers::registry::Registry;
    /// let r = Registry::builtin();
    /// assert!(r.create_at("newton-ls", 1e-6).is_ok());
    /// assert!(r.create_at("newton-ls", f64::NAN).is_err());
    /// ```
    pub fn create_at(&self, name: &str, tol: f64) -> Result<Box<dyn ForceSolver>, SolverLookupError> {
        let entry = self.get(name)?;
        let make = entry.with_tolerance.ok_or_else(|| SolverLookupError::NoTolerance { name: name.to_string() })?;
        make(tol).map_err(|source| SolverLookupError::Settings { name: name.to_string(), source })
    }

    /// Resolve a `--solver` argument: `all`, one name, or a comma-separated list (blanks
    /// around names ignored, a name given twice kept once). A list that names no solver is
    /// an error, as is an unknown name.
    ///
    /// ```
    /// use handforce_solvers::registry::Registry;
    /// let r = Registry::builtin();
    /// assert_eq!(r.resolve("newton-ls, newton-tr,newton-ls").unwrap(), ["newton-ls", "newton-tr"]);
    /// assert!(r.resolve(" , ").is_err());
    /// assert!(r.resolve("newton-ls,bogus").is_err());
    /// ```
    pub fn resolve(&self, spec: &str) -> Result<Vec<&'static str>, SolverLookupError> {
        if spec.trim() == "all" {
            return Ok(self.names());
        }
        let mut out: Vec<&'static str> = Vec::new();
        for s in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let name = self.get(s)?.name;
            if !out.contains(&name) {
                out.push(name);
            }
        }
        if out.is_empty() {
            return Err(SolverLookupError::Empty { spec: spec.to_string(), known: self.names().join(", ") });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_entry_creates_its_own_solver() {
        let r = Registry::builtin();
        for e in r.entries() {
            assert_eq!((e.create)().name(), e.name);
            assert!(!(e.settings)().is_empty(), "{}: no settings", e.name);
        }
        let colours: Vec<[u8; 3]> = r.entries().iter().map(|e| e.colour).collect();
        for (i, c) in colours.iter().enumerate() {
            assert!(!colours[..i].contains(c), "two solvers share the colour {c:?}");
        }
    }

    #[test]
    fn lookup_errors() {
        let r = Registry::builtin();
        assert_eq!(r.resolve("all").unwrap(), r.names());
        assert!(matches!(r.resolve("").unwrap_err(), SolverLookupError::Empty { .. }));
        assert!(matches!(r.resolve(",").unwrap_err(), SolverLookupError::Empty { .. }));
        assert!(matches!(r.create("bogus").err(), Some(SolverLookupError::Unknown { .. })));
        let twice = r.clone().with(r.entries()[0]);
        assert!(matches!(twice.unwrap_err(), SolverLookupError::Duplicate { .. }));
    }
}
