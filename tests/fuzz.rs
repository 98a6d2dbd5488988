//! A bounded fuzz run with a fixed seed: structure-aware mutations of instance files, hand
//! files, answers files and command lines, each given to the `handforce` binary, which must
//! exit 0 or 2 within the timeout: no panic, no abort, no hang. Every kept case of the
//! regression corpus (`tests/fuzz/corpus`, inputs that once crashed it) is run too. The
//! long campaign is `cargo run --release --example fuzz -- --count N --seed S`.

mod common;

#[path = "fuzz/mutate.rs"]
mod mutate;

use std::path::Path;
use std::time::Duration;

use mutate::{Kind, Rng, Verdict};

const CASES_PER_KIND: usize = 60;
const TIMEOUT: Duration = Duration::from_secs(30);

fn program() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_handforce"))
}

#[test]
fn mutated_inputs_never_crash_or_hang() {
    let dir = common::tmpdir("fuzz");
    let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/tests/data/reference-sphere3.json");
    let seeds = mutate::seeds(program(), &common::TEST_ENV, &dir, &reference);
    let mut rng = Rng(0x5EED_F022);
    let mut failures = Vec::new();
    let mut counts = std::collections::BTreeMap::new();
    for kind in Kind::ALL {
        for k in 0..CASES_PER_KIND {
            let case = dir.join(format!("{}-{k}", kind.name()));
            std::fs::create_dir_all(&case).unwrap();
            let file = case.join("input");
            let (text, args) = mutate::case(kind, &seeds, &mut rng, &file, &case.join("out"));
            std::fs::write(&file, &text).unwrap();
            let (verdict, err) = mutate::run(program(), &args, &common::TEST_ENV, TIMEOUT);
            *counts.entry((kind, verdict)).or_insert(0usize) += 1;
            if verdict.is_failure() {
                failures.push(format!("{kind:?} {k}: {verdict:?} {args:?}: {err}"));
            }
        }
    }
    eprintln!("fuzz counts: {counts:?}");
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
    // every parser was reached: some inputs were accepted and some refused
    for kind in [Kind::Instance, Kind::Answers, Kind::Cli] {
        assert!(counts.contains_key(&(kind, Verdict::Usage)), "{kind:?}: nothing refused");
    }
}

#[test]
fn the_regression_corpus_stays_fixed() {
    let dir = common::tmpdir("fuzz-corpus");
    let mut ran = 0;
    for entry in std::fs::read_dir(mutate::corpus_dir()).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let out = dir.join(&name);
        let kind = match name.split('-').next() {
            Some("instance") => Kind::Instance,
            Some("hand") => Kind::Hand,
            Some("answers") => Kind::Answers,
            Some("cli") => Kind::Cli,
            _ => continue,
        };
        let args = if kind == Kind::Cli {
            std::fs::read_to_string(&path).unwrap().lines().map(|l| l.replace("{out}", out.to_str().unwrap())).collect()
        } else {
            mutate::args_for(kind, &path, &out)
        };
        let (verdict, err) = mutate::run(program(), &args, &common::TEST_ENV, TIMEOUT);
        assert!(!verdict.is_failure(), "{name}: {verdict:?}: {err}");
        ran += 1;
    }
    assert!(ran >= 1, "the corpus is empty");
}
