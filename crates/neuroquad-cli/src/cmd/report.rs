//! `neuroquad report [--quick] [--check]`: the result pages of the book, generated from the
//! experiment files (`experiments/*.toml`) by [`neuroquad_sim::eval::report`]. Each experiment
//! becomes `OUT/<name>.md`, or, with `page = "HOST"`, the block between its markers in
//! `OUT/HOST.md` (`<!-- report:NAME -->`); an experiment whose block markers appear in the README
//! (`<!-- report:NAME -->`) also rewrites that block. `--quick` does only the experiments marked
//! `quick = true`; `--check` writes nothing and exits 1 when a committed page or block differs
//! from what the code flies now (the commit stamp aside), naming each file. `--only NAME` does
//! only the named experiments (`neuroquad report --only ablation --out DIR` flies one table into
//! a folder of one's own).

use crate::error::InputError;
use anyhow::{Context, Result};
use neuroquad_sim::eval::files::{read_input, write_atomic};
use neuroquad_sim::eval::report;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The command line of `neuroquad report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// Only the experiments marked `quick = true` (the ones CI checks).
    #[arg(long)]
    pub quick: bool,
    /// Only this experiment (the file name without `.toml`; repeatable).
    #[arg(long = "only", value_name = "NAME")]
    pub only: Vec<String>,
    /// Write nothing; exit 1 if a page or README block differs from a fresh run.
    #[arg(long)]
    pub check: bool,
    /// The folder of experiment files.
    #[arg(long, default_value = "experiments")]
    pub experiments: PathBuf,
    /// The folder the pages go to.
    #[arg(long, default_value = "docs/src/results")]
    pub out: PathBuf,
    /// A document whose `<!-- report:NAME -->` blocks are regenerated too.
    #[arg(long, default_value = "README.md")]
    pub readme: PathBuf,
    /// The commit the pages are stamped with (default: `git rev-parse --short HEAD`).
    #[arg(long)]
    pub commit: Option<String>,
}

fn commit() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

fn experiments(dir: &Path) -> Result<Vec<(String, String)>> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| InputError(format!("--experiments {}: {e}", dir.display())))?;
    let mut out = Vec::new();
    for entry in entries {
        let path = entry?.path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .ok_or_else(|| InputError(format!("{}: not a UTF-8 name", path.display())))?
            .to_string();
        let text = read_input(&path).map_err(|e| InputError(format!("{}: {e}", path.display())))?;
        out.push((name, text));
    }
    out.sort();
    if out.is_empty() {
        return Err(InputError(format!("--experiments {}: no .toml file", dir.display())).into());
    }
    Ok(out)
}

/// `neuroquad report`.
pub fn run(args: ReportArgs) -> Result<ExitCode> {
    let specs = experiments(&args.experiments)?;
    let stamp = args.commit.clone().unwrap_or_else(commit);
    for want in &args.only {
        if !specs.iter().any(|(name, _)| name == want) {
            let known: Vec<&str> = specs.iter().map(|(n, _)| n.as_str()).collect();
            return Err(InputError(format!(
                "--only {want}: no experiment {}/{want}.toml (known: {})",
                args.experiments.display(),
                known.join(", ")
            ))
            .into());
        }
    }
    let mut chosen = Vec::new();
    for (name, text) in &specs {
        let exp = report::parse(name, text)?;
        if (!args.quick || exp.quick) && (args.only.is_empty() || args.only.contains(name)) {
            chosen.push((name, text));
        }
    }
    // A page is only ever replaced by a page: a hand-written file of the same name is the
    // user's, so it is refused (before anything flies or is written), never overwritten. A
    // block goes only where its page has its markers.
    for (name, text) in &chosen {
        if let Some(host) = report::parse(name, text)?.page {
            let path = args.out.join(format!("{host}.md"));
            let have = read_input(&path).unwrap_or_default();
            if report::block(&have, name).is_none() {
                let (open, close) = report::block_markers(name);
                return Err(InputError(format!(
                    "experiments/{name}.toml: page: {} has no `{open}` ... `{close}` block",
                    path.display()
                ))
                .into());
            }
            continue;
        }
        let path = args.out.join(format!("{name}.md"));
        if path.symlink_metadata().is_ok() && !args.check {
            // A page that exists is replaced only when it reads as a generated page; one that
            // cannot be read (a pipe, a device, not text) is the user's, not ours.
            let have = read_input(&path).map_err(|e| {
                InputError(format!(
                    "experiments/{name}.toml: {} exists and cannot be read as a page ({e}); \
                     rename the experiment or move the file",
                    path.display()
                ))
            })?;
            if !report::is_generated(&have) {
                return Err(InputError(format!(
                    "experiments/{name}.toml: {} exists and is not a generated page; \
                     rename the experiment or move the file",
                    path.display()
                ))
                .into());
            }
        }
    }
    let mut readme = read_input(&args.readme).ok();
    let readme_before = readme.clone();
    let mut stale = Vec::new();
    let mut pages = Vec::new();
    for (name, text) in chosen {
        let page = report::render(name, text, &stamp)?;
        if let Some(doc) = readme.as_deref() {
            if let Some(next) = report::splice(doc, name, &page.table) {
                readme = Some(next);
            }
        }
        pages.push(page);
    }
    // Blocks of prose pages, grouped by the page that holds them: (path, text now, text after).
    let mut hosts: Vec<(PathBuf, String, String)> = Vec::new();
    for page in &pages {
        if let Some(host) = &page.page {
            let path = args.out.join(format!("{host}.md"));
            let i = match hosts.iter().position(|(p, _, _)| *p == path) {
                Some(i) => i,
                None => {
                    let have =
                        read_input(&path).with_context(|| format!("reading {}", path.display()))?;
                    hosts.push((path.clone(), have.clone(), have));
                    hosts.len() - 1
                }
            };
            let have = report::block(&hosts[i].2, &page.name).unwrap_or_default();
            if args.check && !report::same_page(have, &page.markdown) {
                stale.push(format!("{} (block {})", path.display(), page.name));
            }
            if let Some(next) = report::splice(&hosts[i].2, &page.name, &page.markdown) {
                hosts[i].2 = next;
            }
            continue;
        }
        let path = args.out.join(format!("{}.md", page.name));
        let have = read_input(&path).unwrap_or_default();
        if args.check {
            if !report::same_page(&have, &page.markdown) {
                stale.push(path.display().to_string());
            }
        } else {
            write_atomic(&path, page.markdown.as_bytes())?;
            println!("wrote {}", path.display());
        }
    }
    if !args.check {
        for (path, before, after) in &hosts {
            if before != after {
                write_atomic(path, after.as_bytes())?;
                println!("wrote {}", path.display());
            }
        }
    }
    if readme != readme_before {
        let doc = readme.unwrap_or_default();
        if args.check {
            stale.push(args.readme.display().to_string());
        } else {
            write_atomic(&args.readme, doc.as_bytes())
                .with_context(|| format!("writing {}", args.readme.display()))?;
            println!("wrote {}", args.readme.display());
        }
    }
    if args.check {
        if stale.is_empty() {
            println!("report: every page matches its experiment");
            return Ok(ExitCode::SUCCESS);
        }
        for s in &stale {
            eprintln!("{s}: differs from a fresh `neuroquad report`");
        }
        eprintln!(
            "regenerate with `neuroquad report{}`",
            if args.quick { " --quick" } else { "" }
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
