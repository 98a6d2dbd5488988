//! The on-disk cache of the recorded sets (`paper-ellipse`, `scale-f*`): their instances,
//! kept between processes so that a command naming one of them (even
//! `solve paper-ellipse/t0000`) does not simulate the closed loop again.
//!
//! The cache is off unless a program turns it on ([`set_dir`]); the command line turns it on
//! at [`default_dir`]:
//!
//! | variable | effect |
//! |---|---|
//! | `HANDFORCE_CACHE_DIR=DIR` | the cache folder (created when first written) |
//! | `HANDFORCE_CACHE=off` (or `0`, `no`, `false`) | no cache: every process records the sets it names |
//! | neither | `$XDG_CACHE_HOME/handforce`, else `$HOME/.cache/handforce`; no cache without either |
//!
//! One file per set, `<set>.jsonl`: a header line (format, version, key, number of
//! instances, checksum of the lines after it) and the instances in the instance format. The
//! key ([`key`]) hashes everything the recording depends on: the hand file's bytes, the
//! simulation options, the solver and its settings, the crate version, the build's source
//! identity (a hash of the model, simulator, solver and set sources and of `Cargo.lock`,
//! computed by `build.rs`) and whether the CPU has FMA (which moves the last bits of the
//! recorded forces). A file whose key differs (stale), whose header, checksum or count is
//! wrong, or whose instances do not parse (corrupt) is never used: the set is recorded again
//! and the file rewritten (atomically, [`handforce_problems::io::write_atomic`]). A cache
//! that cannot be written is a warning, never an error.

use std::hash::{DefaultHasher, Hasher};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use handforce_problems::problem::instance::{parse_instance, to_jsonl_line};
use handforce_problems::InternalForceProblem;
use serde_json::{json, Value};

/// The variable naming the cache folder.
pub const ENV_DIR: &str = "HANDFORCE_CACHE_DIR";

/// The variable that turns the cache off (`off`, `0`, `no`, `false`).
pub const ENV_SWITCH: &str = "HANDFORCE_CACHE";

/// The `format` of a cache file's header.
const FORMAT: &str = "handforce.set-cache";

/// The version of the cache file layout.
const VERSION: u64 = 1;

static DIR: Mutex<Option<PathBuf>> = Mutex::new(None);

/// Use `dir` as the cache folder from now on in this process (`None`: no cache).
pub fn set_dir(dir: Option<PathBuf>) {
    *DIR.lock().unwrap_or_else(|e| e.into_inner()) = dir;
}

/// The cache folder of this process, if there is one.
pub fn dir() -> Option<PathBuf> {
    DIR.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

/// The cache folder the environment asks for (module documentation): `lookup` reads a
/// variable (`std::env::var` in the command line).
pub fn default_dir(lookup: impl Fn(&str) -> Option<String>) -> Option<PathBuf> {
    let set = |k: &str| lookup(k).filter(|v| !v.is_empty());
    if set(ENV_SWITCH).is_some_and(|v| matches!(v.to_ascii_lowercase().as_str(), "off" | "0" | "no" | "false")) {
        return None;
    }
    if let Some(d) = set(ENV_DIR) {
        return Some(PathBuf::from(d));
    }
    set("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| set("HOME").map(|h| Path::new(&h).join(".cache")))
        .map(|d| d.join("handforce"))
}

fn hash_hex(parts: &[&[u8]]) -> String {
    let mut h = DefaultHasher::new();
    for p in parts {
        h.write_usize(p.len());
        h.write(p);
    }
    format!("{:016x}", h.finish())
}

/// Whether the recorded forces are computed with fused multiply-adds on this machine (the
/// kernels' own dispatch test, [`kernels::avx2_fma`](handforce_problems::problem::kernels::avx2_fma)).
fn fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        handforce_problems::problem::kernels::avx2_fma()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        cfg!(target_feature = "fma")
    }
}

/// The key of a recorded set: a hash of `inputs` (what the caller's recording depends on:
/// hand file bytes, options, solver settings, as text) with the crate version, the build's
/// source identity and the FMA flag.
pub fn key(set: &str, inputs: &[&str]) -> String {
    let build = format!(
        "{} {} {} fma={}",
        env!("CARGO_PKG_VERSION"),
        env!("HANDFORCE_SOURCE_HASH"),
        std::env::consts::ARCH,
        fma()
    );
    let mut parts: Vec<&[u8]> = vec![set.as_bytes(), build.as_bytes()];
    parts.extend(inputs.iter().map(|s| s.as_bytes()));
    hash_hex(&parts)
}

/// The cache file of `set` in `dir`.
pub fn file(dir: &Path, set: &str) -> PathBuf {
    dir.join(format!("{set}.jsonl"))
}

/// The text of a cache file: the header line for `key` and the instance `lines` (each
/// ending in a newline) after it.
pub fn file_text(key: &str, lines: &[String]) -> String {
    let body = lines.concat();
    let header = json!({
        "format": FORMAT,
        "version": VERSION,
        "key": key,
        "instances": lines.len(),
        "checksum": hash_hex(&[body.as_bytes()]),
    });
    format!("{header}\n{body}")
}

