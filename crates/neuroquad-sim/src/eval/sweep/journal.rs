//! The durable journal of a sweep: every finished row is appended to a hidden file
//! beside the sweep's folder and synced to disk before the next is reported, so a `kill -9`
//! loses at most the runs in flight, and `neuroquad sweep ... --resume` flies only what is not
//! in the journal. The final files are written from the journal's rows plus the new ones by
//! the same [`write_results`](super::write_results): they equal an uninterrupted sweep's bytes
//! (rows are deterministic, and each number goes through JSON as its shortest round-trip text).
//!
//! # Format
//!
//! `OUT/../.NAME.journal`, one record a line: `CHECKSUM JSON\n`, `CHECKSUM` the FNV-1a 64 of the
//! JSON text in 16 hex digits. The first record is the header (the hash of the sweep's
//! definition and the shard), the others are rows. On reading, a last line that is torn (no
//! newline, a bad checksum, bad JSON: the process died while appending) is dropped and cut off
//! the file; a bad line before the last one means the file was damaged otherwise and is an
//! error. The journal is removed once the sweep's folder is committed.
//!
//! # One writer
//!
//! A sweep holds an exclusive lock (`flock`) on its journal from opening to the end, so a
//! second sweep into the same folder, `--resume` or not, is refused at once while the first
//! flies, and the advice to add `--resume` is given only when no sweep holds the lock.

use crate::eval::sweep::{Definition, Row, Shard};
use crate::eval::EvalError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// FNV-1a 64 of `bytes`: the checksum of journal records and of shard rows.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The hash of a sweep's definition (its JSON text): what identifies a sweep in its journal
/// and its shards.
pub fn definition_hash(def: &Definition) -> String {
    let text = serde_json::to_string(def).expect("a definition serialises");
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct Header {
    definition_hash: String,
    shard: Option<Shard>,
}

/// An open journal, appended to from the sweep's worker threads.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: Mutex<File>,
}

/// The journal of the sweep whose folder is `out`.
pub fn path_for(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    parent.join(format!(".{name}.journal"))
}

fn line(value: &impl Serialize) -> Vec<u8> {
    let json = serde_json::to_string(value).expect("journal records serialise");
    format!("{:016x} {json}\n", fnv1a64(json.as_bytes())).into_bytes()
}

/// One checked line: its JSON text, or `None` when torn or corrupt.
fn checked(line: &str) -> Option<&str> {
    let (sum, json) = line.split_once(' ')?;
    let sum = u64::from_str_radix(sum, 16).ok()?;
    (sum == fnv1a64(json.as_bytes())).then_some(json)
}

