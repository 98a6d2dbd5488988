//! Helpers shared by the command-line tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use handforce_problems::{ForceSolver, InternalForceProblem, Run, RunLimits};
use handforce_solvers::newton::NewtonLineSearch;
use handforce_solvers::registry::{entry, Registered, SolverEntry};

/// The cache of recorded sets of every test run of the binary (in the build's own
/// temporary folder, never the user's cache).
pub const CACHE_DIR: &str = concat!(env!("CARGO_TARGET_TMPDIR"), "/set-cache");

/// The environment of every test run of the binary: [`CACHE_DIR`] as its cache.
pub const TEST_ENV: [(&str, &str); 2] = [("HANDFORCE_CACHE_DIR", CACHE_DIR), ("HANDFORCE_CACHE", "on")];

/// The `handforce` binary of this build, with [`TEST_ENV`].
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_handforce"));
    c.envs(TEST_ENV);
    c
}

/// A fresh, empty temporary folder for one test, removed when dropped unless the test is
/// panicking (then it stays, with what the test wrote, for a look).
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TempDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A [`TempDir`] named after the process and `tag` (unique per test).
pub fn tmpdir(tag: &str) -> TempDir {
    let d = std::env::temp_dir().join(format!("handforce-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    TempDir(d)
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Run `c`, require success (its stderr in the message otherwise) and parse its standard
/// output as one JSON object per line (`--json`).
pub fn json_lines(c: &mut Command) -> Vec<serde_json::Value> {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    String::from_utf8(o.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

/// Exit code 2, one line on stderr naming every needle, no panic.
pub fn assert_usage_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr should name {n:?}: {err}");
    }
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `handforce bench --sets <sets> --limit <limit> --repeat 1 --solvers <solvers>`: a short
/// benchmark run; the caller adds the output folder and any other flags.
pub fn bench(sets: &str, limit: usize, solvers: &str) -> Command {
    let mut c = bin();
    c.args(["bench", "--sets", sets, "--limit", &limit.to_string(), "--repeat", "1", "--solvers", solvers]);
    c
}

/// A solver defined outside the crate: newton-ls under another name, behind a wrapper that
/// forwards only the required methods (prepare, run, y): none of the trait's defaults is
/// overridden, so it has no work after the answer and no saved state.
#[derive(Default)]
pub struct Copy(pub NewtonLineSearch);

impl ForceSolver for Copy {
    fn name(&self) -> &str {
        "newton-ls-copy"
    }
    fn prepare(&mut self, problem: &InternalForceProblem, start: Option<&nalgebra::DVector<f64>>) {
        self.0.prepare(problem, start);
    }
    fn run(&mut self, problem: &InternalForceProblem, limits: &RunLimits) -> Run {
        self.0.run(problem, limits)
    }
    fn y(&self) -> &nalgebra::DVector<f64> {
        self.0.y()
    }
}

impl Registered for Copy {
    const NAME: &'static str = "newton-ls-copy";
    const DESCRIPTION: &'static str = "newton-ls under another name (a test)";
    const EXACT: bool = true;
    fn settings() -> Vec<(&'static str, String)> {
        vec![("same as", "newton-ls".to_string())]
    }
}

/// ... and its one table row.
pub const COPY: SolverEntry = entry::<Copy>();
