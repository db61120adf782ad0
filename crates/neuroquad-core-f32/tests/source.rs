//! The core's source names its float `Real` and its functions `real::`, so that it builds in
//! both precisions: no line of code (comments aside) under `crates/neuroquad-core/src` writes
//! the word `f64` or calls `libm::` directly, except `real.rs`, which chooses. A file written
//! in `f64` would still compile here, in double precision inside the single-precision build.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// Whether `line` holds `word` as a whole word, or as a literal's suffix (`0.5f64`,
/// `0.5_f64`: the type all the same).
fn has_word(line: &str, word: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    line.match_indices(word).any(|(i, _)| {
        let head = &line[..i];
        let suffix = head.ends_with(|c: char| c.is_ascii_digit())
            || (head.ends_with('_')
                && head[..head.len() - 1].ends_with(|c: char| c.is_ascii_digit()));
        let starts = suffix || !head.ends_with(ident);
        starts && !line[i + word.len()..].starts_with(ident)
    })
}

#[test]
fn the_core_names_real_not_f64() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../neuroquad-core/src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    assert!(
        files.len() > 30,
        "{} files under {}",
        files.len(),
        src.display()
    );
    let mut bad = Vec::new();
    for f in &files {
        if f.file_name().is_some_and(|n| n == "real.rs") {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if has_word(code, "f64") || code.contains("libm::") {
                bad.push(format!("{}:{}: {}", f.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "write `Real` and `real::` instead:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_check_sees_what_it_must() {
    assert!(has_word("let x: f64 = 1.0;", "f64"));
    assert!(has_word("[0.0f64; 3]", "f64"));
    assert!(has_word("1.0_f64.to_radians()", "f64"));
    assert!(has_word("f64::MAX", "f64"));
    assert!(!has_word("let x: Real = 1.0;", "f64"));
    assert!(!has_word("to_f64()", "f64"));
    assert!(!has_word("maxf64", "f64"));
}
