//! A folder written as a unit: a run's folder (`OUT/<scenario>/`), a comparison's `OUT`, a
//! sweep's or a merge's folder is either the complete, consistent set of files of one run or the
//! previous set untouched; never a new summary beside an older run's CSV or figures, never half
//! of either. And only a folder neuroquad wrote is ever replaced.
//!
//! # Whose folder it is
//!
//! Every folder neuroquad writes holds a marker file, [`MARKER`] (`.neuroquad`). A writer
//! replaces its target as a whole, so before anything is written [`check_target`] lets it do so
//! only when the target is
//!
//! - new (nothing at that path), or an empty folder;
//! - a folder holding the marker of the same [`Kind`]: the same kind of command wrote it, and
//!   writing it again (the same command run twice, a `--resume`, a frontier run again)
//!   replaces it, files added to it since included. The marker names what the folder holds
//!   (`kind = sweep`); a writer of one kind refuses a folder of another whatever the
//!   [`Replace`] (`compare --out` a sweep's folder would lose the sweep), and replaces a
//!   marker that names no kind (written before markers named one, or by a writer that gives
//!   none) only with [`Replace::Force`]. A writer that gives no kind ([`Staging::create`],
//!   [`Staging::create_with`], [`claim`]; every front end names its kind) takes any folder
//!   holding the marker;
//! - with [`Replace::Force`] (the CLI's `--force`), also a folder without the marker: one an
//!   earlier version of neuroquad wrote before it left markers.
//!
//! Refused whatever the [`Replace`], each a bad-input error naming the path and saying what
//! to give instead: a folder whose marker names another [`Kind`], an existing file, a
//! symbolic link (neither it nor what it points to is replaced), a path that names no folder of its own (`.`, `..`, `/`), the current folder or
//! any folder above it, the home folder or any folder above it, and a folder holding an input
//! of the same command ([`check_inputs`]: `merge s0 s1 --out s1`).
//!
//! The target is checked again at [`Staging::commit`]: one that became a user's folder or a
//! link while the files were computed is not replaced, and the new set stays in its staging
//! folder, which the error names. The leftovers of writers that died (below) are removed only
//! when they hold the marker or are empty, and a single file (`tune --out`, `bench --out`) is replaced only when it is a file
//! neuroquad writes ([`files::check_file_target`](crate::eval::files::check_file_target)).
//!
//! # The rename dance
//!
//! 1. [`Staging::create`] checks the target, removes the leftovers of writers that died (hidden
//!    siblings `.NAME.PID-N.staging` and `.NAME.PID-N.replaced` whose process `PID` is gone),
//!    then makes a fresh hidden sibling `.NAME.PID-N.staging` of the target (same parent, so
//!    same file system) holding the marker; every file of the new set is written there, each
//!    through the atomic writer ([`files`](crate::eval::files)), so each is synced.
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

use crate::eval::files::{write_atomic, FileError};
use crate::eval::EvalError;
use std::ffi::OsString;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Suffix of a folder being written.
const STAGING: &str = "staging";
/// Suffix of a previous set moved aside by the fallback swap.
const REPLACED: &str = "replaced";

/// The marker file in every folder neuroquad writes (see the module documentation).
pub const MARKER: &str = ".neuroquad";

/// The marker's text: what it is, for whoever finds it.
const MARKER_TEXT: &str = "This folder was written by neuroquad. \
neuroquad replaces it as a whole when the same kind of command writes here again; it replaces \
or removes only folders that hold this file or are empty.\n";

/// What a folder neuroquad writes holds, recorded in its [`MARKER`] (`kind = NAME`): a writer
/// that gives its kind replaces only a folder of the same kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// One run (`neuroquad run`, `reproduce`, a comparison's pair, Python `Result.write`).
    Run,
    /// A sweep's files (`neuroquad sweep`, `merge`, a frontier's point).
    Sweep,
    /// A comparison (`neuroquad compare`).
    Compare,
    /// A suite's score tables (`neuroquad suite`).
    Suite,
    /// A frontier (`neuroquad frontier`).
    Frontier,
}

impl Kind {
    /// Every kind, for reading a marker back.
    pub const ALL: [Kind; 5] = [
        Kind::Run,
        Kind::Sweep,
        Kind::Compare,
        Kind::Suite,
        Kind::Frontier,
    ];

