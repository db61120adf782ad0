//! The on-board estimator's right Jacobian of SO(3) in single precision against the same
//! function in double precision, at the rotations of one IMU sample (1e-5 to 0.3 rad): within
//! a few ulps of one everywhere. The closed form `(1 - cos a) / a²`, `(a - sin a) / a³`
//! cancels in f32 below about 0.1 rad, which the single-precision build takes by its series.
//!
//! `cargo test -p neuroquad-core-f32 --test jacobian -- --nocapture` prints the largest error.

use nalgebra::Vector3;

#[test]
fn the_right_jacobian_keeps_single_precision_at_an_imu_samples_angles() {
    let mut worst: (f64, f64) = (0.0, 0.0);
    for k in 0..=100 {
        // Log-spaced from 1e-5 to 0.3 rad, along a direction with every component.
        let a = 1e-5 * (3e4_f64).powf(f64::from(k) / 100.0);
        // The same input to both: the f32 rotation vector, widened.
        let phi = (Vector3::new(0.6, -0.48, 0.64) * a).map(|v| v as f32);
        let single = neuroquad_core_f32::estimator::right_jacobian(&phi);
        let double = neuroquad_core::estimator::right_jacobian(&phi.map(f64::from));
        let err = (single.map(f64::from) - double).abs().max();
        if err > worst.0 {
            worst = (err, a);
        }
    }
    println!("largest difference {:e} (at {:e} rad)", worst.0, worst.1);
    // Measured 1.4e-7 (at 0.12 rad, the closed form); the closed form at every angle gave
    // 7.8e-5 (at 2.4e-4 rad, 650 ulps).
    assert!(
        worst.0 < 4.0 * f64::from(f32::EPSILON),
        "{:e} at {:e} rad",
        worst.0,
        worst.1
    );
}
