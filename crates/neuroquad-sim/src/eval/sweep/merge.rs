//! Joining shards: [`read_shards`] reads the folders written by sharded sweeps and refuses
//! anything that would not give the files one machine would have written (shards of different
//! sweeps, a sweep split two ways, a missing or repeated shard, rows missing, repeated or
//! foreign). The joined rows then go through [`write_results`] like any
//! sweep's.
//!
//! Everything read is untrusted: only regular files are read, each up to a bound
//! ([`read_bounded`]: a FIFO or `/dev/zero` given as a shard's file is refused, not waited on
//! or read without end; `sweep.csv` up to [`MAX_ROW_BYTES`] per row its `shard.json` lists),
//! `shard.json` is parsed strictly (unknown keys refused), its
//! definition is checked (bounded counts, well-formed ranges, this build's metric columns) and
//! must match its `definition_hash`, its indices must be exactly its shard's, the number of
//! shards must equal the folders given (so nothing is allocated from a count in a file), and
//! every row of `sweep.csv` must parse strictly (`completed` is `true` or `false`, every field
//! present), match its checksum in `shard.json` (an edited metric or a row cut mid-field is
//! caught), carry its run's seed and sampled values, and belong to its shard. Every refusal is
//! an input error (exit 2) naming the file.

use crate::controllers::NAMES;
use crate::eval::files::{read_bounded, write_json};
use crate::eval::folder::{check_inputs, Kind, Replace, Staging};
use crate::eval::sweep::journal::definition_hash;
use crate::eval::sweep::plan::{uniform, MAX_RUNS};
use crate::eval::sweep::{
    from_csv, row_checksum, run_seed, write_results, Definition, Row, Shard, ShardFile, Vary,
};
use crate::eval::table;
use crate::eval::EvalError;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// What a set of shard folders holds, checked.
#[derive(Debug)]
pub struct Merged {
    /// The sweep's definition.
    pub definition: Definition,
    /// Every row of the sweep, in the folders' order (sorted when written).
    pub rows: Vec<Row>,
    /// Each shard's `timing.json` (`null` when missing or unreadable), in the folders' order.
    pub timings: Vec<serde_json::Value>,
    /// The number of shards.
    pub shards: usize,
    /// The shard folders read (a merge never writes over them).
    pub dirs: Vec<PathBuf>,
}

impl Merged {
    /// Stage `sweep.csv` and `sweep.json` of the whole sweep (byte-identical to an unsharded
    /// sweep's) and `timing.json` with each shard's timing, for the folder `out`; the caller
    /// draws any figures into [`Staging::dir`] and commits. `out` must be new, empty or a
    /// folder neuroquad wrote (or what `replace` allows), and hold none of the shards.
    pub fn write(&mut self, out: &Path, replace: Replace) -> Result<Staging, EvalError> {
        check_inputs(out, &self.dirs)?;
        let staging = Staging::create_as(out, Some(Kind::Sweep), replace)?;
        write_results(staging.dir(), &self.definition, &mut self.rows)?;
        write_json(
            &staging.dir().join("timing.json"),
            &serde_json::json!({ "shards": self.timings }),
        )?;
        Ok(staging)
    }
}

/// The first top-level field in which two definitions differ (for the error message).
fn first_difference(a: &Definition, b: &Definition) -> String {
    let (a, b) = (
        serde_json::to_value(a).unwrap_or_default(),
        serde_json::to_value(b).unwrap_or_default(),
    );
    if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
        for (k, v) in a {
            if b.get(k) != Some(v) {
                return k.clone();
            }
        }
    }
    "definition".into()
}

fn bad(dir: &Path, reason: String) -> EvalError {
    EvalError::input(dir.display().to_string(), reason)
}

/// Most shards a merge accepts (each is a folder given on the command line).
pub const MAX_SHARDS: usize = 100_000;

/// Longest `shard.json` read (a checksum per row: 10 million runs of six controllers fit).
pub const MAX_SHARD_JSON_BYTES: u64 = 2 << 30;

/// Longest `sweep.csv` line accepted, bytes (a row of every metric, a long error text).
pub const MAX_ROW_BYTES: u64 = 1 << 16;

/// Longest `timing.json` read.
const MAX_TIMING_BYTES: u64 = 1 << 20;

