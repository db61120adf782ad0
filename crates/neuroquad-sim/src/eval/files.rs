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
//!
//! A process killed while writing leaves its temporary behind; the next writer of the same
//! target removes the temporaries of writers that are gone (their `PID` no longer runs), so
//! an interrupted figure does not stay as a 0-byte `.NAME.PID-N.partial.png`.
//!
//! A file named by the user on its own (`neuroquad tune --out FILE`, `bench --out FILE`) goes
//! through [`write_json_record`], which replaces an existing file only when it is a record of
//! the same kind (a JSON document with the same keys: a file neuroquad wrote), and never a
//! link, a folder or anything else (see [`folder`](crate::eval::folder) for folders).

use crate::eval::folder::{alive, Replace};
use crate::eval::EvalError;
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
    let folder = folder_of(target);
    remove_dead_temporaries(&folder, target);
    Ok(folder.join(tmp))
}

/// Remove the temporaries of `target` left in `folder` by writers that are gone.
fn remove_dead_temporaries(folder: &Path, target: &Path) {
    let (Some(stem), ext) = (
        target.file_stem().and_then(|s| s.to_str()),
        target.extension().and_then(|e| e.to_str()),
    ) else {
        return;
    };
    let Ok(entries) = fs::read_dir(folder) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        if let Some(pid) = temporary_writer(name, stem, ext) {
            if !alive(pid) && e.file_type().is_ok_and(|t| t.is_file()) {
                let _ = fs::remove_file(e.path());
            }
        }
    }
}

/// The writer process of `entry` when it is a temporary `.STEM.PID-N.partial[.EXT]`.
fn temporary_writer(entry: &str, stem: &str, ext: Option<&str>) -> Option<u32> {
    let mut rest = entry
        .strip_prefix('.')?
        .strip_prefix(stem)?
        .strip_prefix('.')?;
    if let Some(ext) = ext {
        rest = rest.strip_suffix(ext)?.strip_suffix('.')?;
    }
    let id = rest.strip_suffix(".partial")?;
    let (pid, n) = id.split_once('-')?;
    n.parse::<u64>().ok()?;
    pid.parse().ok()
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

/// Read the regular file `path`, of at most `max` bytes. Anything else is an error, and
/// nothing blocks or reads without end: a FIFO, a device (`/dev/zero`), a folder, or a file
/// longer than `max`.
pub fn read_bounded(path: &Path, max: u64) -> io::Result<Vec<u8>> {
    use std::io::Read;
    let f = open_regular(path)?;
    let len = f.metadata()?.len();
    if len > max {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{len} bytes, more than the {max} accepted"),
        ));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    f.take(max.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("more than the {max} bytes accepted (it grew while read)"),
        ));
    }
    Ok(bytes)
}

/// Most bytes of a scenario, sweep or frontier spec read: far more than any such file, and a
/// bound on a `/dev/zero` given as one.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// The text of the input file `path` (a scenario, a spec): [`read_bounded`] to
/// [`MAX_INPUT_BYTES`], so a FIFO, a device or a folder is an error, never a wait, and UTF-8.
pub fn read_input(path: &Path) -> io::Result<String> {
    String::from_utf8(read_bounded(path, MAX_INPUT_BYTES)?)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "not UTF-8 text"))
}

/// Open `path` for reading if it is a regular file (see [`read_bounded`]).
pub fn open_regular(path: &Path) -> io::Result<File> {
    let mut open = fs::OpenOptions::new();
    open.read(true);
    // Opening a FIFO for reading waits for a writer; non-blocking, it does not (and a regular
    // file reads the same either way).
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::custom_flags(&mut open, libc::O_NONBLOCK);
    let f = open.open(path)?;
    if !f.metadata()?.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a regular file (a folder, a pipe or a device)",
        ));
    }
    Ok(f)
}

/// Most bytes of an existing record read to recognise it.
const MAX_RECORD_BYTES: u64 = 256 << 20;

/// Whether two JSON documents are records of the same kind: objects with the same keys, or
/// arrays whose first elements are (an empty array is any array's kind).
fn same_kind(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(a), Value::Object(b)) => a.keys().eq(b.keys()),
        (Value::Array(a), Value::Array(b)) => match (a.first(), b.first()) {
            (Some(x), Some(y)) => same_kind(x, y),
            _ => true,
        },
        _ => false,
    }
}