/// Take the exclusive lock of the journal `f` without waiting; `false` when another open
/// journal (another sweep, in this process or another) holds it.
#[cfg(unix)]
fn try_lock(f: &File) -> io::Result<bool> {
    use std::os::unix::io::AsRawFd;
    // SAFETY: a valid open file descriptor; flock has no other precondition.
    if unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0 {
        return Ok(true);
    }
    let e = io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

#[cfg(not(unix))]
fn try_lock(_: &File) -> io::Result<bool> {
    Ok(true)
}

/// Whether `f` is still the file at `path` (a finishing sweep removes its journal: a lock
/// taken on the removed file guards nothing).
fn still_at(f: &File, path: &Path) -> io::Result<bool> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let (a, b) = (f.metadata()?, fs::metadata(path));
        Ok(b.is_ok_and(|b| a.dev() == b.dev() && a.ino() == b.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = (f, path);
        Ok(true)
    }
}

/// Most bytes of a journal's header line read to learn its shard.
const MAX_HEADER_BYTES: u64 = 1 << 12;

/// The shard recorded for the sweep `def` beside or in `out`: in the header of its journal
/// (an interrupted shard) or in `out/shard.json` (a finished one), when either belongs to
/// `def`. How `--shard auto` knows a task resubmitted on its own.
pub fn recorded_shard(out: &Path, def: &Definition) -> Option<Shard> {
    let hash = definition_hash(def);
    let from_journal = (|| {
        use std::io::Read;
        let mut first = Vec::new();
        crate::eval::files::open_regular(&path_for(out))
            .ok()?
            .take(MAX_HEADER_BYTES)
            .read_to_end(&mut first)
            .ok()?;
        let end = first.iter().position(|b| *b == b'\n')?;
        let h: Header =
            serde_json::from_str(checked(std::str::from_utf8(&first[..end]).ok()?)?).ok()?;
        (h.definition_hash == hash).then_some(h.shard).flatten()
    })();
    from_journal.or_else(|| {
        let bytes = crate::eval::files::read_bounded(
            &out.join("shard.json"),
            crate::eval::sweep::merge::MAX_SHARD_JSON_BYTES,
        )
        .ok()?;
        let f: crate::eval::sweep::ShardFile = serde_json::from_slice(&bytes).ok()?;
        (f.definition_hash == hash && f.shard < f.shards).then_some(Shard {
            index: f.shard,
            count: f.shards,
        })
    })
}

impl Journal {
    /// Open the journal of the sweep `def` (shard `shard`) written to `out`, holding its
    /// exclusive lock while the sweep flies: a second sweep into the same folder is refused
    /// while the first runs. With `resume`, the rows of an earlier, interrupted flight of the
    /// same sweep are returned (none if there is no journal); without it an existing journal
    /// is refused, so interrupted work is never thrown away silently.
    pub fn open(
        out: &Path,
        def: &Definition,
        shard: Option<Shard>,
        resume: bool,
    ) -> Result<(Journal, Vec<Row>), EvalError> {
        let path = path_for(out);
        let io_err = |e: io::Error| {
            EvalError::File(crate::eval::files::FileError {
                action: "opening",
                path: path.clone(),
                error: e,
            })
        };
        if let Some(p) = path.parent() {
            fs::create_dir_all(p).map_err(io_err)?;
        }
        let header = Header {
            definition_hash: definition_hash(def),
            shard,
        };
        let key = format!("journal {}", path.display());
        let file = loop {
            let f = OpenOptions::new()
                .read(true)
                .append(true)
                .create(true)
                .open(&path)
                .map_err(io_err)?;
            if !try_lock(&f).map_err(io_err)? {
                return Err(EvalError::input(
                    &key,
                    format!(
                        "another sweep is flying into {} now (it holds this journal's lock): \
                         wait for it to end; a second one would fly the same runs",
                        out.display()
                    ),
                ));
            }
            if still_at(&f, &path).map_err(io_err)? {
                break f;
            }
        };
        let mut rows = Vec::new();
        if file.metadata().map_err(io_err)?.len() > 0 {
            if !resume {
                return Err(EvalError::input(
                    key,
                    "an interrupted sweep left this journal (no sweep is flying into it now): \
                     add --resume to continue it; only the runs it lacks are flown",
                ));
            }
            let text = fs::read(&path).map_err(io_err)?;
            let (kept, records) = read_records(&text).map_err(|r| EvalError::input(&key, r))?;
            let mut records = records.into_iter();
            if let Some(h) = records.next() {
                let h: Header = serde_json::from_str(h)
                    .map_err(|e| EvalError::input(&key, format!("header: {e}")))?;
                if h != header {
                    let theirs = h.shard.map_or("the whole sweep".to_string(), |s| {
                        format!("shard {}/{}", s.index, s.count)
                    });
                    return Err(EvalError::input(
                        &key,
                        format!(
                            "it holds the rows of another sweep ({theirs} of a sweep whose \
                             definition hash is {}; this one is {}): to continue it, give that \
                             sweep's arguments{}; to fly this one, give another --out",
                            h.definition_hash,
                            header.definition_hash,
                            h.shard.map_or(String::new(), |s| format!(
                                " and --shard {}/{}",
                                s.index, s.count
                            )),
                        ),
                    ));
                }
            }
            let mut seen = BTreeSet::new();
            for r in records {
                let row: Row = serde_json::from_str(r)
                    .map_err(|e| EvalError::input(&key, format!("row: {e}")))?;
                if row.index >= def.runs || !def.controllers.contains(&row.controller) {
                    return Err(EvalError::input(&key, "a row does not belong to the sweep"));
                }
                if seen.insert((row.index, row.controller.clone())) {
                    rows.push(row);
                }
            }
            // Cut a torn last line off, so appends start on a record boundary.
            file.set_len(kept as u64).map_err(io_err)?;
            file.sync_all().map_err(io_err)?;
        }
        let mut file = file;
        if file.metadata().map_err(io_err)?.len() == 0 {
            file.write_all(&line(&header)).map_err(io_err)?;
            file.sync_all().map_err(io_err)?;
        }
        Ok((
            Journal {
                path,
                file: Mutex::new(file),
            },
            rows,
        ))
    }

    /// Append a finished row and sync it to disk.
    pub fn append(&self, row: &Row) -> io::Result<()> {
        let bytes = line(row);
        let mut f = self
            .file
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        f.write_all(&bytes)?;
        f.sync_data()
    }

    /// Where the journal is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The sweep's files are committed: remove the journal (then let go of its lock).
    pub fn finish(self) -> io::Result<()> {
        let done = fs::remove_file(&self.path);
        drop(self.file);
        done
    }
}

/// The checked records of a journal's bytes and the length of the part kept (a torn last line
/// is dropped); an error for damage anywhere else.
fn read_records(bytes: &[u8]) -> Result<(usize, Vec<&str>), String> {
    let mut out = Vec::new();
    let mut pos = 0;
    while pos < bytes.len() {
        let end = bytes[pos..].iter().position(|b| *b == b'\n');
        let (text, next, complete) = match end {
            Some(e) => (&bytes[pos..pos + e], pos + e + 1, true),
            None => (&bytes[pos..], bytes.len(), false),
        };
        let ok = complete
            .then(|| std::str::from_utf8(text).ok())
            .flatten()
            .and_then(checked);
        match ok {
            Some(json) => out.push(json),
            None if next == bytes.len() => return Ok((pos, out)),
            None => {
                return Err(format!(
                    "record at byte {pos} is damaged (a bad checksum before the last line): \
                     the file was changed by something else than a sweep"
                ))
            }
        }
        pos = next;
    }
    Ok((pos, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> crate::eval::sweep::Plan {
        crate::eval::sweep::Plan::new(&crate::eval::sweep::SweepSpec {
            scenario: Some("circle_wind".into()),
            runs: Some(3),
            ..Default::default()
        })
        .unwrap()
    }

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("neuroquad-journal-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_second_writer_is_refused_while_the_first_holds_the_journal() {
        let d = scratch("lock");
        let out = d.join("sweep");
        let plan = plan();
        let def = plan.definition();
        let (first, _) = Journal::open(&out, def, None, false).unwrap();
        // `--resume` or not, the second open is refused at once (flock locks are per open
        // file, so this holds within one process too), and is not told to add --resume.
        for resume in [false, true] {
            let e = Journal::open(&out, def, None, resume)
                .unwrap_err()
                .to_string();
            assert!(e.contains("another sweep is flying"), "{e}");
            assert!(!e.contains("add --resume") && !e.contains("delete"), "{e}");
        }
        drop(first);
        // The first one gone (killed): the journal is left, and the advice is --resume.
        let e = Journal::open(&out, def, None, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("add --resume") && !e.contains("delete"), "{e}");
        let (again, rows) = Journal::open(&out, def, None, true).unwrap();
        assert!(rows.is_empty());
        again.finish().unwrap();
        assert!(!path_for(&out).exists());
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn the_shard_of_an_interrupted_task_is_read_from_its_journal() {
        let d = scratch("recorded");
        let out = d.join("shard-1");
        let plan = plan();
        let def = plan.definition();
        assert_eq!(recorded_shard(&out, def), None);
        let shard = Shard { index: 1, count: 4 };
        let (j, _) = Journal::open(&out, def, Some(shard), false).unwrap();
        drop(j);
        assert_eq!(recorded_shard(&out, def), Some(shard));
        // `sbatch --array=1`: the only task of its array, shard 1/4 all the same.
        let alone = |k: &str| match k {
            "SLURM_ARRAY_TASK_ID" | "SLURM_ARRAY_TASK_MIN" | "SLURM_ARRAY_TASK_MAX" => {
                Some("1".into())
            }
            "SLURM_ARRAY_TASK_COUNT" => Some("1".into()),
            _ => None,
        };
        let (got, note) = crate::eval::sweep::scheduler::shard_for(&alone, &out, def).unwrap();
        assert_eq!(got, shard);
        assert!(note.is_some());
        // The journal's rows, on resume, are then those of that shard.
        assert!(Journal::open(&out, def, Some(shard), true).is_ok());
        // Another sweep's journal records nothing for this one.
        let other = crate::eval::sweep::Plan::new(&crate::eval::sweep::SweepSpec {
            scenario: Some("circle_wind".into()),
            runs: Some(4),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(recorded_shard(&out, other.definition()), None);
        let e = Journal::open(&out, other.definition(), Some(shard), true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--shard 1/4") && !e.contains("delete"), "{e}");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn a_torn_last_line_is_dropped_and_damage_elsewhere_refused() {
        let a = line(&serde_json::json!({"a": 1}));
        let b = line(&serde_json::json!({"b": 2.5}));
        let mut bytes = [a.clone(), b.clone()].concat();
        assert_eq!(
            read_records(&bytes).unwrap(),
            (bytes.len(), vec![r#"{"a":1}"#, r#"{"b":2.5}"#])
        );
        // Torn: the last line cut mid-record (no newline), or complete with a wrong checksum.
        for cut in [1, 5, b.len() - 1] {
            let torn = &bytes[..a.len() + cut];
            assert_eq!(read_records(torn).unwrap(), (a.len(), vec![r#"{"a":1}"#]));
        }
        let n = bytes.len();
        bytes[n - 3] = b'9';
        assert_eq!(read_records(&bytes).unwrap().0, a.len());
        // A damaged record followed by a good one is not a torn append.
        let mut bad = [a.clone(), b.clone()].concat();
        bad[20] ^= 1;
        assert!(read_records(&bad).is_err());
    }
}
