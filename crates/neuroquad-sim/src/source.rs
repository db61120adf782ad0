//! Where a scenario comes from, and the one function that loads it for every front end: a
//! built-in name, a TOML file, or TOML text, then `KEY=VALUE` overrides (dotted paths, see
//! [`overrides`]), then parsing and validation.
//!
//! The overrides are applied to the parsed TOML value before it becomes a [`Scenario`], so an
//! overridden scenario goes through exactly the parsing and validation a file does (a typo such
//! as `plant.cdd` is refused by name). `neuroquad run --set`, `neuroquad compare --set`, sweeps
//! (their `set` and `vary` keys) and a replayed sweep row all build their scenario here.
//!
//! ```
//! use neuroquad_sim::source::{load, ScenarioSource};
//!
//! let sc = load(&ScenarioSource::Builtin("circle_wind".into()), &["duration_s=12".into()])?;
//! assert_eq!((sc.name.as_str(), sc.steps()), ("circle_wind", 600));
//!
//! let err = load(&ScenarioSource::Builtin("circle_wind".into()), &["plant.cdd=0.1".into()])
//!     .unwrap_err();
//! assert!(err.to_string().contains("plant.cdd"));
//! # Ok::<(), neuroquad_sim::source::LoadError>(())
//! ```

use crate::error::ConfigError;
use crate::overrides;
use crate::scenario::{Scenario, BUILTINS};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A scenario's origin.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ScenarioSource {
    /// One of [`BUILTINS`] by name (`rossler`, `circle_wind`).
    Builtin(String),
    /// A TOML file.
    File(PathBuf),
    /// TOML text (a Python caller's string).
    Text(String),
}

impl ScenarioSource {
    /// How the command line reads a scenario argument: an existing file is a file; a built-in's
    /// name is the built-in even beside a folder of that name (`run circle_wind --out .` leaves
    /// `./circle_wind/`, which would otherwise hide it); any other folder is kept as a path so
    /// loading can say it is one; anything else is a built-in name.
    pub fn from_arg(arg: &str) -> ScenarioSource {
        let path = Path::new(arg);
        let builtin = BUILTINS.iter().any(|b| b.name == arg);
        if path.exists() && !(builtin && path.is_dir()) {
            ScenarioSource::File(path.to_path_buf())
        } else {
            ScenarioSource::Builtin(arg.to_string())
        }
    }

    /// The text a user would type to name this source again (a path, a built-in name; `-` for
    /// text, which has no name).
    pub fn display(&self) -> String {
        match self {
            ScenarioSource::Builtin(n) => n.clone(),
            ScenarioSource::File(p) => p.display().to_string(),
            ScenarioSource::Text(_) => "-".into(),
        }
    }
}

/// Why a scenario could not be loaded. Every variant is bad input; each names what to fix.
#[derive(Debug, Error)]
pub enum LoadError {
    /// Neither a file nor a built-in name.
    #[error("scenario `{name}`: no such file, and no built-in scenario of that name (built-ins: {builtins})")]
    Unknown {
        /// What was given.
        name: String,
        /// The built-in names, comma-separated.
        builtins: String,
    },
    /// A folder where a scenario file was expected.
    #[error("scenario `{}` is a directory, not a scenario file", .0.display())]
    Directory(PathBuf),
    /// The file could not be read.
    #[error("{}: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The text is not TOML.
    #[error("{origin}: {message}")]
    Syntax {
        /// The source's display text.
        origin: String,
        /// The parser's message, with the line and column.
        message: String,
    },
    /// An override cannot be applied, or the scenario is invalid; the
    /// inner error names the key (`plant.flap_angel_deg`, `airframe.mass_kg`).
    #[error("{origin}: {error}")]
    Invalid {
        /// The source's display text, or `override KEY=VALUE` for a failed override.
        origin: String,
        /// What is wrong, with the dotted key.
        error: ConfigError,
    },
}

impl LoadError {
    /// The dotted key the error is about, when there is one.
    pub fn key(&self) -> Option<&str> {
        match self {
            LoadError::Invalid { error, .. } => Some(&error.field),
            _ => None,
        }
    }
}