/// Check a definition read from a file before anything is computed from it: the counts are
/// bounded, the lists well formed, the metric columns those this build writes.
fn check_definition(p: &Path, def: &Definition) -> Result<(), EvalError> {
    let bad = |r: String| bad(p, format!("definition: {r}"));
    if def.runs == 0 || def.runs > MAX_RUNS {
        return Err(bad(format!("runs = {} (1..={MAX_RUNS})", def.runs)));
    }
    if def.controllers.is_empty() {
        return Err(bad("no controllers".into()));
    }
    let mut seen = BTreeSet::new();
    for c in &def.controllers {
        if !NAMES.contains(&c.as_str()) || !seen.insert(c) {
            return Err(bad(format!("controller `{c}` is unknown or repeated")));
        }
    }
    let mut keys = BTreeSet::new();
    for v in &def.vary {
        if !keys.insert(v.key()) {
            return Err(bad(format!("`{}` is varied twice", v.key())));
        }
        let ok = match v {
            Vary::Uniform { lo, hi, .. } => lo.is_finite() && hi.is_finite() && lo <= hi,
            Vary::List { values, .. } => !values.is_empty() && values.iter().all(|x| x.is_finite()),
        };
        if !ok {
            return Err(bad(format!(
                "the range of `{}` is empty or not finite",
                v.key()
            )));
        }
    }
    // The same table the shard was written with: the phases' and laps' columns included.
    if table::shape_of(&def.metrics).is_none() {
        return Err(bad(
            "its metric columns are not those this build writes (a shard of another version?)"
                .into(),
        ));
    }
    Ok(())
}

/// Read one shard folder's `shard.json`, checked on its own.
fn read_shard_file(d: &Path) -> Result<ShardFile, EvalError> {
    let p = d.join("shard.json");
    let text = read_bounded(&p, MAX_SHARD_JSON_BYTES).map_err(|e| {
        bad(
            &p,
            format!(
                "{e} (is {} a folder written by a sharded sweep, `--shard I/N`?)",
                d.display()
            ),
        )
    })?;
    let s: ShardFile = serde_json::from_slice(&text).map_err(|e| bad(&p, e.to_string()))?;
    check_definition(&p, &s.definition)?;
    if s.definition_hash != definition_hash(&s.definition) {
        return Err(bad(
            &p,
            "definition_hash does not match its definition (the file was edited)".into(),
        ));
    }
    if s.shards == 0 || s.shards > MAX_SHARDS || s.shard >= s.shards {
        return Err(bad(
            &p,
            format!(
                "shard {}/{} does not exist (0 <= shard < shards <= {MAX_SHARDS})",
                s.shard, s.shards
            ),
        ));
    }
    let want = Shard {
        index: s.shard,
        count: s.shards,
    }
    .indices(s.definition.runs);
    if s.indices != want {
        return Err(bad(
            &p,
            format!(
                "indices are not those of shard {}/{} of {} runs",
                s.shard, s.shards, s.definition.runs
            ),
        ));
    }
    if s.rows != s.row_checksums.len() || s.rows != want.len() * s.definition.controllers.len() {
        return Err(bad(
            &p,
            format!(
                "rows = {} with {} checksums, for {} runs x {} controllers",
                s.rows,
                s.row_checksums.len(),
                want.len(),
                s.definition.controllers.len()
            ),
        ));
    }
    Ok(s)
}

/// Check every row of one shard: its checksum, and that it is the run the definition says
/// (seed, sampled values, a controller of the sweep, an index of this shard).
fn check_rows(p: &Path, s: &ShardFile, rows: &[Row]) -> Result<(), EvalError> {
    if rows.len() != s.rows {
        return Err(bad(
            p,
            format!("{} rows, shard.json says {}", rows.len(), s.rows),
        ));
    }
    let def = &s.definition;
    let mine: BTreeSet<usize> = s.indices.iter().copied().collect();
    for (k, (r, sum)) in rows.iter().zip(&s.row_checksums).enumerate() {
        let at = |what: String| bad(p, format!("row {}: {what}", k + 1));
        if row_checksum(r) != *sum {
            return Err(at(
                "its checksum does not match shard.json (the row was edited or cut)".into(),
            ));
        }
        if !mine.contains(&r.index) || !def.controllers.contains(&r.controller) {
            return Err(at(format!(
                "run {} / {} does not belong to shard {}/{}",
                r.index, r.controller, s.shard, s.shards
            )));
        }
        let seed = run_seed(def.seed, r.index);
        if r.seed != seed {
            return Err(at(format!(
                "seed {} is not run {}'s ({seed})",
                r.seed, r.index
            )));
        }
        let values: Vec<f64> = (0..def.vary.len())
            .map(|j| def.vary[j].pick(uniform(seed, j)))
            .collect();
        if r.values != values {
            return Err(at(format!("the sampled values are not run {}'s", r.index)));
        }
    }
    Ok(())
}

