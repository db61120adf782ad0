//! `se3`'s position integrator in single precision keeps the sum the double-precision one
//! keeps: a millimetre-scale increment added every step to a sum of metres would otherwise
//! round at the sum's spacing every step, and over a flight the errors add up.

use nalgebra::Vector3;
use neuroquad_core::params::QBALL_X4 as WIDE;
use neuroquad_core::se3::Se3Controller as Wide;
use neuroquad_core::Controller as _;
use neuroquad_core_f32::params::QBALL_X4 as SINGLE;
use neuroquad_core_f32::se3::Se3Controller as Single;
use neuroquad_core_f32::Controller as _;

/// The vehicle at rest at `pos`, holding the origin at 1 m: the same numbers in both
/// precisions (each `f32` widened exactly).
fn step_both(w: &mut Wide, s: &mut Single, pos: [f32; 3]) {
    let xs = neuroquad_core_f32::State::at_rest(Vector3::from(pos), 0.0);
    let xw = neuroquad_core::State::at_rest(Vector3::from(pos.map(f64::from)), 0.0);
    let rs = neuroquad_core_f32::RefWindow::constant(neuroquad_core_f32::RefPoint::hold(
        Vector3::new(0.0, 0.0, 1.0),
        0.0,
    ));
    let rw = neuroquad_core::RefWindow::constant(neuroquad_core::RefPoint::hold(
        Vector3::new(0.0, 0.0, 1.0),
        0.0,
    ));
    s.step(&xs, &rs, &Default::default()).expect("finite");
    w.step(&xw, &rw, &Default::default()).expect("finite");
}

#[test]
fn the_single_precision_integrator_keeps_the_double_precision_sum() {
    let mut w = Wide::from_params(WIDE);
    let mut s = Single::from_params(SINGLE);
    // Errors of a few millimetres to centimetres, changing every step (a wandering flight),
    // the sum growing to about 1 m s on x and falling on y; z near the floor of its error.
    let steps = 3000;
    for k in 0..steps {
        let a = (k % 97) as f32 * 1e-4;
        let pos = [0.01 + a, -0.02 + 0.5 * a, 1.0 + 0.003 - 0.3 * a];
        step_both(&mut w, &mut s, pos);
    }
    let (iw, is) = (w.integral(), s.integral());
    for i in 0..3 {
        let err = (f64::from(is[i]) - iw[i]).abs();
        // The increments themselves round (`Ts` is not exact in f32, nor `Ts e`): a relative
        // 1e-7 of the sum. A plain f32 running sum is off by 2e-6 here.
        let tol = 2e-7 * iw[i].abs().max(1e-3);
        println!(
            "axis {i}: f64 {:.9} m s, f32 {:.9} m s, {err:.2e} off",
            iw[i], is[i]
        );
        assert!(err <= tol, "axis {i}: {err:.3e} > {tol:.3e}");
    }
}