    /// The name the marker records.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Run => "run",
            Kind::Sweep => "sweep",
            Kind::Compare => "compare",
            Kind::Suite => "suite",
            Kind::Frontier => "frontier",
        }
    }

    /// What such a folder is, for a refusal.
    fn described(self) -> &'static str {
        match self {
            Kind::Run => "a run's folder (written by `neuroquad run` or `reproduce`)",
            Kind::Sweep => "a sweep's folder (written by `neuroquad sweep` or `merge`)",
            Kind::Compare => "a comparison's folder (written by `neuroquad compare`)",
            Kind::Suite => "a suite's folder (written by `neuroquad suite`)",
            Kind::Frontier => "a frontier's folder (written by `neuroquad frontier`)",
        }
    }

    /// The marker's text for a folder of this kind.
    fn marker(kind: Option<Kind>) -> String {
        match kind {
            Some(k) => format!("{MARKER_TEXT}kind = {}\n", k.name()),
            None => MARKER_TEXT.to_string(),
        }
    }
}

/// What the marker of `dir` says: `None` without a marker, `Some(None)` for a marker that
/// names no kind (or one this version does not know).
fn marked_kind(dir: &Path) -> Option<Option<Kind>> {
    if !is_owned(dir) {
        return None;
    }
    let text = crate::eval::files::read_bounded(&dir.join(MARKER), 4096).unwrap_or_default();
    let text = String::from_utf8_lossy(&text);
    Some(text.lines().find_map(|l| {
        let name = l
            .strip_prefix("kind")?
            .trim_start()
            .strip_prefix('=')?
            .trim();
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }))
}

/// What a writer may replace besides a new path, an empty folder and a folder holding the
/// [`MARKER`] of its own kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Replace {
    /// Nothing else.
    #[default]
    Owned,
    /// Also a folder without the marker (the CLI's `--force`: one an earlier version wrote).
    Force,
}

impl Replace {
    /// [`Replace::Force`] when `force` (a front end's `--force`), else [`Replace::Owned`].
    pub fn forced(force: bool) -> Replace {
        if force {
            Replace::Force
        } else {
            Replace::Owned
        }
    }
}

/// A bad-input refusal of `path`, with what to do instead.
fn refuse(path: &Path, reason: impl Into<String>) -> EvalError {
    EvalError::input(path.display().to_string(), reason)
}

/// Whether `dir` holds the marker.
pub fn is_owned(dir: &Path) -> bool {
    fs::symlink_metadata(dir.join(MARKER)).is_ok_and(|m| m.is_file())
}

/// Up to three entry names of `dir` (to show in a refusal), and whether it has any.
fn some_entries(dir: &Path) -> Result<Vec<String>, FileError> {
    let entries = fs::read_dir(dir).map_err(|e| err("reading", dir, e))?;
    Ok(entries
        .flatten()
        .take(3)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect())
}

/// Whether `target` is `.`, `..` or `/` (or ends in `..`): a path that is not a folder of its own.
fn names_no_folder(target: &Path) -> bool {
    target.file_name().is_none()
}

/// Check that a writer may replace `target` as a whole (see the module documentation); a
/// refusal is an [`EvalError::Input`] naming the path.
pub fn check_target(target: &Path, replace: Replace) -> Result<(), EvalError> {
    check_target_of(target, None, replace)
}

