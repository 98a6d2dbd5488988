//! A structure-aware mutator for handforce's four parsers (instance JSON, hand TOML, answers
//! JSON lines, command-line arguments) and a runner that classifies what the `handforce`
//! process did with each input: exit 0, exit 2, another exit code, killed by a signal
//! (an abort), a panic message on stderr, or a hang (still running after the timeout).
//! Shared by `tests/fuzz.rs` (a bounded run with a fixed seed) and `examples/fuzz.rs` (the
//! long campaign).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// xorshift64*: deterministic for a seed, no dependency.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Which parser an input is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// An instance file, solved by every solver.
    Instance,
    /// A hand file, recorded for two ticks.
    Hand,
    /// An answers file, scored against two finger instances.
    Answers,
    /// Command-line arguments.
    Cli,
}

impl Kind {
    pub const ALL: [Kind; 4] = [Kind::Instance, Kind::Hand, Kind::Answers, Kind::Cli];
    pub fn name(self) -> &'static str {
        match self {
            Kind::Instance => "instance",
            Kind::Hand => "hand",
            Kind::Answers => "answers",
            Kind::Cli => "cli",
        }
    }
}

/// Numbers that have broken numerical code before.
const NASTY_NUMBERS: [f64; 14] =
    [0.0, -0.0, -1.0, 1.0, 1e300, -1e300, 1e-310, 1e-150, 1e155, 1e100, 4294967296.0, 1.8446744073709552e19, 0.5, 3.0];

fn nasty_value(rng: &mut Rng) -> Value {
    match rng.below(10) {
        0 => Value::Null,
        1 => Value::String("NaN".into()),
        2 => Value::String(rng.pick(&["Infinity", "-Infinity", "", "x", "finger1/p9"]).to_string()),
        3 => Value::Bool(rng.below(2) == 0),
        4 => Value::Array(vec![]),
        5 => serde_json::json!({}),
        6 => Value::from(-(rng.below(1000) as i64)),
        7 => Value::from(u64::MAX),
        _ => serde_json::Number::from_f64(*rng.pick(&NASTY_NUMBERS)).map(Value::Number).unwrap_or(Value::Null),
    }
}

