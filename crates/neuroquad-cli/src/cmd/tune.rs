//! `neuroquad tune --spec FILE [--out FILE] [--seed N] [--budget N]`: tune a controller's keys
//! on the spec's training set ([`neuroquad_sim::tune`]) and write the record (spec, training
//! set, every evaluation, the start and the best with their per-run scores) as JSON. The best
//! values are printed as `KEY = VALUE` lines. `--seed` and `--budget` replace the spec's.

use anyhow::Result;
use neuroquad_sim::eval::files::{check_record_target, write_json_record};
use neuroquad_sim::eval::folder::Replace;
use neuroquad_sim::tune::{tune, FileLoader, TuneRecord, TuneSpec};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The command line of `neuroquad tune`.
#[derive(clap::Args)]
pub struct TuneArgs {
    /// The tuning spec (TOML; see `neuroquad_sim::tune::spec`).
    #[arg(long)]
    pub spec: PathBuf,
    /// Where the record goes.
    #[arg(long, default_value = "out/tune/record.json")]
    pub out: PathBuf,
    /// Replace the spec's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Replace the spec's budget (Nelder-Mead iterations).
    #[arg(long)]
    pub budget: Option<u64>,
    /// Also replace an existing file that is not a record of this kind. Never a link or a
    /// folder.
    #[arg(long)]
    pub force: bool,
}

/// `neuroquad tune`.
pub fn run(args: TuneArgs) -> Result<ExitCode> {
    let mut spec = TuneSpec::from_file(&args.spec)?;
    if let Some(s) = args.seed {
        spec.seed = s;
    }
    if let Some(b) = args.budget {
        spec.budget = b;
    }
    spec.check()?;
    let replace = Replace::forced(args.force);
    // Refused before the search runs, not after.
    check_record_target(&args.out, &TuneRecord::KEYS, replace)?;
    let grouped: usize = spec.groups.iter().map(|g| g.train.len() * g.draws).sum();
    let groups = if spec.groups.is_empty() {
        String::new()
    } else {
        format!(" + {grouped} run(s) in {} group(s)", spec.groups.len())
    };
    eprintln!(
        "tune: {} on {} training file(s) x {} draw(s){groups}, {} parameter(s), seed {}, budget {} iterations",
        spec.controller,
        spec.train.len(),
        spec.draws,
        spec.parameters.len(),
        spec.seed,
        spec.budget
    );
    let best = std::sync::Mutex::new(f64::INFINITY);
    let count = AtomicUsize::new(0);
    let progress = |e: &neuroquad_sim::tune::Evaluation| {
        let n = count.fetch_add(1, Ordering::Relaxed) + 1;
        let mut b = best.lock().expect("progress never panics");
        if e.objective < *b {
            *b = e.objective;
            eprintln!("  evaluation {n:>5}: objective {:.6} m (best)", e.objective);
        }
    };
    let record = tune(&spec, &FileLoader, &progress)?;
    write_json_record(&args.out, &record, replace)?;
    eprintln!(
        "tune: {} iterations, {} evaluations ({}); objective {:.6} -> {:.6} m; record -> {}",
        record.iterations,
        record.evaluations,
        record.termination,
        record.start.objective,
        record.best.objective,
        args.out.display()
    );
    print!("{}", record.best_toml());
    Ok(ExitCode::SUCCESS)
}
