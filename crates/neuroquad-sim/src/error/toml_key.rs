//! The dotted key of a value in TOML text, found from the value's byte position: what a
//! message names when the parser refuses a value and says only where it is. It reads the text
//! up to the value as TOML does: table headers (`[plant]`, `[[events]]` numbered
//! `events[1]`), dotted and quoted keys, inline tables (`actuators = { time_constant_s = .. }`)
//! and arrays (`gains = [1.0, ..]` numbered `gains[1]`) nested to any depth, strings of the four
//! kinds and comments, so a `[` or `=` inside a string or a comment is no structure.

use std::collections::HashMap;

/// One open inline table or array, innermost last.
enum Frame {
    /// An inline table: the dotted key it is the value of.
    Table(String),
    /// An array: the dotted key it is the value of, and the index of the current element.
    Array(String, usize),
}

/// What the reader expects next.
#[derive(Clone, Copy, PartialEq)]
enum Expect {
    /// A key (or, outside any inline frame, a table header).
    Key,
    /// A value (after `=`, or an array's element).
    Value,
    /// What follows a value: a separator, a closing bracket or the line's end.
    After,
}

/// The dotted key of the value that starts at byte `at` of `text` (`actuators.time_constant_s`,
/// `events[1].t_s`, `gains[2]`), or `None` where `at` is not where a value starts.
pub(super) fn key_at(text: &str, at: usize) -> Option<String> {
    let b = text.as_bytes();
    let at = at.min(b.len());
    let mut table = String::new();
    let mut arrays: HashMap<String, usize> = HashMap::new();
    let mut frames: Vec<Frame> = Vec::new();
    let mut key: Vec<String> = Vec::new();
    let mut expect = Expect::Key;
    let mut i = 0;
    while i < at {
        let c = b[i];
        match c {
            b' ' | b'\t' | b'\r' => i += 1,
            b'#' => i = line_end(b, i),
            b'\n' => {
                if frames.is_empty() {
                    key.clear();
                    expect = Expect::Key;
                }
                i += 1;
            }
            b'[' if expect == Expect::Key && frames.is_empty() => {
                let double = b.get(i + 1) == Some(&b'[');
                let (segments, end) = header(text, i + if double { 2 } else { 1 })?;
                key.clear();
                if double {
                    // The array's own name is numbered by this new element, not its last.
                    let (last, parents) = segments.split_last()?;
                    table = resolve(parents, &arrays);
                    if !table.is_empty() {
                        table.push('.');
                    }
                    table.push_str(last);
                    let n = arrays.entry(table.clone()).or_insert(0);
                    *n += 1;
                    table = format!("{table}[{}]", *n - 1);
                } else {
                    table = resolve(&segments, &arrays);
                }
                i = end;
            }
            b'=' if expect == Expect::Key => {
                expect = Expect::Value;
                i += 1;
            }
            b'{' if expect == Expect::Value => {
                frames.push(Frame::Table(full(&table, &frames, &key)));
                key.clear();
                expect = Expect::Key;
                i += 1;
            }
            b'[' if expect == Expect::Value => {
                frames.push(Frame::Array(full(&table, &frames, &key), 0));
                key.clear();
                i += 1;
            }
            b',' => {
                match frames.last_mut() {
                    Some(Frame::Array(_, n)) => {
                        *n += 1;
                        expect = Expect::Value;
                    }
                    Some(Frame::Table(_)) => {
                        key.clear();
                        expect = Expect::Key;
                    }
                    None => return None,
                }
                i += 1;
            }
            b'}' | b']' => {
                frames.pop()?;
                expect = Expect::After;
                i += 1;
            }
            b'.' if expect == Expect::Key => i += 1,
            b'"' | b'\'' => {
                let (content, end) = string(text, i)?;
                if expect == Expect::Key {
                    key.push(content);
                } else {
                    expect = Expect::After;
                }
                i = end;
            }
            _ => {
                let end = bare_end(b, i);
                if end == i {
                    return None;
                }
                if expect == Expect::Key {
                    key.extend(text[i..end].split('.').map(str::to_string));
                } else {
                    expect = Expect::After;
                }
                i = end;
            }
        }
    }
    (expect == Expect::Value).then(|| match frames.last() {
        Some(Frame::Array(base, n)) => format!("{base}[{n}]"),
        _ => full(&table, &frames, &key),
    })
}

/// The key `key` within the innermost open inline table, or else within `table`.
fn full(table: &str, frames: &[Frame], key: &[String]) -> String {
    let base = match frames.last() {
        Some(Frame::Table(base)) => base.as_str(),
        Some(Frame::Array(base, n)) => return format!("{base}[{n}]"),
        None => table,
    };
    let key = key.join(".");
    if base.is_empty() {
        key
    } else {
        format!("{base}.{key}")
    }
}

