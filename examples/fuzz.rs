//! The long fuzz campaign: `cargo run --release --example fuzz -- --count N --seed S
//! [--keep DIR]`. Generates N structure-aware mutated inputs spread over the four parsers
//! (instance JSON, hand TOML, answers JSON lines, command lines; see `tests/fuzz/mutate.rs`),
//! gives each to handforce's command line in a child process with a 30 s timeout, and
//! prints how many exited 0, exited 2, exited otherwise, panicked, died of a signal (abort)
//! or hung, per parser. Failing inputs are written to `--keep` (default
//! `target/fuzz-failures`) for the regression corpus `tests/fuzz/corpus`.
//!
//! The child is this program itself, re-run with `HANDFORCE_FUZZ_CHILD=1`: then it is
//! `handforce`'s command line (`handforce::cli::run`), so the campaign needs no other
//! binary built.

#[path = "../tests/fuzz/mutate.rs"]
mod mutate;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use mutate::{Kind, Rng, Verdict};

const CHILD: &str = "HANDFORCE_FUZZ_CHILD";

fn main() {
    if std::env::var_os(CHILD).is_some() {
        std::process::exit(handforce::cli::run(std::env::args_os()));
    }
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let count: usize = value("--count").and_then(|v| v.parse().ok()).unwrap_or(1000);
    let seed: u64 = value("--seed").and_then(|v| v.parse().ok()).unwrap_or(1);
    let keep = PathBuf::from(value("--keep").unwrap_or_else(|| "target/fuzz-failures".into()));
    let me = std::env::current_exe().expect("the campaign's own path");
    let envs = [(CHILD, "1")];
    let work = std::env::temp_dir().join(format!("handforce-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    let reference = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("problems/tests/data/reference-sphere3.json");
    let seeds = mutate::seeds(&me, &envs, &work, &reference);
    let mut rng = Rng(seed.max(1));
    let mut counts: BTreeMap<(Kind, Verdict), usize> = BTreeMap::new();
    let mut slowest = (Duration::ZERO, String::new());
    let start = Instant::now();
    for k in 0..count {
        let kind = Kind::ALL[k % 4];
        let case = work.join(format!("case-{k}"));
        std::fs::create_dir_all(&case).unwrap();
        let file = case.join("input");
        let (text, args) = mutate::case(kind, &seeds, &mut rng, &file, &case.join("out"));
        std::fs::write(&file, &text).unwrap();
        let t0 = Instant::now();
        let (verdict, err) = mutate::run(&me, &args, &envs, Duration::from_secs(30));
        if t0.elapsed() > slowest.0 {
            slowest = (t0.elapsed(), format!("{kind:?} {args:?}"));
        }
        *counts.entry((kind, verdict)).or_default() += 1;
        if verdict.is_failure() {
            std::fs::create_dir_all(&keep).unwrap();
            let ext = match kind {
                Kind::Instance => "json",
                Kind::Hand => "toml",
                Kind::Answers => "jsonl",
                Kind::Cli => "args",
            };
            let saved = keep.join(format!("{}-{seed}-{k}.{ext}", kind.name()));
            let body = if kind == Kind::Cli { args.join("\n") + "\n" } else { text.clone() };
            std::fs::write(&saved, body).unwrap();
            eprintln!("{kind:?} case {k}: {verdict:?} ({} bytes) -> {}: {}", text.len(), saved.display(), err.trim());
        }
        let _ = std::fs::remove_dir_all(&case);
        if (k + 1) % 500 == 0 {
            eprintln!("{} / {count} inputs, {:.0} s", k + 1, start.elapsed().as_secs_f64());
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    println!("fuzz campaign: {count} inputs, seed {seed}, {:.0} s", start.elapsed().as_secs_f64());
    println!(
        "{:<10} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}",
        "parser", "exit 0", "exit 2", "other", "panic", "abort", "hang"
    );
    for kind in Kind::ALL {
        let n = |v: Verdict| counts.get(&(kind, v)).copied().unwrap_or(0);
        let other: usize =
            counts.iter().filter(|((k, v), _)| *k == kind && matches!(v, Verdict::OtherExit(_))).map(|(_, n)| n).sum();
        println!(
            "{:<10} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}",
            kind.name(),
            n(Verdict::Ok),
            n(Verdict::Usage),
            other,
            n(Verdict::Panic),
            n(Verdict::Signal),
            n(Verdict::Hang)
        );
    }
    println!("slowest input: {:.2} s, {}", slowest.0.as_secs_f64(), slowest.1);
    let failures: usize = counts.iter().filter(|((_, v), _)| v.is_failure()).map(|(_, n)| n).sum();
    std::process::exit(if failures == 0 { 0 } else { 1 });
}
