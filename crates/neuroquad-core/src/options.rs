//! Controller options declared once: one [`OptionDef`] row per key a controller is configured
//! with (its dotted key, unit, kind, range, feature group, what it does, and how to read and
//! write it on the configuration). A controller's table (`neural::OPTIONS`,
//! `se3_tuned::OPTIONS`, `indi::OPTIONS`, `se3::OPTIONS`) is the one place its options are
//! written: the scenario's `[controller.*]` tables are parsed and checked against it, the C
//! ABI's name-keyed setter and its checks use it, the reference page of the book is generated
//! from it and `summary.json`'s `params` are its rows' values.
//!
//! Options are grouped by feature: a feature beyond the core law is a sub-table with its own
//! `enabled` flag (`lag_compensation.enabled`, `lag_compensation.share`), and "off" is spelled
//! one way, `enabled = false`. A feature that needs another names it ([`OptionDef::needs`]); a
//! group's other keys are read only while its `enabled` is on ([`group_of`]).
//!
//! Every value is carried as an `f64` (a flag is 0 or 1, a choice its index in
//! [`Kind::Choice`], a count a whole number), so one table of rows serves a TOML file, a C
//! setter and a report alike without allocation.

use crate::real::{self, Real};

use core::fmt;

/// What kind of value an option takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A real number in [`OptionDef::range`].
    Real,
    /// A whole number in [`OptionDef::range`].
    Count,
    /// On (1) or off (0); `true` / `false` in a scenario.
    Flag,
    /// One of the names (its index); a string in a scenario.
    Choice(&'static [&'static str]),
}

/// An interval `lo .. hi`, each end open or closed; an infinite closed end allows infinity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Lower end.
    pub lo: Real,
    /// Whether `lo` itself is allowed.
    pub lo_closed: bool,
    /// Upper end.
    pub hi: Real,
    /// Whether `hi` itself is allowed.
    pub hi_closed: bool,
}

impl Bounds {
    /// `[lo, hi]`.
    pub const fn closed(lo: Real, hi: Real) -> Bounds {
        Bounds {
            lo,
            lo_closed: true,
            hi,
            hi_closed: true,
        }
    }

    /// `(lo, hi]`.
    pub const fn above(lo: Real, hi: Real) -> Bounds {
        Bounds {
            lo,
            lo_closed: false,
            hi,
            hi_closed: true,
        }
    }

    /// `(lo, hi)`.
    pub const fn open(lo: Real, hi: Real) -> Bounds {
        Bounds {
            lo,
            lo_closed: false,
            hi,
            hi_closed: false,
        }
    }

    /// `[lo, hi)`.
    pub const fn below(lo: Real, hi: Real) -> Bounds {
        Bounds {
            lo,
            lo_closed: true,
            hi,
            hi_closed: false,
        }
    }

    /// Whether `v` lies in the interval (NaN does not).
    pub fn contains(&self, v: Real) -> bool {
        let lo = if self.lo_closed {
            v >= self.lo
        } else {
            v > self.lo
        };
        let hi = if self.hi_closed {
            v <= self.hi
        } else {
            v < self.hi
        };
        lo && hi
    }
}

impl fmt::Display for Bounds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.lo_closed { '[' } else { '(' };
        let close = if self.hi_closed { ']' } else { ')' };
        let end = |f: &mut fmt::Formatter<'_>, v: Real| {
            if v == Real::INFINITY {
                f.write_str("inf")
            } else if v != 0.0 && !(1e-3..1e5).contains(&v.abs()) {
                write!(f, "{v:e}")
            } else {
                write!(f, "{v}")
            }
        };
        write!(f, "{open}")?;
        end(f, self.lo)?;
        f.write_str(", ")?;
        end(f, self.hi)?;
        write!(f, "{close}")
    }
}

