//! The workspace's one atomic writer (an interrupted run never leaves a truncated file
//! that looks whole; `docs/src/design/metrics.md`). Every file is written to a hidden temporary
//! beside its target, `.NAME.PID-N.partial[.EXT]`, flushed and synced to disk, then renamed over
//! the target; on any failure the temporary is removed. The process id and a counter keep parallel
//! writers (sweep threads, two processes) from sharing a temporary; the rename is atomic on one
//! file system.
//!
//! Three ways in, one mechanism:
//! - [`AtomicFile`]: a buffered [`Write`] for files produced as a stream (`timeseries.csv`,
//!   written row by row while the run flies); [`AtomicFile::commit`] puts it in place.
//! - [`write_atomic`] / [`write_json`]: a file whose bytes are at hand.
//! - [`write_atomic_with`]: a file that a library writes by path (plotters' PNG and SVG
//!   backends); the temporary keeps the target's extension, because plotters picks the encoder
//!   from it.

use serde::Serialize;
use std::ffi::OsString;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

/// A file that could not be written; names the file and what was being done.
#[derive(Debug, Error)]
#[error("{action} {}: {error}", path.display())]
pub struct FileError {
    /// What failed: `creating`, `writing`, `syncing`, `renaming into`, ...
    pub action: &'static str,
    /// The file (or folder) concerned.
    pub path: PathBuf,
    /// The I/O error.
    pub error: io::Error,
}

impl FileError {
    fn new(action: &'static str, path: &Path, error: io::Error) -> Self {
        FileError {
            action,
            path: path.to_path_buf(),
            error,
        }
    }
}

/// Size of the write buffer of streamed files.
const BUFFER_BYTES: usize = 1 << 18;

/// The hidden temporary for `target`, with `target`'s extension kept last.
fn temporary_for(target: &Path) -> Result<PathBuf, FileError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = target.file_name().ok_or_else(|| {
        FileError::new(
            "naming",
            target,
            io::Error::new(io::ErrorKind::InvalidInput, "the path has no file name"),
        )
    })?;
    let stem = target.file_stem().unwrap_or(name);
    let mut tmp = OsString::from(".");
    tmp.push(stem);
    tmp.push(format!(
        ".{}-{}.partial",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    if let Some(ext) = target.extension() {
        tmp.push(".");
        tmp.push(ext);
    }
    Ok(folder_of(target).join(tmp))
}

fn folder_of(target: &Path) -> PathBuf {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn create_folder(target: &Path) -> Result<(), FileError> {
    let dir = folder_of(target);
    fs::create_dir_all(&dir).map_err(|e| FileError::new("creating", &dir, e))
}

/// Sync the finished temporary `tmp` and rename it over `target`.
fn sync_and_rename(file: &File, tmp: &Path, target: &Path) -> Result<(), FileError> {
    file.sync_all()
        .map_err(|e| FileError::new("syncing", tmp, e))?;
    fs::rename(tmp, target).map_err(|e| FileError::new("renaming into", target, e))
}

/// A file being written: its bytes go to a hidden temporary until [`commit`](Self::commit).
/// Dropped without a commit (an error, a panic), it removes the temporary.
pub struct AtomicFile {
    target: PathBuf,
    tmp: PathBuf,
    file: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Start writing `target` (its folder is created if need be).
    pub fn create(target: &Path) -> Result<AtomicFile, FileError> {
        create_folder(target)?;
        let tmp = temporary_for(target)?;
        let file = File::create(&tmp).map_err(|e| FileError::new("creating", &tmp, e))?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            tmp,
            file: Some(BufWriter::with_capacity(BUFFER_BYTES, file)),
        })
    }

    /// The file this will become.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flush, sync and rename the file into place.
    pub fn commit(mut self) -> Result<(), FileError> {
        let file = self.file.take().expect("present until commit or drop");
        let file = file
            .into_inner()
            .map_err(|e| FileError::new("writing", &self.tmp, e.into_error()))?;
        let done = sync_and_rename(&file, &self.tmp, &self.target);
        if done.is_err() {
            let _ = fs::remove_file(&self.tmp);
        }
        done
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.as_mut().expect("present until commit").write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.file
            .as_mut()
            .expect("present until commit")
            .write_all(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.as_mut().expect("present until commit").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

impl std::fmt::Debug for AtomicFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AtomicFile")
            .field("target", &self.target)
            .finish_non_exhaustive()
    }
}

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)
        .map_err(|e| FileError::new("writing", &f.tmp, e))?;
    f.commit()
}

