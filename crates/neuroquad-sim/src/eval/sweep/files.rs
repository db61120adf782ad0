//! The files of a sweep: `sweep.csv` (written and read back, for merges), `sweep.json` (the
//! definition and the per-controller statistics), `shard.json` and `timing.json`.

use crate::eval::files::{write_atomic, write_json, FileError};
use crate::eval::number;
use crate::eval::stats::{stats, Stats};
use crate::eval::sweep::journal::{definition_hash, fnv1a64};
use crate::eval::sweep::{Definition, Row, Shard};
use crate::eval::EvalError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The header of `sweep.csv`.
pub fn header(def: &Definition) -> Vec<String> {
    let mut h = vec!["index".to_string(), "seed".into(), "controller".into()];
    h.extend(def.vary.iter().map(|v| v.key().to_string()));
    h.extend(def.metrics.iter().cloned());
    h.push("completed".into());
    h.push("error".into());
    h
}

/// The fields of one row of `sweep.csv`.
fn record(r: &Row) -> Vec<String> {
    let mut rec = vec![
        r.index.to_string(),
        r.seed.to_string(),
        r.controller.clone(),
    ];
    rec.extend(r.values.iter().map(|&v| number::text(v)));
    rec.extend(
        r.metrics
            .iter()
            .map(|m| m.map(number::text).unwrap_or_default()),
    );
    rec.push(r.completed.to_string());
    rec.push(r.error.clone().unwrap_or_default());
    rec
}

/// Render `sweep.csv`.
pub fn to_csv(def: &Definition, rows: &[Row]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut put = |rec: Vec<String>| {
        w.write_record(rec)
            .expect("a CSV record in memory cannot fail")
    };
    put(header(def));
    for r in rows {
        put(record(r));
    }
    w.into_inner().expect("an in-memory writer cannot fail")
}

/// The checksum of one row: FNV-1a 64 of its `sweep.csv` line, in 16 hex digits
/// (`shard.json` lists them; a merge recomputes them from the rows it parsed).
pub fn row_checksum(r: &Row) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(record(r))
        .expect("a CSV record in memory cannot fail");
    let line = w.into_inner().expect("an in-memory writer cannot fail");
    format!("{:016x}", fnv1a64(&line))
}

/// Parse `sweep.csv` back (merges read shards through this); `origin` names the file in errors.
pub fn from_csv(def: &Definition, bytes: &[u8], origin: &Path) -> Result<Vec<Row>, EvalError> {
    let bad = |what: String| EvalError::input(origin.display().to_string(), what);
    let mut r = csv::Reader::from_reader(bytes);
    let want = header(def);
    let got: Vec<String> = r
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    if got != want {
        return Err(bad(
            "its columns are not those of the sweep in its shard.json".into(),
        ));
    }
    let nv = def.vary.len();
    let nm = def.metrics.len();
    let mut rows = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| bad(format!("row {}: {e}", line + 1)))?;
        let f = |i: usize| -> Result<f64, EvalError> {
            rec[i]
                .parse::<f64>()
                .map_err(|_| bad(format!("row {}: `{}` is not a number", line + 1, &rec[i])))
        };
        if rec.len() != want.len() {
            return Err(bad(format!(
                "row {}: {} fields, the header has {}",
                line + 1,
                rec.len(),
                want.len()
            )));
        }
        let index = rec[0].parse().map_err(|_| {
            bad(format!(
                "row {}: index `{}` is not a run index",
                line + 1,
                &rec[0]
            ))
        })?;
        let seed = rec[1]
            .parse()
            .map_err(|_| bad(format!("row {}: seed `{}` is not a u64", line + 1, &rec[1])))?;
        let completed = match &rec[3 + nv + nm] {
            "true" => true,
            "false" => false,
            other => {
                return Err(bad(format!(
                    "row {}: completed = `{other}` (true or false)",
                    line + 1
                )))
            }
        };
        let values = (0..nv).map(|j| f(3 + j)).collect::<Result<Vec<_>, _>>()?;
        let metrics = (0..nm)
            .map(|j| {
                if rec[3 + nv + j].is_empty() {
                    Ok(None)
                } else {
                    f(3 + nv + j).map(Some)
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        let error = &rec[4 + nv + nm];
        rows.push(Row {
            index,
            seed,
            controller: rec[2].to_string(),
            values,
            metrics,
            completed,
            error: (!error.is_empty()).then(|| error.to_string()),
        });
    }
    Ok(rows)
}

/// Per-controller results in `sweep.json`.
#[derive(Debug, Serialize)]
pub struct ControllerStats {
    /// Controller name.
    pub controller: String,
    /// Rows of this controller.
    pub runs: usize,
    /// Rows that flew the whole duration.
    pub completed: usize,
    /// `runs - completed`.
    pub failures: usize,
    /// `failures / runs`.
    pub failure_rate: f64,
    /// Per metric, in column order: statistics over the completed runs.
    pub metrics: Ordered<Stats>,
}

impl ControllerStats {
    /// The statistics of metric `name`.
    pub fn metric(&self, name: &str) -> Option<&Stats> {
        self.metrics
            .0
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, s)| s)
    }
}