/// A header's dotted path with each array of tables it passes through numbered by its latest
/// element (`[events.detail]` after two `[[events]]` is `events[1].detail`).
fn resolve(segments: &[String], arrays: &HashMap<String, usize>) -> String {
    let mut path = String::new();
    for s in segments {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(s);
        if let Some(n) = arrays.get(&path) {
            path = format!("{path}[{}]", n - 1);
        }
    }
    path
}

/// A table header's key segments, read from `start` (after the `[` or `[[`), and the byte
/// after its closing bracket(s).
fn header(text: &str, start: usize) -> Option<(Vec<String>, usize)> {
    let b = text.as_bytes();
    let mut segments = Vec::new();
    let mut i = start;
    while i < b.len() {
        match b[i] {
            b' ' | b'\t' | b'.' => i += 1,
            b']' => {
                let end = if b.get(i + 1) == Some(&b']') {
                    i + 2
                } else {
                    i + 1
                };
                return Some((segments, end));
            }
            b'"' | b'\'' => {
                let (content, end) = string(text, i)?;
                segments.push(content);
                i = end;
            }
            _ => {
                let end = bare_end(b, i);
                if end == i {
                    return None;
                }
                segments.extend(text[i..end].split('.').map(str::to_string));
                i = end;
            }
        }
    }
    None
}

/// A string starting at `start` (basic, literal, or either multi-line), its content as written
/// (escapes kept), and the byte after its closing quote(s).
fn string(text: &str, start: usize) -> Option<(String, usize)> {
    let b = text.as_bytes();
    let q = b[start];
    let triple = b.get(start..start + 3) == Some(&[q, q, q][..]);
    let open = if triple { 3 } else { 1 };
    let mut i = start + open;
    while i < b.len() {
        if b[i] == b'\\' && q == b'"' {
            i += 2;
            continue;
        }
        if b[i] == b'\n' && !triple {
            return None;
        }
        if b[i] == q && (!triple || b.get(i..i + 3) == Some(&[q, q, q][..])) {
            // A multi-line string may end in up to two quotes of its own before the closing three.
            let mut close = i + open;
            while triple && b.get(close) == Some(&q) && close < i + 5 {
                close += 1;
            }
            return Some((text[start + open..close - open].to_string(), close));
        }
        i += 1;
    }
    None
}

/// The end of a bare key or a bare value (a number, a boolean, a date) starting at `start`.
fn bare_end(b: &[u8], start: usize) -> usize {
    let mut i = start;
    while i < b.len()
        && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'_' | b'-' | b'+' | b'.' | b':'))
    {
        i += 1;
    }
    i
}

/// The byte of the newline that ends the line holding `i` (or the text's end).
fn line_end(b: &[u8], i: usize) -> usize {
    b[i..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(b.len(), |n| i + n)
}

#[cfg(test)]
mod tests {
    use super::key_at;

    /// The key of the value at the first `@` of `text` (the `@` removed).
    fn key(text: &str) -> Option<String> {
        let at = text.find('@').unwrap();
        key_at(&text.replacen('@', "", 1), at)
    }

    #[test]
    fn keys_of_tables_inline_tables_and_arrays() {
        let k = |t| key(t).unwrap();
        assert_eq!(k("cd = @1"), "cd");
        assert_eq!(k("[plant]\ncd = @1"), "plant.cd");
        assert_eq!(k("[ plant . \"x.y\" ]  # c [z]\nk = @1"), "plant.x.y.k");
        assert_eq!(k("a.b = @1"), "a.b");
        assert_eq!(
            k("actuators = { time_constant_s = @1e400 }"),
            "actuators.time_constant_s"
        );
        assert_eq!(
            k("plant = { a = 1, actuators = { tau = 2, t = @1 } }"),
            "plant.actuators.t"
        );
        assert_eq!(k("[x]\ng = [1, [2, 3], @4]"), "x.g[2]");
        assert_eq!(k("g = [\n  1, # ,,]\n  2,\n  @3\n]"), "g[2]");
        assert_eq!(k("e = [{ t = 1 }, { t = @2 }]"), "e[1].t");
        assert_eq!(k("[[e]]\nt = 1\n[[e]]\nt = @2"), "e[1].t");
        assert_eq!(k("[[e]]\n[[e]]\n[e.d]\nt = @2"), "e[1].d.t");
        assert_eq!(k("[[e]]\n[[e.f]]\n[[e]]\n[[e.f]]\nt = @2"), "e[1].f[0].t");
        assert_eq!(
            k("s = \"a = [\\\" {\"\nm = '''x\n[y]\nz = '''\nl = 'q = {'\nv = @1"),
            "v"
        );
        assert_eq!(k("m = \"\"\"x\"\"\"\"\"\nv = @1"), "v");
        // Not where a value starts: no key.
        assert_eq!(key("@cd = 1"), None);
        assert_eq!(key("cd = 1 @"), None);
    }
}
