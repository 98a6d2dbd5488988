//! Build identity of the recorded sets' cache (`handforce::sets::cache`): a hash of every
//! source file that can change what `paper-ellipse` and `scale-f*` record (the model and
//! simulator, the hand files, the solvers, the set definitions) and of `Cargo.lock` (the
//! versions of the linear algebra behind them), exported as `HANDFORCE_SOURCE_HASH`. A
//! cache written by a build of other sources never matches it. No git is needed.

use std::hash::{DefaultHasher, Hasher};
use std::path::{Path, PathBuf};

/// What the recorded sets depend on, relative to the crate root.
const INPUTS: [&str; 5] = ["problems/src", "problems/hands", "solvers/src", "src/sets", "Cargo.lock"];

fn files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_dir() {
        let Ok(entries) = std::fs::read_dir(path) else { return };
        for e in entries.flatten() {
            files(&e.path(), out);
        }
    } else if path.is_file() {
        out.push(path.to_path_buf());
    }
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let mut list = Vec::new();
    for input in INPUTS {
        println!("cargo:rerun-if-changed={input}");
        files(&root.join(input), &mut list);
    }
    list.sort();
    let mut h = DefaultHasher::new();
    for f in &list {
        h.write(f.strip_prefix(&root).unwrap_or(f).to_string_lossy().as_bytes());
        h.write(&std::fs::read(f).unwrap_or_default());
    }
    println!("cargo:rustc-env=HANDFORCE_SOURCE_HASH={:016x}", h.finish());
}