/// [`check_target`] for a writer of `kind` (`None`: a writer that gives no kind, which
/// replaces any folder holding the marker): a folder whose marker names another kind is
/// refused whatever `replace` says, one whose marker names none is replaced only with
/// [`Replace::Force`].
pub fn check_target_of(
    target: &Path,
    kind: Option<Kind>,
    replace: Replace,
) -> Result<(), EvalError> {
    if target.as_os_str().is_empty() || names_no_folder(target) {
        return Err(refuse(
            target,
            "names no folder of its own (`.`, `..` or `/`): neuroquad replaces the folder it \
             writes as a whole; give a new folder, e.g. out/NAME",
        ));
    }
    const A_FILE: &str = "is a file, not a folder: neuroquad writes a folder here and replaces \
                          no file; give a new or empty folder";
    let meta = match fs::symlink_metadata(target) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => {
            // `run --out FILE` writes `FILE/<scenario>/`: a file above the target is the
            // user's argument, and bad input, not an I/O error.
            if let Some(file) = target
                .ancestors()
                .skip(1)
                .find(|a| fs::metadata(a).is_ok_and(|m| !m.is_dir()))
            {
                return Err(refuse(file, A_FILE));
            }
            return Err(err("inspecting", target, e).into());
        }
    };
    if meta.file_type().is_symlink() {
        return Err(refuse(
            target,
            "is a symbolic link: neuroquad replaces neither a link nor what it points to; give \
             a new or empty folder (or the folder it points to, if neuroquad wrote it)",
        ));
    }
    if !meta.is_dir() {
        return Err(refuse(target, A_FILE));
    }
    let canon = fs::canonicalize(target).map_err(|e| err("resolving", target, e))?;
    if canon.parent().is_none() {
        return Err(refuse(target, "is the root folder: give a new folder"));
    }
    if let Ok(cwd) = std::env::current_dir().and_then(fs::canonicalize) {
        if cwd.starts_with(&canon) {
            return Err(refuse(
                target,
                "is the current folder or a folder above it: neuroquad replaces the folder it \
                 writes as a whole; give a new folder, e.g. out/NAME",
            ));
        }
    }
    if let Some(home) = std::env::var_os("HOME").and_then(|h| fs::canonicalize(h).ok()) {
        if home.starts_with(&canon) {
            return Err(refuse(
                target,
                "is the home folder or a folder above it: give a new folder",
            ));
        }
    }
    match (marked_kind(target), kind) {
        (None, _) => {}
        (Some(_), None) => return Ok(()),
        (Some(Some(there)), Some(k)) if there == k => return Ok(()),
        (Some(Some(there)), Some(k)) => {
            return Err(refuse(
                target,
                format!(
                    "is {}, not {}: neuroquad replaces a folder only with one of the same kind \
                     (writing here would delete the files it holds); give a new or empty folder",
                    there.described(),
                    k.described(),
                ),
            ))
        }
        (Some(None), Some(k)) => {
            if replace == Replace::Force {
                return Ok(());
            }
            return Err(refuse(
                target,
                format!(
                    "holds a {MARKER} marker that does not say what the folder holds (an earlier \
                     version of neuroquad wrote it): it may not be {}. Give a new or empty \
                     folder, or add --force (the CLI) if it is one",
                    k.described()
                ),
            ));
        }
    }
    if replace == Replace::Force {
        return Ok(());
    }
    let entries = some_entries(target)?;
    if entries.is_empty() {
        return Ok(());
    }
    Err(refuse(
        target,
        format!(
            "holds files neuroquad did not write (no {MARKER} marker; `{}`...): neuroquad \
             replaces only folders it wrote. Give a new or empty folder; if neuroquad wrote this \
             one (a version that left no marker), add --force",
            entries.join("`, `")
        ),
    ))
}