/// One option of a controller's configuration `C`.
#[derive(Debug)]
pub struct OptionDef<C> {
    /// The key, dotted within the controller's table (`k1`, `lag_compensation.share`).
    pub key: &'static str,
    /// Its unit (`""` when dimensionless).
    pub unit: &'static str,
    /// What kind of value it takes.
    pub kind: Kind,
    /// How many numbers it holds: 1, or 3 for a per-axis value (`k1 = 0.8` or
    /// `k1 = [roll, pitch, yaw]`).
    pub len: usize,
    /// The names of its elements in `summary.json` when `len` is 3 (`k1_phi`).
    pub axes: [&'static str; 3],
    /// The values it may take (for [`Kind::Real`] and [`Kind::Count`]).
    pub range: Bounds,
    /// What it does, one sentence for the reference page.
    pub doc: &'static str,
    /// When this is a feature's `enabled` flag: the features of which one must be on too
    /// (their `enabled` keys); empty when it needs none.
    pub needs: &'static [&'static str],
    /// Its value (element `i`) in a configuration.
    pub get: fn(&C, usize) -> Real,
    /// Write its value (element `i`) into a configuration; the value has passed [`check`].
    pub set: fn(&mut C, usize, Real),
}

impl<C> Clone for OptionDef<C> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<C> Copy for OptionDef<C> {}

impl<C> OptionDef<C> {
    /// The feature group of the key (`lag_compensation` of `lag_compensation.share`), `None`
    /// for a key of the core law.
    pub fn group(&self) -> Option<&'static str> {
        group_of(self.key)
    }

    /// Whether this is its group's `enabled` flag.
    pub fn is_enabled_flag(&self) -> bool {
        self.key.ends_with(".enabled")
    }
}

/// The group of a dotted key: everything before the last `.`.
pub fn group_of(key: &'static str) -> Option<&'static str> {
    key.rfind('.').map(|i| &key[..i])
}

/// Why a value was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Refusal {
    /// A flag that is neither 0 nor 1.
    NotAFlag,
    /// A choice index out of range.
    NotAChoice(&'static [&'static str]),
    /// A count that is not a whole number.
    NotWhole,
    /// Outside the option's range.
    OutOfRange(Bounds),
    /// A feature on without any of the features it needs (their `enabled` keys).
    Needs(&'static [&'static str]),
    /// Two values that must agree do not (the message says how).
    Inconsistent(&'static str),
}

/// A refused option: its key, the element (for a per-axis value), the value and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptionError {
    /// The option's key.
    pub key: &'static str,
    /// The element of a per-axis value (`None` for a scalar).
    pub index: Option<usize>,
    /// The value refused.
    pub value: Real,
    /// Why.
    pub refusal: Refusal,
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::NotAFlag => f.write_str("must be true or false"),
            Refusal::NotAChoice(names) => {
                f.write_str("must be one of")?;
                for (i, n) in names.iter().enumerate() {
                    write!(f, "{}\"{n}\"", if i == 0 { " " } else { ", " })?;
                }
                Ok(())
            }
            Refusal::NotWhole => f.write_str("must be a whole number"),
            Refusal::OutOfRange(b) => write!(f, "must lie in {b}"),
            Refusal::Needs(keys) => {
                f.write_str("needs ")?;
                for (i, k) in keys.iter().enumerate() {
                    write!(f, "{}{k} = true", if i == 0 { "" } else { " or " })?;
                }
                Ok(())
            }
            Refusal::Inconsistent(why) => f.write_str(why),
        }
    }
}

impl fmt::Display for OptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key)?;
        if let Some(i) = self.index {
            write!(f, "[{i}]")?;
        }
        write!(f, ": {} (got {})", self.refusal, self.value)
    }
}

