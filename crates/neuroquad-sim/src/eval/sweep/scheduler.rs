//! `--shard auto`: which shard this process is, read from the array-job variables of the
//! schedulers people already run, so one job script serves every task of the array.
//!
//! | scheduler | index | count |
//! | --- | --- | --- |
//! | Slurm job array (`sbatch --array=A-B[:S]`) | `(SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN) / SLURM_ARRAY_TASK_STEP` | `SLURM_ARRAY_TASK_COUNT` |
//! | Kubernetes Indexed Job (`completionMode: Indexed`) | `JOB_COMPLETION_INDEX` | `NEUROQUAD_SHARD_COUNT` (set it to `.spec.completions`) |
//! | AWS Batch array job | `AWS_BATCH_JOB_ARRAY_INDEX` | `NEUROQUAD_SHARD_COUNT` (set it to the array size) |
//!
//! Slurm arrays need not start at 0 (`--array=1-8` is shards 0..8 of 8), and a step is
//! allowed (`--array=0-14:2` is 8 shards); an array with holes (`--array=1,3,7`) has no dense
//! numbering and is refused, as are variables that disagree with each other, a missing count,
//! non-numbers, and the variables of two schedulers at once. Kubernetes and AWS Batch do not
//! tell a task how many tasks there are, so the count comes from `NEUROQUAD_SHARD_COUNT`, which
//! the job sets (see `examples/k8s/`).
//!
//! # A task resubmitted on its own
//!
//! After a node failure Slurm users resubmit the one task that failed, `sbatch --array=1
//! sweep.sbatch`: that task is then the only one of a new array (`SLURM_ARRAY_TASK_MIN` =
//! `_MAX` = 1, `_COUNT` = 1), so the variables no longer say which shard of the original
//! array it is. [`shard_for`] (what `--shard auto` calls) knows it all the same, in order:
//!
//! 1. the shard recorded for this sweep in its output folder: the journal of an interrupted
//!    shard (its header names the shard) or the `shard.json` of a finished one (each task
//!    writes its own folder, `shard-$SLURM_ARRAY_TASK_ID`); a record of another sweep
//!    (another definition) does not count;
//! 2. with `NEUROQUAD_SHARD_COUNT` set (the original array's task count, `submit.sh` sets it),
//!    the task id is the shard index (an array numbered from 0, as `submit.sh` submits it);
//! 3. otherwise the variables as above; a lone task with an id other than 0 and nothing
//!    recorded is refused with what to give (`--shard I/N`, or `NEUROQUAD_SHARD_COUNT`),
//!    since flying it as shard 0/1 would fly the whole sweep into a shard's folder.
//!
//! A part of an array resubmitted (`--array=1-2` of an array of 4) numbers its tasks from 0
//! again: where the folder records a shard of the same sweep split another number of ways,
//! the record wins. A record that disagrees with a full array's variables (same count,
//! another index) is refused: two tasks write one folder.
//!
//! ```
//! use neuroquad_sim::eval::sweep::scheduler::shard_from;
//! use neuroquad_sim::eval::sweep::Shard;
//!
//! let env = |k: &str| match k {
//!     "SLURM_ARRAY_TASK_ID" => Some("5".to_string()),
//!     "SLURM_ARRAY_TASK_MIN" => Some("1".to_string()),
//!     "SLURM_ARRAY_TASK_MAX" => Some("8".to_string()),
//!     "SLURM_ARRAY_TASK_COUNT" => Some("8".to_string()),
//!     _ => None,
//! };
//! assert_eq!(shard_from(&env)?, Shard { index: 4, count: 8 });
//! # Ok::<(), neuroquad_sim::eval::EvalError>(())
//! ```

use crate::eval::sweep::journal::recorded_shard;
use crate::eval::sweep::{Definition, Shard};
use crate::eval::EvalError;
use std::path::Path;

/// The count variable for schedulers that do not give one.
pub const COUNT_VAR: &str = "NEUROQUAD_SHARD_COUNT";

fn bad(reason: impl Into<String>) -> EvalError {
    EvalError::input("shard auto", reason)
}

/// The shard of this process, from its environment (see the module documentation).
pub fn shard_from_env() -> Result<Shard, EvalError> {
    shard_from(&|k| std::env::var(k).ok())
}