/// Read and check the shards in `dirs` (see the module documentation). Every field read is
/// validated before it is used; nothing is indexed or allocated from a count in a file.
pub fn read_shards(dirs: &[PathBuf]) -> Result<Merged, EvalError> {
    if dirs.is_empty() {
        return Err(EvalError::input("merge", "give the shard folders to merge"));
    }
    let mut shards = Vec::new();
    for d in dirs {
        shards.push((d.clone(), read_shard_file(d)?));
    }
    let (d0, s0) = &shards[0];
    let def = s0.definition.clone();
    for (d, s) in &shards[1..] {
        if s.definition != def {
            return Err(EvalError::input(
                "merge",
                format!(
                    "{} and {} are shards of different sweeps (their `{}` differ)",
                    d0.display(),
                    d.display(),
                    first_difference(&def, &s.definition)
                ),
            ));
        }
        if s.shards != s0.shards {
            return Err(EvalError::input(
                "merge",
                format!(
                    "{} is shard {}/{} but {} is shard {}/{}: a sweep split two different ways",
                    d0.display(),
                    s0.shard,
                    s0.shards,
                    d.display(),
                    s.shard,
                    s.shards
                ),
            ));
        }
    }
    let n = s0.shards;
    // Bounded by the folders given, not by the number in the file.
    if n != shards.len() {
        let have: BTreeSet<usize> = shards.iter().map(|(_, s)| s.shard).collect();
        let missing: Vec<String> = (0..n)
            .filter(|i| !have.contains(i))
            .take(10)
            .map(|i| format!("{i}/{n}"))
            .collect();
        if shards.len() < n && !missing.is_empty() {
            return Err(EvalError::input(
                "merge",
                format!(
                    "{} folder(s) given for a sweep of {n} shards; missing shard(s) {}{}",
                    shards.len(),
                    missing.join(", "),
                    if n - have.len() > missing.len() {
                        ", ..."
                    } else {
                        ""
                    }
                ),
            ));
        }
    }
    let mut owner: Vec<Option<&PathBuf>> = vec![None; shards.len()];
    for (d, s) in &shards {
        let Some(slot) = owner.get_mut(s.shard) else {
            return Err(bad(
                d,
                format!("shard {}/{n}: more folders than shards", s.shard),
            ));
        };
        if let Some(prev) = slot {
            return Err(EvalError::input(
                "merge",
                format!(
                    "{} and {} are both shard {}/{n}: overlapping shards",
                    prev.display(),
                    d.display(),
                    s.shard
                ),
            ));
        }
        *slot = Some(d);
    }
    let mut rows = Vec::new();
    for (d, s) in &shards {
        let p = d.join("sweep.csv");
        // Bounded by the rows its checked shard.json promises, not by what the file holds.
        let max = (s.rows as u64 + 1).saturating_mul(MAX_ROW_BYTES);
        let bytes = read_bounded(&p, max).map_err(|e| bad(&p, e.to_string()))?;
        let mine = from_csv(&def, &bytes, &p)?;
        check_rows(&p, s, &mine)?;
        rows.extend(mine);
    }
    // Every (run, controller) exactly once: a truncated or hand-edited shard is refused.
    let mut seen = BTreeSet::new();
    for r in &rows {
        if !seen.insert((r.index, r.controller.clone())) {
            return Err(EvalError::input(
                "merge",
                format!(
                    "run {} / {} appears in more than one shard row",
                    r.index, r.controller
                ),
            ));
        }
    }
    let expected = def.runs * def.controllers.len();
    if seen.len() != expected {
        let first = (0..def.runs)
            .flat_map(|i| def.controllers.iter().map(move |c| (i, c.clone())))
            .find(|k| !seen.contains(k));
        return Err(EvalError::input(
            "merge",
            format!(
                "the shards hold {} of the sweep's {expected} rows (first missing: run {:?})",
                seen.len(),
                first
            ),
        ));
    }
    let timings = shards
        .iter()
        .map(|(d, _)| {
            read_bounded(&d.join("timing.json"), MAX_TIMING_BYTES)
                .ok()
                .and_then(|t| serde_json::from_slice(&t).ok())
                .unwrap_or(serde_json::Value::Null)
        })
        .collect();
    Ok(Merged {
        definition: def,
        rows,
        timings,
        shards: n,
        dirs: dirs.to_vec(),
    })
}
