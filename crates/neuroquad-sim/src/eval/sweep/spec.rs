//! What a sweep is asked to do, from a spec file, from flags, or both ([`SweepSpec::overlay`]).
//!
//! ```
//! use neuroquad_sim::eval::sweep::SweepSpec;
//!
//! let file = SweepSpec::from_toml(
//!     "scenario = \"circle_wind\"\nruns = 200\nvary = [\"plant.cd=0.01..0.1\"]\n",
//! )?;
//! let flags = SweepSpec { runs: Some(5), vary: vec!["wind.mean_speed_m_s=0..5".into()], ..Default::default() };
//! let spec = file.overlay(flags);
//! assert_eq!(spec.runs, Some(5));
//! assert_eq!(spec.vary.len(), 2);
//! # Ok::<(), neuroquad_sim::eval::EvalError>(())
//! ```

use crate::eval::EvalError;
use serde::Deserialize;
use std::path::Path;

/// A sweep request: the keys of a spec file, every one optional until [`Plan::new`](super::Plan::new)
/// needs it.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Scenario file or built-in name.
    pub scenario: Option<String>,
    /// Number of runs.
    pub runs: Option<usize>,
    /// Sweep seed (default: the scenario's seed).
    pub seed: Option<u64>,
    /// Controllers, in row order (default: the scenario's own).
    #[serde(default)]
    pub controllers: Vec<String>,
    /// `KEY=VALUE` overrides for every run, applied before the varied keys.
    #[serde(default)]
    pub set: Vec<String>,
    /// `KEY=LO..HI` or `KEY=A,B,C`.
    #[serde(default)]
    pub vary: Vec<String>,
}

impl SweepSpec {
    /// Parse spec text (unknown keys are errors naming the key).
    pub fn from_toml(text: &str) -> Result<SweepSpec, EvalError> {
        toml::from_str(text)
            .map_err(|e| EvalError::input("spec", crate::error::toml_message(text, &e)))
    }

    /// Read a spec file; a scenario file it names is taken relative to the spec's folder (a
    /// built-in name is not a file and stays as it is).
    pub fn from_file(path: &Path) -> Result<SweepSpec, EvalError> {
        let key = || format!("spec {}", path.display());
        let text = crate::eval::files::read_input(path)
            .map_err(|e| EvalError::input(key(), e.to_string()))?;
        let mut spec = toml::from_str::<SweepSpec>(&text)
            .map_err(|e| EvalError::input(key(), crate::error::toml_message(&text, &e)))?;
        if let (Some(s), Some(dir)) = (&spec.scenario, path.parent()) {
            let beside = dir.join(s);
            if beside.is_file() {
                spec.scenario = Some(beside.display().to_string());
            }
        }
        Ok(spec)
    }

    /// `flags` on top of `self`: they replace `scenario`, `runs` and `seed` when given, and add
    /// to `controllers`, `set` and `vary`.
    pub fn overlay(mut self, flags: SweepSpec) -> SweepSpec {
        self.scenario = flags.scenario.or(self.scenario);
        self.runs = flags.runs.or(self.runs);
        self.seed = flags.seed.or(self.seed);
        self.controllers.extend(flags.controllers);
        self.set.extend(flags.set);
        self.vary.extend(flags.vary);
        self
    }
}