/// The pretty JSON text every JSON file here uses (two-space indent, a final newline). NaN and
/// infinities become `null`.
pub fn json_text<T: Serialize + ?Sized>(value: &T) -> String {
    let mut text = serde_json::to_string_pretty(value).expect("plain data serialises to JSON");
    text.push('\n');
    text
}

/// Serialise `value` as pretty JSON into `path`, atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), FileError> {
    write_atomic(path, json_text(value).as_bytes())
}

/// Let `render` write `path`'s content to the temporary path it is given (which ends in
/// `path`'s extension), then sync it and rename it into place. `render` must have closed the
/// file when it returns.
pub fn write_atomic_with(
    path: &Path,
    render: impl FnOnce(&Path) -> io::Result<()>,
) -> Result<(), FileError> {
    create_folder(path)?;
    let tmp = temporary_for(path)?;
    let done = render(&tmp)
        .map_err(|e| FileError::new("writing", path, e))
        .and_then(|()| {
            let file = File::open(&tmp).map_err(|e| FileError::new("reopening", &tmp, e))?;
            sync_and_rename(&file, &tmp, path)
        });
    if done.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    done
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("neuroquad-files-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    fn partials(dir: &Path) -> usize {
        fs::read_dir(dir)
            .map(|r| {
                r.filter(|e| {
                    e.as_ref()
                        .map(|e| e.file_name().to_string_lossy().contains(".partial"))
                        .unwrap_or(false)
                })
                .count()
            })
            .unwrap_or(0)
    }

    #[test]
    fn a_streamed_file_appears_only_when_committed() {
        let d = scratch("stream");
        let target = d.join("a/b.csv");
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"x,y\n1,2\n").unwrap();
        assert!(!target.exists(), "visible before commit");
        assert_eq!(partials(&d.join("a")), 1);
        f.commit().unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"x,y\n1,2\n");
        assert_eq!(partials(&d.join("a")), 0);
        // Dropped without a commit: nothing appears, nothing is left.
        let mut g = AtomicFile::create(&d.join("a/c.csv")).unwrap();
        g.write_all(b"half").unwrap();
        drop(g);
        assert!(!d.join("a/c.csv").exists());
        assert_eq!(partials(&d.join("a")), 0);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn temporaries_keep_the_extension_and_failures_leave_nothing() {
        let d = scratch("with");
        let target = d.join("fig.png");
        write_atomic_with(&target, |tmp| {
            assert!(tmp.extension().is_some_and(|e| e == "png"), "{tmp:?}");
            fs::write(tmp, b"png")
        })
        .unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"png");
        let e = write_atomic_with(&d.join("bad.png"), |tmp| {
            fs::write(tmp, b"half")?;
            Err(io::Error::other("drawing failed"))
        })
        .unwrap_err();
        assert!(e.to_string().contains("bad.png"), "{e}");
        // A folder where the file should go makes the rename fail.
        fs::create_dir_all(d.join("taken.json/x")).unwrap();
        assert!(write_json(&d.join("taken.json"), &[1.0, f64::NAN]).is_err());
        assert_eq!(partials(&d), 0);
        write_json(&d.join("v.json"), &[1.0, f64::NAN]).unwrap();
        assert_eq!(
            fs::read_to_string(d.join("v.json")).unwrap(),
            "[\n  1.0,\n  null\n]\n"
        );
        let _ = fs::remove_dir_all(&d);
    }
}
