//! Numbers as text in every file the evaluation writes (`timeseries.csv`, `sweep.csv`,
//! `comparison.csv`): the shortest text that reads back to the same f64 (ryu), so a reader can
//! re-check the dynamics or a statistic from the file. Integral values keep their `.0`
//! (`1.0`): a column reads back as floats. Non-finite values are `NaN`, `inf`, `-inf`. A zero
//! is `0.0` whatever its sign: the arithmetic gives `-0.0` where the flight's value is zero (an
//! Euler angle `asin(-r31)` of an exact `r31 = 0`, a sum started from `-0.0`, the additive
//! identity), and the sign of a zero says nothing about the flight; every other number reads
//! back to its bits.

/// Append the text of `v` to `out`, reusing `buf`.
pub fn push(out: &mut Vec<u8>, buf: &mut ryu::Buffer, v: f64) {
    if v.is_finite() {
        // `v + 0.0` is `v` for every number but `-0.0`, which it makes `+0.0`.
        out.extend_from_slice(buf.format_finite(v + 0.0).as_bytes());
    } else if v.is_nan() {
        out.extend_from_slice(b"NaN");
    } else if v > 0.0 {
        out.extend_from_slice(b"inf");
    } else {
        out.extend_from_slice(b"-inf");
    }
}

/// The text of `v`.
pub fn text(v: f64) -> String {
    let mut out = Vec::with_capacity(24);
    push(&mut out, &mut ryu::Buffer::new(), v);
    String::from_utf8(out).expect("ryu writes ASCII")
}

#[cfg(test)]
mod tests {
    use super::text;

    #[test]
    fn numbers_read_back_to_the_same_bits() {
        for v in [
            0.1,
            1.0 / 3.0,
            -2.5e-300,
            1e21,
            123_456_789.0,
            f64::MIN_POSITIVE,
        ] {
            let t = text(v);
            assert_eq!(t.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{t}");
        }
        assert_eq!(text(1.0), "1.0");
        assert_eq!((text(-0.0), text(0.0)), ("0.0".into(), "0.0".into()));
        assert_eq!(text(-5e-324), "-5e-324");
        assert_eq!(text(f64::NAN), "NaN");
        assert_eq!(text(f64::NEG_INFINITY), "-inf");
    }
}
