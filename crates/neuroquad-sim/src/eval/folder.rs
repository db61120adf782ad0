//! A folder written as a unit: a run's folder (`OUT/<scenario>/`), a comparison's
//! `OUT`, a sweep's or a merge's folder is either the complete, consistent set of files of one
//! run or the previous set untouched; never a new summary beside an older run's CSV or
//! figures, never half of either.
//!
//! # The rename dance
//!
//! 1. [`Staging::create`] first removes the leftovers of writers that died (hidden siblings
//!    `.NAME.PID-N.staging` and `.NAME.PID-N.replaced` whose process `PID` is gone), then makes a
//!    fresh hidden sibling `.NAME.PID-N.staging` of the target (same parent, so same file
//!    system) and every file of the new set is written there, each through the atomic writer
//!    ([`files`](crate::eval::files)), so each is synced.
//! 2. [`Staging::commit`] syncs the staging folder, then puts it in place:
//!    - no target yet: `rename(staging, target)`;
//!    - a target: on Linux one `renameat2(staging, target, RENAME_EXCHANGE)` swaps the two
//!      folders atomically (the old set ends under the staging name); elsewhere, or where
//!      the file system refuses an exchange, `rename(target, .NAME.PID-N.replaced)` then
//!      `rename(staging, target)`;
//!    - the old set is removed and the parent folder synced.
//!
//! What a crash leaves, at each point: before the swap, the old target untouched and a
//! staging folder (cleaned by the next writer of that name); after the exchange, the new target
//! and the old set under a staging name (cleaned likewise). Only the fallback has a window,
//! between its two renames, with no target: the old set is then `.NAME.PID-N.replaced`, and the
//! next [`Staging::create`] of that name renames it back before anything else, so the previous
//! set is never lost. A [`Staging`] dropped without a commit (an error, a panic) removes its
//! folder.

use crate::eval::files::FileError;
use std::ffi::OsString;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Suffix of a folder being written.
const STAGING: &str = "staging";
/// Suffix of a previous set moved aside by the fallback swap.
const REPLACED: &str = "replaced";

/// A folder being written; becomes `target` at [`Staging::commit`].
#[derive(Debug)]
pub struct Staging {
    target: PathBuf,
    dir: PathBuf,
    committed: bool,
}

fn err(action: &'static str, path: &Path, error: io::Error) -> FileError {
    FileError {
        action,
        path: path.to_path_buf(),
        error,
    }
}

fn parent_of(target: &Path) -> PathBuf {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `.NAME.PID-N.SUFFIX` beside `target`.
fn sibling(target: &Path, suffix: &str) -> Result<PathBuf, FileError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = target.file_name().ok_or_else(|| {
        err(
            "naming",
            target,
            io::Error::new(io::ErrorKind::InvalidInput, "the path has no folder name"),
        )
    })?;
    let mut s = OsString::from(".");
    s.push(name);
    s.push(format!(
        ".{}-{}.{suffix}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    Ok(parent_of(target).join(s))
}

/// The writer process and suffix of a leftover sibling of `name` (`.NAME.PID-N.SUFFIX`).
fn leftover(entry: &str, name: &str) -> Option<(u32, &'static str)> {
    let rest = entry
        .strip_prefix('.')?
        .strip_prefix(name)?
        .strip_prefix('.')?;
    let (id, suffix) = rest.rsplit_once('.')?;
    let suffix = [STAGING, REPLACED].into_iter().find(|s| *s == suffix)?;
    let (pid, n) = id.split_once('-')?;
    n.parse::<u64>().ok()?;
    Some((pid.parse().ok()?, suffix))
}

/// Whether process `pid` may still be writing (always true for this process).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        // Without a cheap liveness check, leave other processes' leftovers alone.
        true
    }
}

/// Remove what dead writers of `target` left beside it; put back a previous set that a crash
/// between the fallback's two renames left aside.
pub fn clean_leftovers(target: &Path) -> Result<(), FileError> {
    let parent = parent_of(target);
    let Some(name) = target.file_name().and_then(|n| n.to_str()) else {
        return Ok(());
    };
    let Ok(entries) = fs::read_dir(&parent) else {
        return Ok(());
    };
    let mut found: Vec<(PathBuf, &'static str)> = Vec::new();
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(file) = file.to_str() else { continue };
        if let Some((pid, suffix)) = leftover(file, name) {
            if !alive(pid) {
                found.push((e.path(), suffix));
            }
        }
    }
    for (path, suffix) in found {
        if suffix == REPLACED && !target.exists() {
            fs::rename(&path, target).map_err(|e| err("restoring", target, e))?;
        } else {
            fs::remove_dir_all(&path).map_err(|e| err("removing", &path, e))?;
        }
    }
    Ok(())
}

impl Staging {
    /// Start writing the folder `target` (its parent is created if need be).
    pub fn create(target: &Path) -> Result<Staging, FileError> {
        let parent = parent_of(target);
        fs::create_dir_all(&parent).map_err(|e| err("creating", &parent, e))?;
        clean_leftovers(target)?;
        let dir = sibling(target, STAGING)?;
        fs::create_dir(&dir).map_err(|e| err("creating", &dir, e))?;
        Ok(Staging {
            target: target.to_path_buf(),
            dir,
            committed: false,
        })
    }

