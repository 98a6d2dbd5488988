//! The cache of recorded sets (`handforce::sets::cache`): a second command reads the
//! instances instead of simulating again, and they are the same bytes; a stale, corrupt or
//! truncated cache file is never used but rebuilt; `HANDFORCE_CACHE=off` writes nothing.

use std::path::Path;
use std::process::Output;

use handforce::sets::cache::file_text;
use serde_json::Value;

mod common;
use common::{bin, stderr, tmpdir};

/// `handforce ARGS` with the cache in `cache` (`off`: no cache).
fn run(cache: &Path, off: bool, args: &[&str]) -> Output {
    let mut c = bin();
    c.env("HANDFORCE_CACHE_DIR", cache).env("HANDFORCE_CACHE", if off { "off" } else { "on" });
    let o = c.args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// Every file of `dir` with its bytes, by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (p.file_name().unwrap().to_string_lossy().to_string(), std::fs::read(&p).unwrap())
        })
        .collect();
    out.sort();
    out
}

#[test]
fn recorded_sets_are_cached_checked_and_rebuilt() {
    let dir = tmpdir("cache");
    let cache = dir.join("cache");
    let export = |name: &str, off: bool| {
        let out = dir.join(name);
        let o = run(&cache, off, &["export", "scale-f2", "--out", out.to_str().unwrap()]);
        (files(&out), stderr(&o))
    };
    // without the cache: nothing written
    let (fresh, _) = export("off", true);
    assert_eq!(fresh.len(), 100);
    assert!(!cache.exists(), "HANDFORCE_CACHE=off writes no cache");
    // recorded and cached, then read from the cache: the same bytes every time
    let (first, _) = export("first", false);
    let path = cache.join("scale-f2.jsonl");
    let written = std::fs::read_to_string(&path).unwrap();
    assert_eq!(written.lines().count(), 101, "a header and one line per instance");
    let (second, _) = export("second", false);
    assert_eq!(first, fresh);
    assert_eq!(second, fresh);

    // the cache is what the second command read: an instance changed in it (with a valid
    // checksum) changes the answer
    let (head, body) = written.split_once('\n').unwrap();
    let key = serde_json::from_str::<Value>(head).unwrap()["key"].as_str().unwrap().to_string();
    let mut lines: Vec<String> = body.lines().map(|l| format!("{l}\n")).collect();
    let solve = |off: bool| -> Value {
        let o = run(&cache, off, &["solve", "scale-f2/t0042", "--json"]);
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap()
    };
    let truth = solve(true);
    // (twice the weights of a contact's limits: V* changes; a kappa changed within the
    // optimum's margins would not, V being 1/(2 s^2) there for any kappa)
    let mut changed: Value = serde_json::from_str(&lines[42]).unwrap();
    changed["contacts"][0]["weights"] = serde_json::json!([2.0, 2.0, 2.0]);
    lines[42] = format!("{changed}\n");
    std::fs::write(&path, file_text(&key, &lines)).unwrap();
    assert_ne!(solve(false)["objective"], truth["objective"], "the cached instance was used");

    // a stale key, a corrupt body, a truncated file: never used, rebuilt to the true bytes
    let stale = written.replacen(&key, "0000000000000000", 1);
    let corrupt = written.replacen("\"kappa\":", "\"kappa\": ", 1);
    let truncated = written[..written.len() / 2].to_string();
    for (what, text, warns) in [("stale", stale, false), ("corrupt", corrupt, true), ("truncated", truncated, true)] {
        std::fs::write(&path, text).unwrap();
        let o = run(&cache, false, &["solve", "scale-f2/t0042", "--json"]);
        let got: Value = serde_json::from_str(String::from_utf8_lossy(&o.stdout).trim()).unwrap();
        assert_eq!(got["objective"], truth["objective"], "{what}");
        assert_eq!(got["y"], truth["y"], "{what}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), written, "{what}: the file is rebuilt");
        assert_eq!(stderr(&o).contains("not used"), warns, "{what}: {}", stderr(&o));
    }
}
