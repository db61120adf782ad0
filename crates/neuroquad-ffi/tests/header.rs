//! The committed header `include/neuroquad.h` is what cbindgen generates from this crate
//! today (cbindgen run as a library: CI needs no installed binary). Regenerate it with
//! `NQ_BLESS_HEADER=1 cargo test -p neuroquad-ffi --test header`.

use std::path::Path;

#[test]
fn committed_header_is_up_to_date() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen parses the crate");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let path = dir.join("include/neuroquad.h");
    if std::env::var_os("NQ_BLESS_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("write the header");
        return;
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    if committed != generated {
        let (c, g) = (
            String::from_utf8_lossy(&committed),
            String::from_utf8_lossy(&generated),
        );
        let first = c
            .lines()
            .zip(g.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(c.lines().count().min(g.lines().count()));
        panic!(
            "include/neuroquad.h is out of date (first difference at line {}: committed {:?}, generated {:?}); \
             regenerate with `NQ_BLESS_HEADER=1 cargo test -p neuroquad-ffi --test header`",
            first + 1,
            c.lines().nth(first),
            g.lines().nth(first)
        );
    }
}