    /// Where the files go until the commit.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The folder this becomes.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Put the new set in place of the old one (see the module documentation).
    pub fn commit(mut self) -> Result<PathBuf, FileError> {
        sync_dir(&self.dir)?;
        let old = if self.target.exists() {
            swap(&self.dir, &self.target)?
        } else {
            fs::rename(&self.dir, &self.target)
                .map_err(|e| err("renaming into", &self.target, e))?;
            None
        };
        self.committed = true;
        if let Some(old) = old {
            fs::remove_dir_all(&old).map_err(|e| err("removing", &old, e))?;
        }
        sync_dir(&parent_of(&self.target))?;
        Ok(self.target.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.dir);
        }
    }
}

/// Swap `staging` into `target`; returns where the old set now is.
fn swap(staging: &Path, target: &Path) -> Result<Option<PathBuf>, FileError> {
    if exchange(staging, target).is_ok() {
        return Ok(Some(staging.to_path_buf()));
    }
    let aside = sibling(target, REPLACED)?;
    fs::rename(target, &aside).map_err(|e| err("moving aside", target, e))?;
    fs::rename(staging, target).map_err(|e| err("renaming into", target, e))?;
    Ok(Some(aside))
}

/// Atomically exchange two paths (Linux `renameat2(RENAME_EXCHANGE)`).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let ca = CString::new(a.as_os_str().as_bytes())?;
    let cb = CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both are valid NUL-terminated paths; AT_FDCWD resolves them like `rename`.
    let r = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> io::Result<()> {
    Err(io::Error::new(io::ErrorKind::Unsupported, "no exchange"))
}

/// Sync a folder's entries to disk (a no-op where folders cannot be opened).
fn sync_dir(dir: &Path) -> Result<(), FileError> {
    match fs::File::open(dir) {
        Ok(f) => f.sync_all().or_else(|e| {
            // Some file systems refuse to sync a directory handle; the data is synced anyway.
            if e.kind() == io::ErrorKind::InvalidInput || e.raw_os_error() == Some(libc::EINVAL) {
                Ok(())
            } else {
                Err(err("syncing", dir, e))
            }
        }),
        Err(_) => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder, removed when the test ends (kept when it fails, to look at).
    struct Scratch(PathBuf);

    impl std::ops::Deref for Scratch {
        type Target = Path;
        fn deref(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            if !std::thread::panicking() {
                let _ = fs::remove_dir_all(&self.0);
            }
        }
    }

    fn scratch(name: &str) -> Scratch {
        let d =
            std::env::temp_dir().join(format!("neuroquad-folder-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_new_set_replaces_the_old_one_whole() {
        let d = scratch("replace");
        let target = d.join("run");
        let s = Staging::create(&target).unwrap();
        fs::write(s.dir().join("timeseries.csv"), "old").unwrap();
        fs::write(s.dir().join("fig.png"), "old").unwrap();
        assert!(!target.exists(), "visible before the commit");
        s.commit().unwrap();
        // A second run writes no CSV and no figure: nothing of the first may stay.
        let s = Staging::create(&target).unwrap();
        fs::write(s.dir().join("summary.json"), "new").unwrap();
        assert_eq!(names(&target), ["fig.png", "timeseries.csv"]);
        s.commit().unwrap();
        assert_eq!(names(&target), ["summary.json"]);
        assert_eq!(names(&d), ["run"], "no staging or old folder left");
        // Dropped without a commit: the previous set stays, the staging goes.
        let s = Staging::create(&target).unwrap();
        fs::write(s.dir().join("summary.json"), "newer").unwrap();
        drop(s);
        assert_eq!(
            fs::read_to_string(target.join("summary.json")).unwrap(),
            "new"
        );
        assert_eq!(names(&d), ["run"]);
    }

    #[test]
    fn leftovers_of_dead_writers_are_cleaned_and_an_aside_set_restored() {
        let d = scratch("leftovers");
        let target = d.join("run");
        // A dead writer (no such pid) left a staging folder, and a crash between the
        // fallback's two renames left the previous set aside with no target.
        let dead = u32::MAX - 7;
        fs::create_dir_all(d.join(format!(".run.{dead}-0.staging"))).unwrap();
        let aside = d.join(format!(".run.{dead}-1.replaced"));
        fs::create_dir_all(&aside).unwrap();
        fs::write(aside.join("summary.json"), "previous").unwrap();
        // Another name's leftovers are not ours to touch.
        fs::create_dir_all(d.join(format!(".other.{dead}-0.staging"))).unwrap();
        let s = Staging::create(&target).unwrap();
        assert_eq!(
            fs::read_to_string(target.join("summary.json")).unwrap(),
            "previous"
        );
        let staging = s.dir().file_name().unwrap().to_string_lossy().into_owned();
        let mut want = vec![format!(".other.{dead}-0.staging"), staging, "run".into()];
        want.sort();
        assert_eq!(names(&d), want);
        drop(s);
    }
}