/// A JSON object that keeps its keys in the given order (metrics in column order).
#[derive(Debug)]
pub struct Ordered<T>(pub Vec<(String, T)>);

impl<T: Serialize> Serialize for Ordered<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

#[derive(Debug, Serialize)]
struct SweepJson<'a> {
    definition: &'a Definition,
    results: Vec<ControllerStats>,
}

/// The statistics of every controller of `def` over `rows`.
pub fn controller_stats(def: &Definition, rows: &[Row]) -> Vec<ControllerStats> {
    def.controllers
        .iter()
        .map(|c| {
            let mine: Vec<&Row> = rows.iter().filter(|r| &r.controller == c).collect();
            let ok: Vec<&Row> = mine.iter().copied().filter(|r| r.completed).collect();
            let metrics = def
                .metrics
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    let vals: Vec<f64> = ok.iter().filter_map(|r| r.metrics[j]).collect();
                    (name.clone(), stats(&vals))
                })
                .collect();
            let failures = mine.len() - ok.len();
            ControllerStats {
                controller: c.clone(),
                runs: mine.len(),
                completed: ok.len(),
                failures,
                failure_rate: if mine.is_empty() {
                    0.0
                } else {
                    failures as f64 / mine.len() as f64
                },
                metrics: Ordered(metrics),
            }
        })
        .collect()
}

/// Sort `rows` (run, then controller order) and write `sweep.csv` and `sweep.json` into `out`:
/// the same way for a whole sweep, a shard and a merge.
pub fn write_results(out: &Path, def: &Definition, rows: &mut [Row]) -> Result<(), FileError> {
    let order = |c: &str| {
        def.controllers
            .iter()
            .position(|x| x == c)
            .unwrap_or(usize::MAX)
    };
    rows.sort_by_key(|r| (r.index, order(&r.controller)));
    write_atomic(&out.join("sweep.csv"), &to_csv(def, rows))?;
    write_json(
        &out.join("sweep.json"),
        &SweepJson {
            definition: def,
            results: controller_stats(def, rows),
        },
    )
}

/// Shard bookkeeping (`shard.json`): what a merge checks a shard's `sweep.csv` against.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardFile {
    /// The whole sweep's definition.
    pub definition: Definition,
    /// [`definition_hash`] of `definition` (a hand-edited definition is caught).
    pub definition_hash: String,
    /// This shard.
    pub shard: usize,
    /// Out of how many.
    pub shards: usize,
    /// The run indices it flew.
    pub indices: Vec<usize>,
    /// The rows of its `sweep.csv`.
    pub rows: usize,
    /// [`row_checksum`] of each row of its `sweep.csv`, in file order.
    pub row_checksums: Vec<String>,
}

/// Write `out/shard.json` for the shard's `rows` (in `sweep.csv` order).
pub fn write_shard(
    out: &Path,
    def: &Definition,
    shard: Shard,
    indices: &[usize],
    rows: &[Row],
) -> Result<(), FileError> {
    write_json(
        &out.join("shard.json"),
        &ShardFile {
            definition: def.clone(),
            definition_hash: definition_hash(def),
            shard: shard.index,
            shards: shard.count,
            indices: indices.to_vec(),
            rows: rows.len(),
            row_checksums: rows.iter().map(row_checksum).collect(),
        },
    )
}

/// Write `out/timing.json`.
pub fn write_timing(out: &Path, timing: &Timing) -> Result<(), FileError> {
    write_json(&out.join("timing.json"), timing)
}

/// Wall-clock facts of one sweep (`timing.json`): the only sweep file that differs between
/// two flights of the same sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    /// Whole command, s.
    pub wall_s: f64,
    /// Flying the runs, s.
    pub flight_wall_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Runs flown (this shard's).
    pub runs: usize,
    /// Controllers per run.
    pub controllers: usize,
}
