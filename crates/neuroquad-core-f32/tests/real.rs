//! The single-precision build's own sine, cosine, tangent, arcsine and hypotenuse
//! (`real::single`) against the exact values (computed in f64): within 2 ulp (3 for the tangent
//! and the arcsine) over the angles a controller meets, and the special values as `libm` gives
//! them.

use neuroquad_core_f32::real::{self, single};

/// Distance in units in the last place of `want` (rounded to f32) between `got` and `want`.
fn ulps(got: f32, want: f64) -> f64 {
    let w = want as f32;
    let ulp = if w == 0.0 {
        f32::MIN_POSITIVE
    } else {
        f32::from_bits(w.abs().to_bits() + 1) - w.abs()
    };
    (f64::from(got) - want).abs() / f64::from(ulp)
}

#[test]
fn sincos_is_within_two_ulp_and_one_part_in_ten_million() {
    let (mut worst_ulp, mut worst_abs) = (0.0_f64, 0.0_f64);
    for i in -400_000..=400_000 {
        // Every angle a controller meets, yaw wound a few hundred turns included.
        let x = i as f32 * 2.5e-3 + 1e-4;
        let (s, c) = single::sincos(x);
        let (ws, wc) = (f64::from(x).sin(), f64::from(x).cos());
        worst_abs = worst_abs
            .max((f64::from(s) - ws).abs())
            .max((f64::from(c) - wc).abs());
        if ws.abs() > 1e-3 {
            worst_ulp = worst_ulp.max(ulps(s, ws));
        }
        if wc.abs() > 1e-3 {
            worst_ulp = worst_ulp.max(ulps(c, wc));
        }
        assert_eq!(real::sin(x).to_bits(), s.to_bits());
        assert_eq!(real::cos(x).to_bits(), c.to_bits());
    }
    println!("sincos on [-1000, 1000]: {worst_ulp:.2} ulp, {worst_abs:.2e} absolute");
    assert!(worst_ulp <= 2.0, "{worst_ulp} ulp");
    assert!(worst_abs <= 1.5e-7, "{worst_abs}");
}

#[test]
fn sincos_is_exact_at_zero_and_odd_in_the_sine() {
    assert_eq!(single::sincos(0.0), (0.0, 1.0));
    for x in [1e-30_f32, 1e-3, 0.3, 1.0, 2.0, 3.0, 100.0, 8191.0] {
        let (s, c) = single::sincos(x);
        let (sn, cn) = single::sincos(-x);
        assert_eq!(
            (sn.to_bits(), cn.to_bits()),
            ((-s).to_bits(), c.to_bits()),
            "{x}"
        );
    }
    // Beyond the reduction's range and not finite: libm's.
    for x in [1e5_f32, -3e7, f32::MAX, f32::INFINITY, f32::NAN] {
        let (s, c) = single::sincos(x);
        let (ls, lc) = libm::sincosf(x);
        assert!(
            s.to_bits() == ls.to_bits() || (s.is_nan() && ls.is_nan()),
            "{x}"
        );
        assert!(
            c.to_bits() == lc.to_bits() || (c.is_nan() && lc.is_nan()),
            "{x}"
        );
    }
}

#[test]
fn hypot_is_within_two_ulp_and_never_overflows_early() {
    let mut worst = 0.0_f64;
    for i in 1..2000 {
        for j in [0.0_f32, 1e-20, 1e-3, 0.7, 1.0, 3.0, 1e3, 1e20, 3e38] {
            let x = i as f32 * 0.37e-2;
            let want = f64::from(x).hypot(f64::from(j));
            let got = single::hypot(x, j);
            if want < f64::from(f32::MAX) {
                worst = worst.max(ulps(got, want));
            } else {
                assert_eq!(got, f32::INFINITY);
            }
            assert_eq!(got.to_bits(), single::hypot(-j, x).to_bits());
        }
    }
    println!("hypot: {worst:.2} ulp");
    assert!(worst <= 2.0, "{worst} ulp");
    assert_eq!(single::hypot(0.0, 0.0), 0.0);
    assert_eq!(single::hypot(f32::INFINITY, f32::NAN), f32::INFINITY);
    assert!(single::hypot(f32::NAN, 1.0).is_nan());
    assert_eq!(single::hypot(3e38, 3e38), f32::INFINITY);
}

#[test]
fn tan_and_asin_are_within_three_ulp() {
    let (mut tan_worst, mut asin_worst) = (0.0_f64, 0.0_f64);
    for i in -150_000..=150_000 {
        // Tilt limits and angles up to 1.5 rad (where the controllers take a tangent).
        let x = i as f32 * 1e-5;
        tan_worst = tan_worst.max(ulps(single::tan(x), f64::from(x).tan()));
        let u = i as f32 / 150_000.0;
        asin_worst = asin_worst.max(ulps(single::asin(u), f64::from(u).asin()));
    }
    println!("tan on [-1.5, 1.5]: {tan_worst:.2} ulp; asin on [-1, 1]: {asin_worst:.2} ulp");
    assert!(tan_worst <= 3.0 && asin_worst <= 3.0);
    assert!(single::asin(1.0 + 1e-7).is_nan() && single::asin(f32::NAN).is_nan());
    assert_eq!(single::asin(1.0), core::f32::consts::FRAC_PI_2);
    assert_eq!(single::asin(-0.0).to_bits(), (-0.0_f32).to_bits());
}