/// Every path (list of object keys / array indices) in `v`.
fn paths(v: &Value, prefix: &mut Vec<PathStep>, out: &mut Vec<Vec<PathStep>>) {
    out.push(prefix.clone());
    match v {
        Value::Object(m) => {
            for (k, c) in m {
                prefix.push(PathStep::Key(k.clone()));
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate().take(64) {
                prefix.push(PathStep::Index(i));
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

#[derive(Debug, Clone)]
enum PathStep {
    Key(String),
    Index(usize),
}

fn at<'v>(v: &'v mut Value, path: &[PathStep]) -> Option<&'v mut Value> {
    let mut cur = v;
    for s in path {
        cur = match (s, cur) {
            (PathStep::Key(k), Value::Object(m)) => m.get_mut(k)?,
            (PathStep::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// One structural mutation of `v`: a nasty value somewhere, a key removed, an array grown
/// (up to 100,000 copies of an element), shrunk or emptied, two values swapped.
pub fn mutate_value(v: &mut Value, rng: &mut Rng) {
    let mut all = Vec::new();
    paths(v, &mut Vec::new(), &mut all);
    let path = rng.pick(&all).clone();
    let swap_with = rng.pick(&all).clone();
    let other = at(v, &swap_with).cloned();
    let Some(node) = at(v, &path) else { return };
    match rng.below(8) {
        0..=2 => *node = nasty_value(rng),
        3 => {
            if let Value::Object(m) = node {
                if let Some(k) = m.keys().nth(rng.below(m.len())).cloned() {
                    m.remove(&k);
                }
            }
        }
        4 => {
            if let Value::Array(a) = node {
                if let Some(first) = a.first().cloned() {
                    let copies = *rng.pick(&[2usize, 10, 1000, 100_000]);
                    a.extend(std::iter::repeat_n(first, copies));
                }
            }
        }
        5 => {
            if let Value::Array(a) = node {
                let keep = rng.below(a.len() + 1);
                a.truncate(keep);
            }
        }
        6 => {
            if let Some(o) = other {
                *node = o;
            }
        }
        _ => {
            if let Value::Number(n) = node {
                let x = n.as_f64().unwrap_or(0.0) * rng.pick(&[-1.0, 1e6, 1e-6, 0.0, 1e200]);
                *node = serde_json::Number::from_f64(x).map(Value::Number).unwrap_or(Value::Null);
            }
        }
    }
}

/// A byte-level mutation: truncate, cut out a piece, or repeat a piece.
pub fn mutate_text(text: &str, rng: &mut Rng) -> String {
    let b = text.as_bytes();
    let n = b.len().max(1);
    let (i, j) = {
        let a = rng.below(n);
        let c = rng.below(n);
        (a.min(c), a.max(c))
    };
    let out: Vec<u8> = match rng.below(3) {
        0 => b[..i].to_vec(),
        1 => [&b[..i], &b[j.min(b.len())..]].concat(),
        _ => [&b[..j.min(b.len())], &b[i..j.min(b.len())], &b[i..]].concat(),
    };
    String::from_utf8_lossy(&out).into_owned()
}

/// A mutated instance file from the seed text `seed` (JSON).
pub fn instance(seed: &str, rng: &mut Rng) -> String {
    if rng.below(5) == 0 {
        return mutate_text(seed, rng);
    }
    let mut v: Value = serde_json::from_str(seed).expect("seed instance is JSON");
    for _ in 0..1 + rng.below(3) {
        mutate_value(&mut v, rng);
    }
    v.to_string()
}

/// A mutated hand file from the seed text `seed` (TOML): structural mutations through its
/// JSON image when that can be written back as TOML, byte mutations otherwise.
pub fn hand(seed: &str, rng: &mut Rng) -> String {
    if rng.below(4) == 0 {
        return mutate_text(seed, rng);
    }
    let table: toml::Table = seed.parse().expect("seed hand is TOML");
    let mut v = serde_json::to_value(table).expect("TOML as JSON");
    for _ in 0..1 + rng.below(3) {
        mutate_value(&mut v, rng);
    }
    match serde_json::from_value::<toml::Table>(v).ok().and_then(|t| toml::to_string(&t).ok()) {
        Some(text) => text,
        None => mutate_text(seed, rng),
    }
}

/// A mutated answers file from the seed lines `seed` (JSON lines).
pub fn answers(seed: &str, rng: &mut Rng) -> String {
    if rng.below(4) == 0 {
        return mutate_text(seed, rng);
    }
    seed.lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).expect("seed answers are JSON");
            if rng.below(2) == 0 {
                mutate_value(&mut v, rng);
            }
            v.to_string() + "\n"
        })
        .collect()
}

const VERBS: [&str; 8] = ["solve", "export", "bench", "report", "record", "score", "problems", "solvers"];
const FLAGS: [&str; 14] = [
    "--solver",
    "--solvers",
    "--sets",
    "--repeat",
    "--limit",
    "--rate",
    "--duration",
    "--format",
    "--out",
    "--json",
    "--warm",
    "--external",
    "--hand",
    "--summary-json",
];
const VALUES: [&str; 22] = [
    "",
    ",",
    "all",
    "newton-ls,newton-ls",
    "bogus",
    "finger/001",
    "sphere3/000,finger/002",
    "0",
    "1",
    "-1",
    "1e300",
    "18446744073709551615",
    "4294967296",
    "NaN",
    "inf",
    "0.004",
    "cbf",
    "json",
    "/dev/zero",
    "/nonexistent",
    "finger/999",
    "clarabel-json",
];

/// Random command-line arguments (without the program name); `out` is a scratch folder for
/// `--out` values. Work stays small: `--limit 1` and `--duration 0.004` are forced where a
/// verb would otherwise run a whole set or the whole task.
pub fn cli(rng: &mut Rng, out: &Path) -> Vec<String> {
    let verb = *rng.pick(&VERBS);
    let mut args = vec![verb.to_string()];
    if matches!(verb, "solve" | "export" | "score") && rng.below(4) != 0 {
        args.push(rng.pick(&["finger/001", "sphere3/003", "bogus", ",", "finger/001,finger/002"]).to_string());
    }
    for _ in 0..rng.below(5) {
        let flag = *rng.pick(&FLAGS);
        args.push(flag.to_string());
        if !matches!(flag, "--json" | "--warm") {
            let v = if flag == "--out" || flag == "--summary-json" {
                out.join(rng.pick(&["a", "b/c", ""])).display().to_string()
            } else {
                rng.pick(&VALUES).to_string()
            };
            args.push(v);
        }
    }
    match verb {
        "bench" | "report" => args
            .extend(["--limit", "1", "--repeat", "1", "--solvers", "newton-ls", "--sets", "finger"].map(String::from)),
        "record" => args.extend(["--duration", "0.004"].map(String::from)),
        _ => {}
    }
    if matches!(verb, "bench" | "report" | "record" | "export") && !args.iter().any(|a| a == "--out") {
        args.extend(["--out".to_string(), out.join("o").display().to_string()]);
    }
    args
}

/// What the process did with one input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Verdict {
    /// Exit code 0.
    Ok,
    /// Exit code 2: a user error, reported.
    Usage,
    /// Another exit code.
    OtherExit(i32),
    /// A panic message on stderr.
    Panic,
    /// Killed by a signal (an abort, a stack overflow).
    Signal,
    /// Still running after the timeout.
    Hang,
}

impl Verdict {
    /// A crash of any kind: what must never happen.
    pub fn is_failure(self) -> bool {
        matches!(self, Verdict::Panic | Verdict::Signal | Verdict::Hang | Verdict::OtherExit(_))
    }
}

/// Run `program args` with a timeout and classify the result; stdout is discarded.
pub fn run(program: &Path, args: &[String], envs: &[(&str, &str)], timeout: Duration) -> (Verdict, String) {
    let mut cmd = Command::new(program);
    cmd.args(args).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped());
    for (k, v) in envs {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().expect("spawn handforce");
    let start = Instant::now();
    loop {
        match child.try_wait().expect("wait") {
            Some(status) => {
                let mut err = String::new();
                if let Some(mut e) = child.stderr.take() {
                    use std::io::Read;
                    let _ = e.read_to_string(&mut err);
                }
                let verdict = if err.contains("panicked") {
                    Verdict::Panic
                } else {
                    match status.code() {
                        Some(0) => Verdict::Ok,
                        // 3: the documented exit for results judged bad (`score` with every
                        // row an error, `record --strict`): an answer, not a crash
                        Some(2) | Some(3) => Verdict::Usage,
                        Some(c) => Verdict::OtherExit(c),
                        None => Verdict::Signal,
                    }
                };
                return (verdict, err);
            }
            None if start.elapsed() > timeout => {
                let _ = child.kill();
                let _ = child.wait();
                return (Verdict::Hang, String::new());
            }
            None => std::thread::sleep(Duration::from_millis(5)),
        }
    }
}

/// The arguments that feed an input file of `kind` at `path` to handforce.
pub fn args_for(kind: Kind, path: &Path, out: &Path) -> Vec<String> {
    let p = path.display().to_string();
    let o = out.display().to_string();
    match kind {
        Kind::Instance => vec!["solve".into(), p, "--solver".into(), "all".into(), "--json".into()],
        Kind::Hand => ["record", "--hand", &p, "--duration", "0.004", "--out", &o].map(String::from).to_vec(),
        Kind::Answers => ["score", &p, "--sets", "finger/001,finger/002", "--json"].map(String::from).to_vec(),
        Kind::Cli => Vec::new(),
    }
}

/// The seeds: a few exported instances, the paper's hand file, answers to two instances.
pub struct Seeds {
    pub instances: Vec<String>,
    pub hand: String,
    pub answers: String,
}

/// Build the seeds with the `handforce` at `program` in the scratch folder `dir`.
pub fn seeds(program: &Path, envs: &[(&str, &str)], dir: &Path, reference: &Path) -> Seeds {
    let exported = dir.join("seeds");
    let out = |args: &[&str]| {
        let o = Command::new(program).args(args).envs(envs.iter().copied()).output().expect("run handforce");
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    out(&["export", "sphere3/000", "finger/001", "--out", exported.to_str().unwrap()]);
    let mut instances: Vec<String> = ["sphere3_000.json", "finger_001.json"]
        .iter()
        .map(|f| std::fs::read_to_string(exported.join(f)).unwrap())
        .collect();
    instances.push(std::fs::read_to_string(reference).unwrap());
    let answers = out(&["solve", "finger/001", "finger/002", "--json"]);
    Seeds { instances, hand: handforce_problems::hand::PAPER_TOML.to_string(), answers }
}

/// One mutated input of `kind`: its file text (empty for `Cli`) and its arguments.
pub fn case(kind: Kind, seeds: &Seeds, rng: &mut Rng, file: &Path, out: &Path) -> (String, Vec<String>) {
    let text = match kind {
        Kind::Instance => {
            let seed = rng.pick(&seeds.instances).clone();
            instance(&seed, rng)
        }
        Kind::Hand => hand(&seeds.hand, rng),
        Kind::Answers => answers(&seeds.answers, rng),
        Kind::Cli => String::new(),
    };
    let args = if kind == Kind::Cli { cli(rng, out) } else { args_for(kind, file, out) };
    (text, args)
}

/// The folder of kept cases (inputs that once crashed handforce): `tests/fuzz/corpus`.
pub fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz/corpus")
}