/// Check one value of `def` (element `index` of a per-axis value).
pub fn check<C>(def: &OptionDef<C>, index: Option<usize>, v: Real) -> Result<(), OptionError> {
    let err = |refusal| OptionError {
        key: def.key,
        index,
        value: v,
        refusal,
    };
    match def.kind {
        Kind::Flag if v != 0.0 && v != 1.0 => Err(err(Refusal::NotAFlag)),
        Kind::Choice(names) if !(v >= 0.0 && v < names.len() as Real && whole(v)) => {
            Err(err(Refusal::NotAChoice(names)))
        }
        Kind::Count if !whole(v) => Err(err(Refusal::NotWhole)),
        Kind::Real | Kind::Count if !def.range.contains(v) => {
            Err(err(Refusal::OutOfRange(def.range)))
        }
        _ => Ok(()),
    }
}

/// Whether `v` is a whole number.
fn whole(v: Real) -> bool {
    real::trunc(v) == v
}

/// The row of `key` in `table`.
pub fn find<'a, C>(table: &'a [OptionDef<C>], key: &str) -> Option<&'a OptionDef<C>> {
    table.iter().find(|d| d.key == key)
}

/// Whether `group`'s feature is on in `c` (a group without an `enabled` flag always is).
pub fn group_on<C>(table: &[OptionDef<C>], c: &C, group: Option<&str>) -> bool {
    let Some(group) = group else {
        return true;
    };
    table
        .iter()
        .find(|d| d.is_enabled_flag() && d.group() == Some(group))
        .is_none_or(|d| (d.get)(c, 0) == 1.0)
}

/// Whether the flag `key` is on in `c`.
fn flag_on<C>(table: &[OptionDef<C>], c: &C, key: &str) -> bool {
    find(table, key).is_some_and(|d| (d.get)(c, 0) == 1.0)
}

/// Check every value of `c` that is read (the keys of a feature that is off are not), and that
/// every feature on has one of the features it needs.
pub fn check_all<C>(table: &[OptionDef<C>], c: &C) -> Result<(), OptionError> {
    for def in table {
        if !def.is_enabled_flag() && !group_on(table, c, def.group()) {
            continue;
        }
        for i in 0..def.len {
            let index = (def.len > 1).then_some(i);
            check(def, index, (def.get)(c, i))?;
        }
        if def.is_enabled_flag()
            && (def.get)(c, 0) == 1.0
            && !def.needs.is_empty()
            && !def.needs.iter().any(|k| flag_on(table, c, k))
        {
            return Err(OptionError {
                key: def.key,
                index: None,
                value: 1.0,
                refusal: Refusal::Needs(def.needs),
            });
        }
    }
    Ok(())
}

/// The number of `f64` slots the table's values take (the sum of the rows' `len`).
pub const fn slots<C>(table: &[OptionDef<C>]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < table.len() {
        n += table[i].len;
        i += 1;
    }
    n
}

/// Visit every value of `c` under its `summary.json` name: the key with `.` as `_`, a per-axis
/// element with its axis appended (`k1_phi`). `buf` holds the name while it is visited.
pub fn visit_values<C>(table: &[OptionDef<C>], c: &C, visit: &mut dyn FnMut(&str, Real)) {
    let mut buf = [0u8; 96];
    for def in table {
        for i in 0..def.len {
            let mut n = 0;
            for b in def.key.bytes() {
                if n < buf.len() {
                    buf[n] = if b == b'.' { b'_' } else { b };
                    n += 1;
                }
            }
            if def.len > 1 {
                for b in core::iter::once(b'_').chain(def.axes[i].bytes()) {
                    if n < buf.len() {
                        buf[n] = b;
                        n += 1;
                    }
                }
            }
            // Keys are ASCII, so the bytes written are valid UTF-8.
            let name = core::str::from_utf8(&buf[..n]).unwrap_or(def.key);
            visit(name, (def.get)(c, i));
        }
    }
}

