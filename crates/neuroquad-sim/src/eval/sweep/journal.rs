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

impl Journal {
    /// Open the journal of the sweep `def` (shard `shard`) written to `out`. With `resume`, the
    /// rows of an earlier, interrupted flight of the same sweep are returned (none if there is
    /// no journal); without it an existing journal is refused, so interrupted work is never
    /// thrown away silently.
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
        let mut rows = Vec::new();
        if path.exists() {
            if !resume {
                return Err(EvalError::input(
                    key,
                    "an interrupted sweep left this journal: add --resume to continue it \
                     (only the runs it lacks are flown), or delete it to start again",
                ));
            }
            let text = fs::read(&path).map_err(io_err)?;
            let (kept, records) = read_records(&text).map_err(|r| EvalError::input(&key, r))?;
            let mut records = records.into_iter();
            if let Some(h) = records.next() {
                let h: Header = serde_json::from_str(h)
                    .map_err(|e| EvalError::input(&key, format!("header: {e}")))?;
                if h != header {
                    return Err(EvalError::input(
                        &key,
                        "it belongs to another sweep (its definition or shard differs): \
                         delete it, or give the sweep it was written for",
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
            let f = OpenOptions::new().write(true).open(&path).map_err(io_err)?;
            f.set_len(kept as u64).map_err(io_err)?;
            f.sync_all().map_err(io_err)?;
        }
        let mut file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(io_err)?;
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

    /// The sweep's files are committed: remove the journal.
    pub fn finish(self) -> io::Result<()> {
        drop(self.file);
        fs::remove_file(&self.path)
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
