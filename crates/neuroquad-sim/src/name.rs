//! Names that become paths: a scenario's `name` (`OUT/<scenario>/`), a controller's name (a
//! comparison's `OUT/<scenario>/<controller>/`, including a Python controller's `name`), a
//! frontier axis (`OUT/<axis>/`). Every one is checked here, where it enters the library, so
//! every front end refuses the same names with the same message.
//!
//! A name is 1 to [`MAX_NAME`] bytes of ASCII letters, digits, `_`, `-` and `.`, and does not
//! start with `.` (hidden names are where the writers keep their temporaries, and `.`/`..`
//! are not folders of their own) or `-` (it would read as a flag on a command line). So a name
//! is never empty, never holds a separator, and always names one new entry of its folder.
//!
//! ```
//! use neuroquad_sim::name::check_name;
//!
//! assert!(check_name("name", "circle_wind").is_ok());
//! for bad in ["", ".", "..", "../x", "a/b", "-dash", ".hidden", "a b"] {
//!     assert!(check_name("name", bad).unwrap_err().to_string().starts_with("name"));
//! }
//! ```

use crate::error::ConfigError;

/// Longest name, bytes: it names a folder (file systems allow 255 bytes; the staging folder
/// beside it adds about 30).
pub const MAX_NAME: usize = 64;

/// Check `name`, the value of `key` (which the error names), as a name that becomes a path.
pub fn check_name(key: &str, name: &str) -> Result<(), ConfigError> {
    let bad = |why: String| {
        Err(ConfigError::new(
            key,
            format!("`{}`: {why} (it names a folder)", name.escape_debug()),
        ))
    };
    if name.is_empty() {
        return bad("must not be empty".into());
    }
    if name.len() > MAX_NAME {
        return bad(format!("is {} bytes long; at most {MAX_NAME}", name.len()));
    }
    if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
    {
        return bad("may only contain letters, digits, '_', '-' and '.'".into());
    }
    if name.starts_with('.') {
        return bad("must not start with '.' (`.` and `..` are not folders of their own)".into());
    }
    if name.starts_with('-') {
        return bad("must not start with '-' (it would read as a flag)".into());
    }
    Ok(())
}
