//! Solver lookup by name: one table of entries ([`BUILTIN`]) used by every CLI verb, the
//! benches, the report (colours, exactness, settings) and the agreement test.
//!
//! A solver is one file and one line: its file defines a type that implements
//! [`handforce_problems::ForceSolver`] (prepare, run, y) and [`Registered`] (its name,
//! description, exactness, settings and constructors); its line is `module::Type` in the
//! `files` list of the `builtin_solvers!` table in `solvers/src/lib.rs`, which declares the
//! module and adds the row [`entry::<Type>()`](entry). Colours come from the palette, by
//! position ([`PALETTE`]). A program can also register its own solvers without
//! touching this crate: [`Registry::with`] adds an entry to a copy of the table, and every
//! library function that takes a `&Registry` (bench, report) then treats it like a built-in
//! one.

use handforce_problems::ForceSolver;
use thiserror::Error;

use crate::settings::SettingsError;

/// A constructor of a solver at a given tolerance ([`SolverEntry::with_tolerance`]).
pub type WithTolerance = fn(f64) -> Result<Box<dyn ForceSolver>, SettingsError>;

/// What a solver type says about itself to be a row of the table ([`entry`]).
pub trait Registered: ForceSolver + Default + 'static {
    /// Name used on the command line, in bench rows and in the report.
    const NAME: &'static str;
    /// What it optimises, in one line.
    const DESCRIPTION: &'static str;
    /// Whether it minimises V exactly (and so must agree with the other exact solvers to the
    /// agreement tolerance, in the tests and in the report).
    const EXACT: bool;
    /// Whether [`Self::at_tolerance`] is implemented (the knob of `bench --tolerances`).
    const HAS_TOLERANCE: bool = false;
    /// Its default settings as `name = value` pairs (the report's settings table).
    fn settings() -> Vec<(&'static str, String)>;
    /// The solver with its tolerance set to `tol` (Newton's stopping test, Clarabel's gap
    /// and feasibility tolerances, OSQP's `eps_abs = eps_rel`); an out-of-range value is a
    /// [`SettingsError`]. Only called when [`Self::HAS_TOLERANCE`].
    fn at_tolerance(tol: f64) -> Result<Self, SettingsError> {
        Err(SettingsError::new("tolerance", format!("{} has no tolerance setting (asked for {tol})", Self::NAME)))
    }
}

fn create_boxed<S: Registered>() -> Box<dyn ForceSolver> {
    Box::new(S::default())
}

fn at_tolerance_boxed<S: Registered>(tol: f64) -> Result<Box<dyn ForceSolver>, SettingsError> {
    Ok(Box::new(S::at_tolerance(tol)?))
}

/// The row of the table of a [`Registered`] solver type.
pub const fn entry<S: Registered>() -> SolverEntry {
    SolverEntry {
        name: S::NAME,
        description: S::DESCRIPTION,
        exact: S::EXACT,
        settings: S::settings,
        create: create_boxed::<S>,
        with_tolerance: if S::HAS_TOLERANCE { Some(at_tolerance_boxed::<S>) } else { None },
    }
}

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
    /// Its default settings as `name = value` pairs (the report's settings table).
    pub settings: fn() -> Vec<(&'static str, String)>,
    /// A fresh solver with its default settings.
    pub create: fn() -> Box<dyn ForceSolver>,
    /// A fresh solver with its tolerance set to the argument ([`Registered::at_tolerance`]);
    /// `None` for a solver without one.
    pub with_tolerance: Option<WithTolerance>,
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

/// The colours of the table, by position: Okabe-Ito (colour-blind safe), ordered so that
/// neighbours in the table differ in hue (no two blues, no orange beside vermillion), then
/// Tableau hues; past the end they cycle (a table that long is read by its legend).
pub const PALETTE: [[u8; 3]; 12] = [
    [0, 0, 0],       // black
    [0, 114, 178],   // blue
    [213, 94, 0],    // vermillion
    [0, 158, 115],   // bluish green
    [204, 121, 167], // reddish purple
    [176, 148, 0],   // dark gold (Okabe-Ito's yellow is unreadable on white)
    [140, 86, 75],   // brown
    [127, 127, 127], // grey
    [230, 159, 0],   // orange
    [86, 180, 233],  // sky blue
    [148, 103, 189], // purple
    [23, 190, 207],  // cyan
];

pub use crate::BUILTIN;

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
        // each name once, in order of first appearance
        let out = spec
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| self.get(s).map(|e| e.name))
            .collect::<Result<indexmap::IndexSet<&'static str>, _>>()?;
        if out.is_empty() {
            return Err(SolverLookupError::Empty { spec: spec.to_string(), known: self.names().join(", ") });
        }
        Ok(out.into_iter().collect())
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
        assert!(r.entries().len() < PALETTE.len(), "every built-in solver and an outside one have a colour");
        for (i, c) in PALETTE.iter().enumerate() {
            assert!(!PALETTE[..i].contains(c), "two palette colours are equal: {c:?}");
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