/// Check that the folder `target` holds none of `inputs` (the files and folders the same
/// command reads): writing it would replace them.
pub fn check_inputs(target: &Path, inputs: &[PathBuf]) -> Result<(), EvalError> {
    let Ok(canon) = fs::canonicalize(target) else {
        // Nothing there yet: it holds nothing.
        return Ok(());
    };
    for input in inputs {
        if let Ok(i) = fs::canonicalize(input) {
            if i.starts_with(&canon) {
                return Err(refuse(
                    target,
                    format!(
                        "holds {}, an input of this command: writing it would replace its own \
                         input; give another folder",
                        input.display()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Everything a writer of `kind` checks of its output folder `target` before any work
/// ([`check_target_of`], then [`check_inputs`]): a front end calls it first, so a refused
/// output costs nothing.
pub fn check_output(
    target: &Path,
    kind: Kind,
    replace: Replace,
    inputs: &[PathBuf],
) -> Result<(), EvalError> {
    check_target_of(target, Some(kind), replace)?;
    check_inputs(target, inputs)
}

/// The command-line arguments among `args` that are files (a scenario or spec file, as
/// opposed to a built-in name): the inputs [`check_inputs`] guards.
pub fn file_inputs<'a>(args: impl IntoIterator<Item = &'a str>) -> Vec<PathBuf> {
    args.into_iter()
        .map(PathBuf::from)
        .filter(|p| p.is_file())
        .collect()
}

/// Make `dir` a folder of neuroquad's to write files into (not replaced as a whole: a
/// frontier's folder, whose points are sweep folders): [`check_target`], then the folder and
/// its marker are created if need be.
pub fn claim(dir: &Path, replace: Replace) -> Result<(), EvalError> {
    claim_as(dir, None, replace)
}

/// [`claim`] for a writer of `kind` ([`check_target_of`]); the marker then names the kind.
pub fn claim_as(dir: &Path, kind: Option<Kind>, replace: Replace) -> Result<(), EvalError> {
    check_target_of(dir, kind, replace)?;
    fs::create_dir_all(dir).map_err(|e| err("creating", dir, e))?;
    if kind.is_some() && marked_kind(dir) != Some(kind) || !is_owned(dir) {
        write_atomic(&dir.join(MARKER), Kind::marker(kind).as_bytes())?;
    }
    Ok(())
}

/// A folder being written; becomes `target` at [`Staging::commit`].
#[derive(Debug)]
pub struct Staging {
    target: PathBuf,
    dir: PathBuf,
    kind: Option<Kind>,
    replace: Replace,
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
pub(crate) fn alive(pid: u32) -> bool {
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
        } else if is_owned(&path) || some_entries(&path).is_ok_and(|e| e.is_empty()) {
            fs::remove_dir_all(&path).map_err(|e| err("removing", &path, e))?;
        }
    }
    Ok(())
}

impl Staging {
    /// Start writing the folder `target`, which must be new, empty or neuroquad's
    /// ([`check_target`] with [`Replace::Owned`]); its parent is created if need be.
    pub fn create(target: &Path) -> Result<Staging, EvalError> {
        Staging::create_with(target, Replace::Owned)
    }

    /// [`Staging::create`], replacing what `replace` allows.
    pub fn create_with(target: &Path, replace: Replace) -> Result<Staging, EvalError> {
        Staging::create_as(target, None, replace)
    }

    /// [`Staging::create_with`] for a folder of `kind` ([`check_target_of`]); its marker
    /// names the kind.
    pub fn create_as(
        target: &Path,
        kind: Option<Kind>,
        replace: Replace,
    ) -> Result<Staging, EvalError> {
        check_target_of(target, kind, replace)?;
        let parent = parent_of(target);
        fs::create_dir_all(&parent).map_err(|e| err("creating", &parent, e))?;
        clean_leftovers(target)?;
        let dir = sibling(target, STAGING)?;
        fs::create_dir(&dir).map_err(|e| err("creating", &dir, e))?;
        let staging = Staging {
            target: target.to_path_buf(),
            dir,
            kind,
            replace,
            committed: false,
        };
        write_atomic(&staging.dir.join(MARKER), Kind::marker(kind).as_bytes())?;
        Ok(staging)
    }

    /// Where the files go until the commit.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The folder this becomes.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Put the new set in place of the old one (see the module documentation). The target is
    /// checked again first: if it became something neuroquad may not replace while the files
    /// were computed (a user's folder, a link), nothing is replaced and the new set is kept in
    /// the staging folder, which the error names.
    pub fn commit(mut self) -> Result<PathBuf, FileError> {
        if let Err(e) = check_target_of(&self.target, self.kind, self.replace) {
            self.committed = true;
            return Err(err(
                "replacing",
                &self.target,
                io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!(
                        "it changed while the files were written ({e}); nothing was replaced, \
                         and the new files are in {}",
                        self.dir.display()
                    ),
                ),
            ));
        }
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
        assert_eq!(names(&target), [MARKER, "fig.png", "timeseries.csv"]);
        s.commit().unwrap();
        assert_eq!(names(&target), [MARKER, "summary.json"]);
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
    fn a_target_that_became_the_users_while_the_files_were_written_is_not_replaced() {
        let d = scratch("changed");
        let target = d.join("sweep");
        let s = Staging::create(&target).unwrap();
        fs::write(s.dir().join("sweep.csv"), "new").unwrap();
        let kept = s.dir().to_path_buf();
        // The user makes a folder of their own at that path meanwhile.
        fs::create_dir_all(&target).unwrap();
        fs::write(target.join("precious.txt"), "mine").unwrap();
        let e = s.commit().unwrap_err().to_string();
        assert!(
            e.contains("precious.txt") && e.contains(&*kept.to_string_lossy()),
            "{e}"
        );
        assert_eq!(
            fs::read_to_string(target.join("precious.txt")).unwrap(),
            "mine"
        );
        assert_eq!(fs::read_to_string(kept.join("sweep.csv")).unwrap(), "new");
        // A folder neuroquad wrote, still its own at the commit: replaced as before.
        let own = d.join("own");
        Staging::create(&own).unwrap().commit().unwrap();
        let s = Staging::create(&own).unwrap();
        fs::write(s.dir().join("sweep.csv"), "again").unwrap();
        s.commit().unwrap();
        assert_eq!(fs::read_to_string(own.join("sweep.csv")).unwrap(), "again");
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