/// Check that `path` may receive the JSON record `value`: nothing there, or (unless
/// `replace` is [`Replace::Force`]) a regular file holding a record of the same kind (with
/// `value` `None`, before the record exists: any JSON document). A refusal is an input error
/// naming the path.
pub fn check_file_target(
    path: &Path,
    value: Option<&serde_json::Value>,
    replace: Replace,
) -> Result<(), EvalError> {
    let refuse = |why: &str| EvalError::input(path.display().to_string(), why);
    let meta = match fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(FileError::new("inspecting", path, e).into()),
    };
    if meta.file_type().is_symlink() {
        return Err(refuse(
            "is a symbolic link: neuroquad replaces neither a link nor what it points to; give \
             a new file name",
        ));
    }
    if !meta.is_file() {
        return Err(refuse(
            "is not a regular file (a folder, a device, a pipe): give a new file name",
        ));
    }
    if replace == Replace::Force {
        return Ok(());
    }
    let mine = read_bounded(path, MAX_RECORD_BYTES)
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .is_some_and(|old| value.is_none_or(|v| same_kind(&old, v)));
    if mine {
        Ok(())
    } else {
        Err(refuse(
            "exists and is not a record neuroquad wrote here (not the same kind of JSON): \
             neuroquad replaces only its own files; give a new file name, or add --force if \
             neuroquad wrote it",
        ))
    }
}

/// [`check_file_target`] before the record exists, for a record whose top-level keys are `keys`
/// (in field order): a command that runs long (`tune`) refuses a JSON file of another kind
/// before it starts, not when it has finished.
pub fn check_record_target(path: &Path, keys: &[&str], replace: Replace) -> Result<(), EvalError> {
    let shape = serde_json::Value::Object(
        keys.iter()
            .map(|k| (k.to_string(), serde_json::Value::Null))
            .collect(),
    );
    check_file_target(path, Some(&shape), replace)
}

/// Write the JSON record `value` to `path`, atomically, after [`check_file_target`].
pub fn write_json_record<T: Serialize + ?Sized>(
    path: &Path,
    value: &T,
    replace: Replace,
) -> Result<(), EvalError> {
    let v = serde_json::to_value(value).expect("plain data serialises to JSON");
    check_file_target(path, Some(&v), replace)?;
    Ok(write_json(path, value)?)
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
    fn the_temporaries_of_killed_writers_go_with_the_next_write() {
        let d = scratch("dead");
        fs::create_dir_all(&d).unwrap();
        // A writer killed while drawing left an empty temporary; another target's and a
        // live writer's (this process) are not ours to remove.
        let dead = u32::MAX - 3;
        let left = d.join(format!(".fig.{dead}-0.partial.png"));
        let other = d.join(format!(".other.{dead}-0.partial.png"));
        let live = d.join(format!(".fig.{}-999.partial.png", std::process::id()));
        for p in [&left, &other, &live] {
            fs::write(p, b"").unwrap();
        }
        write_atomic_with(&d.join("fig.png"), |tmp| fs::write(tmp, b"png")).unwrap();
        assert!(!left.exists());
        assert!(other.exists() && live.exists());
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn only_regular_files_are_read_and_only_up_to_the_bound() {
        let d = scratch("bounded");
        fs::create_dir_all(&d).unwrap();
        fs::write(d.join("a"), b"12345").unwrap();
        assert_eq!(read_bounded(&d.join("a"), 5).unwrap(), b"12345");
        assert!(read_bounded(&d.join("a"), 4).is_err());
        assert!(read_bounded(&d, 1 << 20).is_err(), "a folder");
        #[cfg(unix)]
        assert!(
            read_bounded(Path::new("/dev/zero"), 1 << 20).is_err(),
            "a device"
        );
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn a_single_file_is_replaced_only_when_it_is_a_record_of_the_same_kind() {
        let d = scratch("record");
        fs::create_dir_all(&d).unwrap();
        let p = d.join("record.json");
        let rec = serde_json::json!({"spec": 1, "best": 2});
        write_json_record(&p, &rec, Replace::Owned).unwrap();
        write_json_record(&p, &rec, Replace::Owned).unwrap();
        fs::write(&p, "my notes").unwrap();
        let e = write_json_record(&p, &rec, Replace::Owned).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("record.json"), "{e}");
        assert_eq!(fs::read_to_string(&p).unwrap(), "my notes");
        fs::write(&p, "{\"other\": 1}").unwrap();
        assert!(write_json_record(&p, &rec, Replace::Owned).is_err());
        write_json_record(&p, &rec, Replace::Force).unwrap();
        #[cfg(unix)]
        {
            let link = d.join("link.json");
            std::os::unix::fs::symlink(&p, &link).unwrap();
            assert!(write_json_record(&link, &rec, Replace::Force).is_err());
        }
        assert!(
            write_json_record(&d, &rec, Replace::Force).is_err(),
            "a folder"
        );
        let _ = fs::remove_dir_all(&d);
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
