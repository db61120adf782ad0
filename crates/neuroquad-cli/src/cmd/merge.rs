//! `neuroquad merge DIR... [--out DIR] [--no-figures]`: join `--shard` slices into the files one
//! machine would have written (the checks are [`neuroquad_sim::eval::sweep::merge`]'s).

use crate::console;
use crate::error;
use crate::summary_figures;
use anyhow::Result;
use neuroquad_sim::eval::folder::Replace;
use neuroquad_sim::eval::sweep::merge::read_shards;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The command line of `neuroquad merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The shard folders.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output folder (default: `out/sweep/<scenario>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Also replace an output folder that holds no `.neuroquad` marker (one an earlier
    /// version of neuroquad wrote). Never a file, a link, an input, the current folder or
    /// one above it.
    #[arg(long)]
    pub force: bool,
}

/// `neuroquad merge`.
pub fn run(args: MergeArgs) -> Result<ExitCode> {
    let mut merged = read_shards(&args.dirs)?;
    let out = args.out.unwrap_or_else(|| {
        Path::new("out")
            .join("sweep")
            .join(&merged.definition.scenario)
    });
    let staging = error::flag("--out", merged.write(&out, Replace::forced(args.force)))?;
    if !args.no_figures {
        summary_figures::sweep(staging.dir(), &merged.definition, &merged.rows)?;
    }
    staging.commit()?;
    eprintln!(
        "merged {} shard(s), {} rows -> {}",
        merged.shards,
        merged.rows.len(),
        out.display()
    );
    console::sweep_overview(&merged.definition, &merged.rows);
    Ok(ExitCode::SUCCESS)
}
