//! Reading and writing files so that bad input cannot hang a reader and a failed write
//! leaves nothing half-written.
//!
//! - [`read_text`] reads only regular files of at most [`MAX_INPUT_BYTES`] (a FIFO, a
//!   device like `/dev/zero` or a directory is refused at once: reading one would not end
//!   or not make sense);
//! - [`AtomicFile`] and [`write_atomic`] write to a temporary file in the destination's
//!   folder and rename it over the destination only once everything is written and
//!   flushed, so a full disk, a killed process or an error leaves either the old file or
//!   the new one under the final name, never a truncated one (the temporary file is
//!   removed on error, and is named `.<name>.tmp-<pid>` should a kill leave it behind);
//! - [`ensure_dir`] makes the output folder those files go to, or says why not
//!   ([`DirError`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The largest input file read (256 MiB): far above any instance, hand file or
/// recording handforce writes, small enough that reading it is bounded.
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// Read a whole regular text file; `Err` names nothing (the caller adds the path).
pub fn read_text(path: &Path) -> std::io::Result<String> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(std::io::Error::other(format!(
            "{} bytes, more than the {} MiB handforce reads",
            meta.len(),
            MAX_INPUT_BYTES >> 20
        )));
    }
    std::fs::read_to_string(path)
}

/// Why an output folder could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DirError {
    /// Creating the folder (or a parent) failed.
    #[error("{}: {source}", path.display())]
    Create {
        /// The folder.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The folder, or a folder it would be in, is a file.
    #[error(
        "{}: cannot be an output folder: {} is a file, not a folder (name a new or existing folder)",
        path.display(),
        file.display()
    )]
    NotADirectory {
        /// The output folder asked for.
        path: PathBuf,
        /// The file in the way (`path` itself or one of its parents).
        file: PathBuf,
    },
}

/// Create `dir` (and its parents) unless it exists, or fail naming it.
pub fn ensure_dir(dir: &Path) -> Result<(), DirError> {
    // a file (or a file among the parents) in the way: say so, not "File exists (os error 17)"
    if let Some(file) = dir.ancestors().find(|a| !a.as_os_str().is_empty() && a.exists() && !a.is_dir()) {
        return Err(DirError::NotADirectory { path: dir.to_path_buf(), file: file.to_path_buf() });
    }
    std::fs::create_dir_all(dir).map_err(|source| DirError::Create { path: dir.to_path_buf(), source })?;
    if !dir.is_dir() {
        return Err(DirError::NotADirectory { path: dir.to_path_buf(), file: dir.to_path_buf() });
    }
    Ok(())
}

/// A file written under a temporary name and renamed over `dest` by [`AtomicFile::commit`];
/// dropped without a commit, it removes the temporary file and leaves `dest` as it was.
#[derive(Debug)]
pub struct AtomicFile {
    dest: PathBuf,
    tmp: PathBuf,
    file: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Start writing `dest`.
    pub fn create(dest: &Path) -> std::io::Result<Self> {
        let name = dest.file_name().ok_or_else(|| std::io::Error::other("no file name"))?;
        let tmp = dest.with_file_name(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
        let file = File::create(&tmp)?;
        Ok(Self { dest: dest.to_path_buf(), tmp, file: Some(BufWriter::new(file)) })
    }

    /// The destination.
    pub fn path(&self) -> &Path {
        &self.dest
    }

    /// Flush, sync and rename over the destination; on failure the temporary file is
    /// removed and the destination left as it was.
    pub fn commit(mut self) -> std::io::Result<()> {
        let file = self.file.take().expect("not committed yet");
        let done = file
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&self.tmp, &self.dest));
        if done.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        done
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.as_mut().expect("not committed yet").write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().expect("not committed yet").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Write `path` atomically through a plain [`File`] (for writers that want one, like
/// Clarabel's `save_to_file`): `write` fills a temporary file, which is synced and renamed
/// over `path` when it succeeds and removed when it fails.
pub fn write_atomic_with(path: &Path, write: impl FnOnce(&mut File) -> std::io::Result<()>) -> std::io::Result<()> {
    let mut staged = AtomicFile::create(path)?;
    let file = staged.file.as_mut().expect("just created").get_mut();
    write(file)?;
    staged.commit()
}

/// Write `bytes` to `path` atomically ([`AtomicFile`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_is_replaced_whole_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("handforce-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.txt");
        write_atomic(&path, b"old").unwrap();
        {
            let mut f = AtomicFile::create(&path).unwrap();
            f.write_all(b"half of the new").unwrap();
            // dropped without commit: the old file stays, the temporary one goes
        }
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        write_atomic(&path, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn special_files_are_refused() {
        assert!(read_text(Path::new("/dev/zero")).is_err());
        assert!(read_text(Path::new("/")).is_err());
    }
}