/// The TOML text of a source.
fn text_of(source: &ScenarioSource) -> Result<String, LoadError> {
    match source {
        ScenarioSource::Text(t) => Ok(t.clone()),
        ScenarioSource::File(p) if p.is_dir() => Err(LoadError::Directory(p.clone())),
        ScenarioSource::File(p) => crate::eval::files::read_input(p).map_err(|e| LoadError::Read {
            path: p.clone(),
            error: e,
        }),
        ScenarioSource::Builtin(name) => BUILTINS
            .iter()
            .find(|b| b.name == name)
            .map(|b| b.toml.to_string())
            .ok_or_else(|| LoadError::Unknown {
                name: name.clone(),
                builtins: BUILTINS
                    .iter()
                    .map(|b| b.name)
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
    }
}

/// The scenario's TOML value with `settings` (`KEY=VALUE`, in order) applied, not yet
/// validated: sweeps keep it as their base and set the varied keys on copies.
pub fn load_value(source: &ScenarioSource, settings: &[String]) -> Result<toml::Value, LoadError> {
    let text = text_of(source)?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| LoadError::Syntax {
        origin: source.display(),
        message: crate::error::toml_message(&text, &e),
    })?;
    let mut value = toml::Value::Table(table);
    for s in settings {
        overrides::apply_setting(&mut value, s).map_err(|e| LoadError::Invalid {
            origin: format!("override `{s}`"),
            error: e,
        })?;
    }
    Ok(value)
}

/// Load, override and validate a scenario: the one way every front end gets one.
pub fn load(source: &ScenarioSource, settings: &[String]) -> Result<Scenario, LoadError> {
    let invalid = |e: ConfigError| LoadError::Invalid {
        origin: source.display(),
        error: e,
    };
    if settings.is_empty() {
        // Parsing the text itself (not a re-rendered value) lets the error name the table of
        // a misspelt key from its position in the file.
        return Scenario::from_toml(&text_of(source)?).map_err(invalid);
    }
    Scenario::from_value(load_value(source, settings)?).map_err(|e| attribute(settings, e, source))
}

/// The error of an overridden scenario, attributed to the `KEY=VALUE` setting it is about, so
/// the message names the key the user wrote: the setting whose key is the error's key or
/// shares the longest leading path with it (`--set events[0].t_s=5` on a scenario without
/// events fails on `events[0].mass_scale`: the message starts with the override). An error no
/// setting touches (a key of the file itself) keeps the source as its origin.
fn attribute(settings: &[String], e: ConfigError, source: &ScenarioSource) -> LoadError {
    let steps = |k: &str| overrides::parse_path(k).unwrap_or_default();
    let field = steps(&e.field);
    let best = settings
        .iter()
        .filter_map(|s| {
            let key = s.split_once('=').map_or(s.as_str(), |(k, _)| k.trim());
            let shared = steps(key)
                .iter()
                .zip(&field)
                .take_while(|(a, b)| a == b)
                .count();
            (shared > 0).then_some((shared, s))
        })
        .max_by_key(|(n, _)| *n);
    LoadError::Invalid {
        origin: match best {
            Some((_, s)) => format!("override `{s}`"),
            None => source.display(),
        },
        error: e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_files_and_text_load_alike() {
        let b = load(&ScenarioSource::Builtin("rossler".into()), &[]).unwrap();
        let text = BUILTINS[0].toml;
        let t = load(&ScenarioSource::Text(text.into()), &[]).unwrap();
        assert_eq!(b, t);
        let e = load(&ScenarioSource::Builtin("nope".into()), &[]).unwrap_err();
        assert!(e.to_string().contains("rossler, circle_wind"), "{e}");
        let dir = std::env::temp_dir();
        let e = load(&ScenarioSource::File(dir), &[]).unwrap_err();
        assert!(matches!(e, LoadError::Directory(_)), "{e}");
    }

    #[test]
    fn overrides_are_validated_and_errors_name_the_key() {
        let src = ScenarioSource::Builtin("circle_wind".into());
        let sc = load(&src, &["plant.cd=0.08".into(), "seed=5".into()]).unwrap();
        assert_eq!((sc.plant.cd, sc.seed), (0.08, 5));
        let e = load(&src, &["plant.cd=-1".into()]).unwrap_err();
        assert_eq!(e.key(), Some("plant.cd"), "{e}");
        let e = load(&src, &["plnt.cd=1".into()]).unwrap_err();
        assert!(e.to_string().contains("plnt"), "{e}");
        let e = load(&src, &["events[3].t_s=1".into()]).unwrap_err();
        assert!(e.to_string().contains("events[3].t_s"), "{e}");
        let e = load(&ScenarioSource::Text("name = ".into()), &[]).unwrap_err();
        assert!(matches!(e, LoadError::Invalid { .. }), "{e}");
        let e = load_value(&ScenarioSource::Text("name = ".into()), &[]).unwrap_err();
        assert!(matches!(e, LoadError::Syntax { .. }), "{e}");
    }
}
