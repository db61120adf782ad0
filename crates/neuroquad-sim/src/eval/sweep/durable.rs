//! Flying a sweep so that a crash loses at most the runs in flight: rows go to the
//! [journal](super::journal) as they finish, `resume` skips what the journal holds, and the
//! sweep's folder (`sweep.csv`, `sweep.json`, `shard.json`, `timing.json`, the front end's
//! figures) is staged and swapped in as a unit ([`folder`](crate::eval::folder)), so it is never
//! a `sweep.csv` without its `sweep.json`.
//!
//! ```no_run
//! use neuroquad_sim::eval::sweep::{fly, Plan, SweepSpec};
//!
//! let spec = SweepSpec { scenario: Some("circle_wind".into()), runs: Some(8), ..Default::default() };
//! let plan = Plan::new(&spec)?;
//! let flown = fly(&plan, "out/sweep/circle_wind".as_ref(), None, true, &|| {})?;
//! // draw figures into flown.dir() here, then:
//! flown.commit(1.0)?;
//! # Ok::<(), neuroquad_sim::eval::EvalError>(())
//! ```

use crate::eval::files::FileError;
use crate::eval::folder::{check_target_of, Kind, Replace, Staging};
use crate::eval::sweep::journal::Journal;
use crate::eval::sweep::{write_results, write_shard, write_timing, Plan, Row, Shard, Timing};
use crate::eval::EvalError;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// A flown sweep, its files staged: [`FlownSweep::commit`] puts them in place.
#[derive(Debug)]
pub struct FlownSweep {
    /// Every row (from the journal and flown now), in row order.
    pub rows: Vec<Row>,
    /// Rows taken from the journal of an interrupted flight.
    pub resumed: usize,
    /// Wall time of the flight, s.
    pub flight_s: f64,
    /// The run indices of this sweep (or shard).
    pub indices: Vec<usize>,
    shard: Option<Shard>,
    threads: usize,
    controllers: usize,
    staging: Staging,
    journal: Journal,
}

/// Fly the sweep of `plan` (or its `shard`) into `out`: rows journalled as they finish,
/// `resume` continuing an interrupted flight, `sweep.csv` and `sweep.json` staged. `out` must
/// be new, empty or a folder neuroquad wrote ([`folder`](crate::eval::folder)): that is
/// checked before anything flies.
pub fn fly(
    plan: &Plan,
    out: &Path,
    shard: Option<Shard>,
    resume: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<FlownSweep, EvalError> {
    fly_with(plan, out, shard, resume, Replace::Owned, progress)
}

/// [`fly`], replacing what `replace` allows at `out`.
pub fn fly_with(
    plan: &Plan,
    out: &Path,
    shard: Option<Shard>,
    resume: bool,
    replace: Replace,
    progress: &(dyn Fn() + Sync),
) -> Result<FlownSweep, EvalError> {
    let def = plan.definition();
    check_target_of(out, Some(Kind::Sweep), replace)?;
    let indices: Vec<usize> = match shard {
        Some(s) => s.indices(def.runs),
        None => (0..def.runs).collect(),
    };
    let (journal, mut rows) = Journal::open(out, def, shard, resume)?;
    let wanted: BTreeSet<usize> = indices.iter().copied().collect();
    rows.retain(|r| wanted.contains(&r.index));
    let resumed = rows.len();
    let done: BTreeSet<(usize, String)> = rows
        .iter()
        .map(|r| (r.index, r.controller.clone()))
        .collect();
    let jobs: Vec<(usize, String)> = plan
        .jobs(&indices)
        .into_iter()
        .filter(|j| !done.contains(j))
        .collect();
    for _ in 0..resumed {
        progress();
    }
    let wall = Instant::now();
    let failed: Mutex<Option<std::io::Error>> = Mutex::new(None);
    let new = plan.run_jobs(&jobs, &|row| {
        if let Err(e) = journal.append(row) {
            failed
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .get_or_insert(e);
        }
        progress();
    });
    if plan.is_cancelled() {
        return Err(EvalError::Cancelled);
    }
    if let Some(e) = failed.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(EvalError::File(FileError {
            action: "appending to",
            path: journal.path().to_path_buf(),
            error: e,
        }));
    }
    let flight_s = wall.elapsed().as_secs_f64();
    rows.extend(new);
    let staging = Staging::create_as(out, Some(Kind::Sweep), replace)?;
    write_results(staging.dir(), def, &mut rows)?;
    if let Some(s) = shard {
        write_shard(staging.dir(), def, s, &indices, &rows)?;
    }
    Ok(FlownSweep {
        rows,
        resumed,
        flight_s,
        indices,
        shard,
        threads: rayon::current_num_threads(),
        controllers: def.controllers.len(),
        staging,
        journal,
    })
}

impl FlownSweep {
    /// The staging folder (draw figures here before the commit).
    pub fn dir(&self) -> &Path {
        self.staging.dir()
    }

    /// Write `timing.json` (`wall_s`: the whole command so far, s), swap the folder into place
    /// and remove the journal.
    pub fn commit(self, wall_s: f64) -> Result<PathBuf, FileError> {
        write_timing(
            self.staging.dir(),
            &Timing {
                wall_s,
                flight_wall_s: self.flight_s,
                threads: self.threads,
                runs: self.indices.len(),
                controllers: self.controllers,
            },
        )?;
        let _ = self.shard;
        let dir = self.staging.commit()?;
        let path = self.journal.path().to_path_buf();
        self.journal.finish().map_err(|e| FileError {
            action: "removing",
            path,
            error: e,
        })?;
        Ok(dir)
    }
}