/// The shard of this process for the sweep `def` written to `out` (see the module
/// documentation: the variables, and what `out` records of the sweep), and a note to print
/// when the record decided.
pub fn shard_for_env(out: &Path, def: &Definition) -> Result<(Shard, Option<String>), EvalError> {
    shard_for(&|k| std::env::var(k).ok(), out, def)
}

/// [`shard_for_env`] with the variables `env` gives.
pub fn shard_for(
    env: &dyn Fn(&str) -> Option<String>,
    out: &Path,
    def: &Definition,
) -> Result<(Shard, Option<String>), EvalError> {
    let found = from_variables(env);
    let Some(rec) = recorded_shard(out, def) else {
        return match found? {
            Found::Shard(s) => Ok((s, None)),
            Found::Alone { id } => Err(bad(format!(
                "SLURM_ARRAY_TASK_ID={id} is the only task of its array (a task resubmitted on \
                 its own, `sbatch --array={id}`?) and {} records no shard of this sweep: give \
                 --shard I/N (the shard this task was), or set {COUNT_VAR} to the task count of \
                 the original array (its task ids are then the shard indices)",
                out.display()
            ))),
        };
    };
    let note = |why: &str| {
        Some(format!(
            "shard {}/{} recorded in {} ({why})",
            rec.index,
            rec.count,
            out.display()
        ))
    };
    match found {
        Ok(Found::Shard(s)) if s == rec => Ok((s, None)),
        Ok(Found::Shard(s)) if s.count == rec.count => Err(bad(format!(
            "the scheduler makes this task shard {}/{}, but {} holds shard {}/{} of this sweep: \
             two tasks write one folder; give each task its own --out (sweep.sbatch: \
             shard-$SLURM_ARRAY_TASK_ID)",
            s.index,
            s.count,
            out.display(),
            rec.index,
            rec.count
        ))),
        Ok(Found::Shard(_)) => Ok((rec, note("part of the array resubmitted"))),
        Ok(Found::Alone { .. }) => Ok((rec, note("a task resubmitted on its own"))),
        Err(e) => Err(e),
    }
}

/// The shard from the variables `env` gives (a function so tests need no process environment).
pub fn shard_from(env: &dyn Fn(&str) -> Option<String>) -> Result<Shard, EvalError> {
    match from_variables(env)? {
        Found::Shard(s) => Ok(s),
        Found::Alone { id } => Err(bad(format!(
            "SLURM_ARRAY_TASK_ID={id} is the only task of its array (a task resubmitted on its \
             own?): give --shard I/N, or set {COUNT_VAR} to the task count of the original array"
        ))),
    }
}

/// What the variables say.
enum Found {
    /// A shard.
    Shard(Shard),
    /// The only task of a Slurm array, with an id other than 0 and no count given: which
    /// shard it is depends on the array it was resubmitted from.
    Alone {
        /// `SLURM_ARRAY_TASK_ID`.
        id: u64,
    },
}