/// One row of a table, written as
/// `opt!(key, unit, Real | Count, range, doc, |c| c.field)` for a scalar (reading and writing
/// the field; a count's field is a `u32`), `opt!(key, Flag, needs [keys], doc, |c| c.field)`
/// for a feature's flag (a `bool` field), or
/// `opt!(key, unit, Axes, range, axes [a, b, c], doc, |c| c.field)` for a per-axis
/// `[f64; 3]` field.
#[macro_export]
macro_rules! opt {
    // A flag held as bool; `needs [...]` names the features one of which it needs.
    ($key:expr, Flag, needs [$($need:literal),*], $doc:expr, |$c:ident| $($f:tt)+) => {
        $crate::options::OptionDef {
            key: $key, unit: "", kind: $crate::options::Kind::Flag, len: 1, axes: ["", "", ""],
            range: $crate::options::Bounds::closed(0.0, 1.0), doc: $doc, needs: &[$($need),*],
            get: |$c, _| ($($f)+) as u8 as Real,
            set: |$c, _, v| $($f)+ = v == 1.0,
        }
    };
    // A real number.
    ($key:expr, $unit:literal, Real, $range:expr, $doc:expr, |$c:ident| $($f:tt)+) => {
        $crate::options::OptionDef {
            key: $key, unit: $unit, kind: $crate::options::Kind::Real, len: 1, axes: ["", "", ""],
            range: $range, doc: $doc, needs: &[],
            get: |$c, _| $($f)+,
            set: |$c, _, v| $($f)+ = v,
        }
    };
    // A whole number held as u32.
    ($key:expr, $unit:literal, Count, $range:expr, $doc:expr, |$c:ident| $($f:tt)+) => {
        $crate::options::OptionDef {
            key: $key, unit: $unit, kind: $crate::options::Kind::Count, len: 1, axes: ["", "", ""],
            range: $range, doc: $doc, needs: &[],
            get: |$c, _| $($f)+ as Real,
            set: |$c, _, v| $($f)+ = v as u32,
        }
    };
    // A per-axis real number held as [f64; 3].
    ($key:expr, $unit:literal, Axes, $range:expr, axes [$a:literal, $b:literal, $d:literal], $doc:expr, |$c:ident| $($f:tt)+) => {
        $crate::options::OptionDef {
            key: $key, unit: $unit, kind: $crate::options::Kind::Real, len: 3, axes: [$a, $b, $d],
            range: $range, doc: $doc, needs: &[],
            get: |$c, i| $($f)+[i],
            set: |$c, i, v| $($f)+[i] = v,
        }
    };
}

/// `a` followed by `b` (`O = N + M`, checked at compile time): a table made of shared rows
/// (the lap learner's) and a controller's own.
pub const fn concat<C, const N: usize, const M: usize, const O: usize>(
    a: &[OptionDef<C>; N],
    b: &[OptionDef<C>; M],
) -> [OptionDef<C>; O] {
    assert!(O == N + M && N > 0, "concat: O must be N + M, N > 0");
    let mut out = [a[0]; O];
    let mut i = 0;
    while i < O {
        out[i] = if i < N { a[i] } else { b[i - N] };
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_print_and_contain_as_written() {
        let b = Bounds::below(0.0, 1.0);
        assert!(b.contains(0.0) && !b.contains(1.0) && !b.contains(Real::NAN));
        let inf = Bounds::above(0.0, Real::INFINITY);
        assert!(inf.contains(Real::INFINITY) && !inf.contains(0.0));
        let mut s = heapless_string();
        core::fmt::write(&mut s, format_args!("{b} {inf}")).unwrap();
        assert_eq!(s.as_str(), "[0, 1) (0, inf]");
    }

    /// A fixed buffer for `Display` in a `no_std` test.
    struct Buf {
        b: [u8; 64],
        n: usize,
    }
    impl Buf {
        fn as_str(&self) -> &str {
            core::str::from_utf8(&self.b[..self.n]).unwrap()
        }
    }
    impl core::fmt::Write for Buf {
        fn write_str(&mut self, s: &str) -> core::fmt::Result {
            self.b[self.n..self.n + s.len()].copy_from_slice(s.as_bytes());
            self.n += s.len();
            Ok(())
        }
    }
    fn heapless_string() -> Buf {
        Buf { b: [0; 64], n: 0 }
    }
}