/// Why a cache file is not used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Miss {
    /// No file.
    Absent,
    /// Written for other inputs or another build.
    Stale,
    /// Unreadable, a wrong header, checksum or count, or an instance that does not parse.
    Corrupt(String),
}

/// The instances of the cache file `path` if it was written for `key` and is intact.
pub fn read(path: &Path, key: &str) -> Result<Vec<InternalForceProblem>, Miss> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(Miss::Absent),
        Err(e) => return Err(Miss::Corrupt(e.to_string())),
    };
    let corrupt = |why: &str| Miss::Corrupt(why.to_string());
    let (head, body) = text.split_once('\n').ok_or_else(|| corrupt("no header line"))?;
    let head: Value = serde_json::from_str(head).map_err(|_| corrupt("the header is not JSON"))?;
    if head["format"] != FORMAT || head["version"] != VERSION {
        return Err(corrupt("not a cache file of this version"));
    }
    if head["key"] != key {
        return Err(Miss::Stale);
    }
    if head["checksum"] != hash_hex(&[body.as_bytes()]) {
        return Err(corrupt("checksum mismatch"));
    }
    let problems = body
        .lines()
        .map(|l| parse_instance(l).map(|i| i.problem))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Miss::Corrupt(e.to_string()))?;
    if head["instances"] != problems.len() {
        return Err(corrupt("wrong number of instances"));
    }
    Ok(problems)
}

/// The instances of the recorded set `set` whose recording depends on `inputs` ([`key`]):
/// from the cache when it holds them, otherwise `record()`, then written to the cache.
pub fn cached(
    set: &str,
    inputs: &[&str],
    record: impl FnOnce() -> Result<Vec<InternalForceProblem>, handforce_problems::ProblemError>,
) -> Result<Vec<InternalForceProblem>, handforce_problems::ProblemError> {
    let Some(dir) = dir() else {
        return record();
    };
    let key = key(set, inputs);
    let path = file(&dir, set);
    match read(&path, &key) {
        Ok(problems) => return Ok(problems),
        Err(Miss::Corrupt(why)) => {
            eprintln!("handforce: warning: cache file {} not used ({why}): recording {set} again", path.display())
        }
        Err(Miss::Absent | Miss::Stale) => {}
    }
    let problems = record()?;
    let lines: Vec<String> = problems.iter().map(to_jsonl_line).collect();
    let written = std::fs::create_dir_all(&dir)
        .and_then(|()| handforce_problems::io::write_atomic(&path, file_text(&key, &lines).as_bytes()));
    if let Err(e) = written {
        eprintln!("handforce: warning: cache file {}: {e} (the set is not cached)", path.display());
    }
    Ok(problems)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| vars.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    #[test]
    fn the_environment_chooses_the_folder_or_none() {
        let home = [("HOME", "/h")];
        assert_eq!(default_dir(env(&home)), Some(PathBuf::from("/h/.cache/handforce")));
        let xdg = [("HOME", "/h"), ("XDG_CACHE_HOME", "/x")];
        assert_eq!(default_dir(env(&xdg)), Some(PathBuf::from("/x/handforce")));
        let given = [("HOME", "/h"), ("XDG_CACHE_HOME", "/x"), (ENV_DIR, "/c")];
        assert_eq!(default_dir(env(&given)), Some(PathBuf::from("/c")));
        for off in ["off", "OFF", "0", "no", "false"] {
            let vars = [("HOME", "/h"), (ENV_DIR, "/c"), (ENV_SWITCH, off)];
            assert_eq!(default_dir(env(&vars)), None, "{off}");
        }
        assert_eq!(default_dir(env(&[])), None, "no home, no cache");
        assert_eq!(default_dir(env(&[("HOME", "")])), None);
    }

    #[test]
    fn the_key_changes_with_every_input() {
        let k = key("paper-ellipse", &["hand", "options"]);
        assert_eq!(k, key("paper-ellipse", &["hand", "options"]));
        assert_ne!(k, key("scale-f2", &["hand", "options"]));
        assert_ne!(k, key("paper-ellipse", &["hand ", "options"]));
        assert_ne!(k, key("paper-ellipse", &["hando", "ptions"]), "inputs are length-delimited");
    }

    #[test]
    fn a_file_is_read_back_only_for_its_key_and_intact() {
        let dir = std::env::temp_dir().join(format!("handforce-cache-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = file(&dir, "x");
        assert_eq!(read(&path, "k").map(|p| p.len()), Err(Miss::Absent));
        std::fs::write(&path, file_text("k", &[])).unwrap();
        assert_eq!(read(&path, "k").map(|p| p.len()), Ok(0));
        assert_eq!(read(&path, "other").map(|p| p.len()), Err(Miss::Stale));
        std::fs::write(&path, file_text("k", &["{}\n".to_string()])).unwrap();
        assert!(matches!(read(&path, "k"), Err(Miss::Corrupt(_))), "an instance that does not parse");
        std::fs::write(&path, "").unwrap();
        assert!(matches!(read(&path, "k"), Err(Miss::Corrupt(_))));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