fn from_variables(env: &dyn Fn(&str) -> Option<String>) -> Result<Found, EvalError> {
    let num = |k: &str| -> Result<Option<u64>, EvalError> {
        match env(k) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse::<u64>()
                .map(Some)
                .map_err(|_| bad(format!("{k}={v} is not a whole number"))),
        }
    };
    let slurm = env("SLURM_ARRAY_TASK_ID").is_some();
    let k8s = env("JOB_COMPLETION_INDEX").is_some();
    let aws = env("AWS_BATCH_JOB_ARRAY_INDEX").is_some();
    let found: Vec<&str> = [(slurm, "Slurm"), (k8s, "Kubernetes"), (aws, "AWS Batch")]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, n)| *n)
        .collect();
    let (index, count) = match found.as_slice() {
        [] => {
            return Err(bad(
                "no array-job variables found: Slurm (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT), \
                 a Kubernetes Indexed Job (JOB_COMPLETION_INDEX + NEUROQUAD_SHARD_COUNT) or an AWS \
                 Batch array (AWS_BATCH_JOB_ARRAY_INDEX + NEUROQUAD_SHARD_COUNT); or give --shard I/N",
            ))
        }
        [_, _, ..] => {
            return Err(bad(format!(
                "the variables of more than one scheduler are set ({}): give --shard I/N",
                found.join(", ")
            )))
        }
        ["Slurm"] => {
            let id = num("SLURM_ARRAY_TASK_ID")?.unwrap_or(0);
            if let Some(count) = num(COUNT_VAR)? {
                // The original array's size: task ids are shard indices.
                if count == 0 || id >= count {
                    return Err(bad(format!(
                        "SLURM_ARRAY_TASK_ID={id} is not below {COUNT_VAR}={count} (with \
                         {COUNT_VAR} set, task ids are shard indices: an array numbered from 0)"
                    )));
                }
                return Ok(Found::Shard(Shard {
                    index: id as usize,
                    count: count as usize,
                }));
            }
            let count = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                bad("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not (is this an `sbatch --array` task?)")
            })?;
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            if count == 1 && id != 0 {
                return Ok(Found::Alone { id });
            }
            if id < min || (id - min) % step != 0 {
                return Err(bad(format!(
                    "SLURM_ARRAY_TASK_ID={id} is not on the array {min}..:{step}"
                )));
            }
            if let Some(max) = num("SLURM_ARRAY_TASK_MAX")? {
                let dense = max.checked_sub(min).map(|d| d / step + 1);
                if dense != Some(count) || id > max {
                    return Err(bad(format!(
                        "the Slurm array {min}-{max}:{step} does not number {count} tasks densely \
                         (SLURM_ARRAY_TASK_COUNT={count}): use a contiguous array, e.g. --array=0-{}",
                        count.saturating_sub(1)
                    )));
                }
            }
            ((id - min) / step, count)
        }
        [name] => {
            let var = if *name == "Kubernetes" {
                "JOB_COMPLETION_INDEX"
            } else {
                "AWS_BATCH_JOB_ARRAY_INDEX"
            };
            let index = num(var)?.unwrap_or(0);
            let count = num(COUNT_VAR)?.ok_or_else(|| {
                bad(format!(
                    "{var} is set but {COUNT_VAR} is not: {name} does not tell a task how many \
                     there are; set {COUNT_VAR} to the number of tasks in the job"
                ))
            })?;
            (index, count)
        }
    };
    if count == 0 || index >= count {
        return Err(bad(format!(
            "shard index {index} is not below the shard count {count}"
        )));
    }
    Ok(Found::Shard(Shard {
        index: index as usize,
        count: count as usize,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(vars: &[(&str, &str)]) -> Result<Shard, EvalError> {
        let vars: Vec<(String, String)> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        shard_from(&|k| vars.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone()))
    }

    fn err(vars: &[(&str, &str)]) -> String {
        with(vars).unwrap_err().to_string()
    }

    #[test]
    fn each_scheduler_gives_index_and_count() {
        let s = |index, count| Shard { index, count };
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ];
        assert_eq!(with(&slurm).unwrap(), s(2, 4));
        // An array from 1 (`--array=1-4`), and one with a step (`--array=10-16:2`).
        let from_one = [
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "4"),
        ];
        assert_eq!(with(&from_one).unwrap(), s(0, 4));
        let stepped = [
            ("SLURM_ARRAY_TASK_ID", "14"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_MAX", "16"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ];
        assert_eq!(with(&stepped).unwrap(), s(2, 4));
        let k8s = [("JOB_COMPLETION_INDEX", "3"), (COUNT_VAR, "5")];
        assert_eq!(with(&k8s).unwrap(), s(3, 5));
        let aws = [("AWS_BATCH_JOB_ARRAY_INDEX", "0"), (COUNT_VAR, "2")];
        assert_eq!(with(&aws).unwrap(), s(0, 2));
    }

    #[test]
    fn missing_or_inconsistent_variables_are_refused_by_name() {
        assert!(err(&[]).contains("SLURM_ARRAY_TASK_ID"));
        assert!(err(&[("SLURM_ARRAY_TASK_ID", "1")]).contains("SLURM_ARRAY_TASK_COUNT"));
        assert!(err(&[("JOB_COMPLETION_INDEX", "1")]).contains(COUNT_VAR));
        assert!(err(&[("AWS_BATCH_JOB_ARRAY_INDEX", "1")]).contains(COUNT_VAR));
        assert!(err(&[("JOB_COMPLETION_INDEX", "x"), (COUNT_VAR, "2")]).contains("x"));
        assert!(err(&[("JOB_COMPLETION_INDEX", "2"), (COUNT_VAR, "2")]).contains("below"));
        // `--array=1,3,7`: three tasks, not densely numbered.
        let holes = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "7"),
        ];
        assert!(err(&holes).contains("contiguous"));
        let both = [
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("JOB_COMPLETION_INDEX", "0"),
        ];
        assert!(err(&both).contains("more than one"));
    }
}
