//! `neuroquad frontier --spec FILE [--out DIR] [--controller NAME ...] [--seeds N] [--no-figures]`:
//! the robustness frontier ([`neuroquad_sim::eval::frontier`]): every point of every axis a
//! sweep, then `frontier.csv`, `frontier.json` and one figure per axis
//! (`figures/frontier_<axis>.png`: failure rate and p95 position RMSE against the axis, a line
//! per controller). Running it again flies only the points that are missing or interrupted.

use crate::summary_figures;
use anyhow::Result;
use neuroquad_sim::eval::folder::Replace;
use neuroquad_sim::eval::frontier::{self, FrontierSpec};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The command line of `neuroquad frontier`.
#[derive(clap::Args)]
pub struct FrontierArgs {
    /// The frontier spec (TOML: scenario, seeds, seed, controllers, set, `[[axes]]`).
    #[arg(long)]
    pub spec: PathBuf,
    /// Output folder (default: `out/frontier/<spec file stem>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Controllers to fly instead of the spec's, repeatable.
    #[arg(long = "controller", value_name = "NAME")]
    pub controllers: Vec<String>,
    /// Runs per point instead of the spec's.
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Also replace an output folder that holds no `.neuroquad` marker (one an earlier
    /// version of neuroquad wrote). Never a file, a link, an input, the current folder or
    /// one above it.
    #[arg(long)]
    pub force: bool,
}

/// `neuroquad frontier`.
pub fn run(args: FrontierArgs) -> Result<ExitCode> {
    let mut spec = FrontierSpec::from_file(&args.spec)?;
    if !args.controllers.is_empty() {
        spec.controllers = args.controllers;
    }
    if let Some(n) = args.seeds {
        spec.seeds = n;
    }
    let stem = args
        .spec
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frontier".into());
    let out = args
        .out
        .unwrap_or_else(|| Path::new("out").join("frontier").join(stem));
    let wall = Instant::now();
    eprintln!(
        "frontier {}: {} axes, {} seed(s) per point, {} controller(s) -> {}",
        spec.scenario,
        spec.axes.len(),
        spec.seeds,
        spec.controllers().len(),
        out.display()
    );
    let replace = Replace::forced(args.force);
    let f = frontier::fly_with(&spec, &out, replace, &|done, total| {
        eprintln!(
            "  point {done}/{total} ({:.0} s)",
            wall.elapsed().as_secs_f64()
        );
    })?;
    if !args.no_figures {
        summary_figures::frontier(&out, &f)?;
    }
    println!("axis,value,controller,failures/runs,p95 pos_rmse_m");
    for p in &f.points {
        println!(
            "{},{},{},{}/{},{}",
            p.axis,
            p.value,
            p.controller,
            p.failures,
            p.runs,
            p.p95.map_or("-".into(), |v| format!("{v:.4}"))
        );
    }
    eprintln!(
        "frontier -> {} ({:.1} s)",
        out.display(),
        wall.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
