//! Tests of the interval's deltas, their rebias and their Jacobians (the parent module).

extern crate std;
use super::*;
use crate::estimator::propagate::step;
use nalgebra::SMatrix;

fn sample(g: [Real; 3], a: [Real; 3], dt: Real) -> ImuSample {
    ImuSample {
        gyro: Vector3::from(g),
        accel: Vector3::from(a),
        dt,
    }
}

#[test]
fn a_restarted_interval_is_a_started_one() {
    let (bg, ba, a) = (
        Vector3::new(0.01, -0.02, 0.003),
        Vector3::new(-0.1, 0.2, -0.05),
        Vector3::new(0.3, -0.4, 9.7),
    );
    // An interval that has accumulated something, restarted in place.
    let mut d = Delta::start(&Vector3::zeros(), &Vector3::zeros(), &a);
    let s = sample([0.5, -0.2, 0.1], [0.2, 0.1, 9.9], 0.002);
    d.add(&s, &s);
    d.add(&s, &s);
    assert_ne!(d, Delta::start(&bg, &ba, &a));
    d.restart(&bg, &ba, &a);
    let want = Delta::start(&bg, &ba, &a);
    assert_eq!(std::format!("{d:?}"), std::format!("{want:?}"));
    assert_eq!(d, want);
}

fn state() -> Nominal {
    Nominal {
        p: Vector3::new(0.3, -0.2, 1.1),
        v: Vector3::new(0.7, -0.4, 0.2),
        q: UnitQuaternion::from_euler_angles(0.3, -0.2, 1.4),
        bg: Vector3::new(0.01, -0.02, 0.03),
        ba: Vector3::new(0.1, 0.05, -0.2),
    }
}

fn samples() -> [ImuSample; 6] {
    core::array::from_fn(|k| {
        let s = k as Real;
        sample(
            [0.9 + 0.1 * s, -1.3 + 0.2 * s, 2.0 - 0.1 * s],
            [1.5 - 0.2 * s, -2.0 + 0.3 * s, 10.3 - 0.1 * s],
            0.002,
        )
    })
}

#[test]
fn the_small_angle_exponential_is_the_exponential() {
    for phi in [
        Vector3::new(1e-3, -2e-3, 5e-4),
        Vector3::new(0.03, -0.02, 0.02),
        Vector3::new(0.2, 0.1, -0.3),
    ] {
        let a = exp_small(&phi);
        let b = UnitQuaternion::from_scaled_axis(phi);
        assert!((a.coords - b.coords).abs().max() < 1e-16, "{phi}");
    }
}

#[test]
fn the_interval_series_are_the_closed_forms() {
    // The log and the right Jacobian of one interval's rotation by their series, against
    // nalgebra's log and the closed form, from a still vehicle's turn to the switch (0.1
    // rad) and beyond; both signs of the quaternion's scalar.
    for phi in [
        Vector3::new(1e-6, -2e-6, 5e-7),
        Vector3::new(3e-3, -2e-3, 2e-3),
        Vector3::new(0.06, -0.05, 0.04),
        Vector3::new(0.2, 0.1, -0.3),
    ] {
        let q = UnitQuaternion::from_scaled_axis(phi);
        let flipped = UnitQuaternion::new_unchecked(-q.into_inner());
        for q in [q, flipped] {
            let (a, b) = (log_small(&q), q.scaled_axis());
            // f32: 4.2e-8 of |φ| measured (at 0.06 rad), against 2 ulps.
            assert!(
                (a - b).abs().max() < 1e-16 + crate::real::ulps(1e-15, 2.0) * b.norm(),
                "{phi}: {a} {b}"
            );
        }
        // The closed form's `(1 − cos a)/a²` cancels: its own rounding (6.5e-15 measured at
        // 4 mrad) is the larger part of the difference.
        let (a, b) = (right_jacobian_small(&phi), right_jacobian(&phi));
        // In f32 the closed form takes only the last angle (`right_jacobian`'s series below
        // 0.1 rad): the same numbers, 0 measured.
        assert!(
            (a - b).abs().max() < 2e-14,
            "{phi}: {}",
            (a - b).abs().max()
        );
    }
}

#[test]
fn the_jacobian_times_a_vector_is_the_matrix_times_it() {
    // Below and above the series' switch (0.1 rad), against the matrix of the same series
    // and the closed form.
    let v = Vector3::new(0.3, -1.2, 0.7);
    for phi in [
        Vector3::new(1e-6, -2e-6, 5e-7),
        Vector3::new(0.03, -0.02, 0.02),
        Vector3::new(0.2, 0.1, -0.3),
    ] {
        let a = right_jacobian_times(&phi, &v);
        let b = right_jacobian_small(&phi) * v;
        // Entries of order one, a few roundings apart: f32 1.2e-7 (1 ulp) measured, both.
        assert!(
            (a - b).abs().max() < crate::real::ulps(1e-15, 4.0),
            "{phi}: {a} {b}"
        );
        let c = right_jacobian(&phi) * v;
        assert!((a - c).abs().max() < crate::real::ulps(3e-14, 4.0), "{phi}");
    }
}

#[test]
fn an_empty_interval_rebiased_is_one_started_with_the_new_bias() {
    let x0 = state();
    let accel = Vector3::new(0.4, -0.3, 9.9);
    let (bg1, ba1) = (x0.bg * 2.0, x0.ba * 3.0);
    let mut d = Delta::start(&x0.bg, &x0.ba, &accel);
    d.rebias(&bg1, &ba1, &accel);
    assert_eq!(d, Delta::start(&bg1, &ba1, &accel));
}

#[test]
fn the_accumulated_interval_is_the_per_sample_steps_composed() {
    // Five samples through the per-sample filter's nominal step and through one interval:
    // the same state (same rule, same bias), to rounding.
    let s = samples();
    let x0 = state();
    let mut x = x0;
    let mut d = Delta::start(&x0.bg, &x0.ba, &s[0].accel);
    for k in 1..6 {
        x = step(&x, &s[k - 1], &s[k], 10.0).0;
        d.add(&s[k - 1], &s[k]);
    }
    let y = d.apply(&x0, 10.0);
    let e = x.difference(&y);
    std::println!("largest difference {:e}", e.abs().max());
    // f32: 1.2e-7 (1 ulp of the state's order-one numbers) measured.
    assert!(e.abs().max() < crate::real::ulps(1e-14, 4.0), "{e}");
    assert_eq!(d.samples, 5);
    // Five sums of 2 ms, each within half an ulp of 0.01 (9.3e-10): f32 9.3e-10 measured.
    assert!((d.dt - 0.01).abs() < crate::real::ulps(1e-15, 0.02));
}

/// The biases of `x0` moved by about 0.01 rad/s and 0.05 m/s^2, after the fact.
fn biases_moved(x0: &Nominal) -> (Vector3<Real>, Vector3<Real>) {
    (
        x0.bg + Vector3::new(0.01, -0.005, 0.008),
        x0.ba + Vector3::new(-0.05, 0.03, 0.04),
    )
}

#[test]
fn rebias_matches_accumulating_with_the_new_bias() {
    // A bias change of about 0.01 rad/s and 0.05 m/s^2 after the fact (a thousand times
    // what one fusion moves the estimate): first order leaves second-order residues.
    let s = samples();
    let x0 = state();
    let (bg1, ba1) = biases_moved(&x0);
    let mut d = Delta::start(&x0.bg, &x0.ba, &s[0].accel);
    let mut want = Delta::start(&bg1, &ba1, &s[0].accel);
    for k in 1..6 {
        d.add(&s[k - 1], &s[k]);
        want.add(&s[k - 1], &s[k]);
    }
    let before = (d.dv - want.dv).norm();
    d.rebias(&bg1, &ba1, &s[5].accel);
    let dv = (d.dv - want.dv).norm();
    let dp = (d.dp - want.dp).norm();
    let dq = (d.dq.inverse() * want.dq).angle();
    std::println!("rebias residues dv {dv:e} (was {before:e}) dp {dp:e} dq {dq:e}");
    // Measured: dv 0.1 % of the change, dp 4e-9 m, dq 1.3e-7 rad (0.1 % of the 1.3e-4 rad
    // the gyro-bias change turns over the interval).
    assert!(dv < 2e-3 * before && dp < 1e-8 && dq < 3e-7);
}

#[test]
fn the_deltas_rebiased_alone_are_rebias_but_for_the_next_trapezoids_start() {
    let s = samples();
    let x0 = state();
    let (bg1, ba1) = biases_moved(&x0);
    let mut d = Delta::start(&x0.bg, &x0.ba, &s[0].accel);
    for n in 0..6 {
        if n > 0 {
            d.add(&s[n - 1], &s[n]);
        }
        let mut full = d;
        full.rebias(&bg1, &ba1, &s[n].accel);
        let mut deltas = d;
        assert!(deltas.rebias_deltas(&bg1, &ba1));
        assert_eq!(deltas.last, d.last, "{n} samples");
        assert_eq!(
            Delta {
                last: full.last,
                ..deltas
            },
            full,
            "{n} samples"
        );
        // The start of the next trapezoid: the last reading, bias removed, in the start
        // frame.
        let start = if n == 0 {
            Delta::start(&bg1, &ba1, &s[0].accel).last
        } else {
            full.dq * (s[n].accel - ba1)
        };
        assert_eq!(full.last, start, "{n} samples");
        // Taken with these biases already: nothing changes.
        assert!(!deltas.rebias_deltas(&bg1, &ba1));
        assert_eq!(
            Delta {
                last: full.last,
                ..deltas
            },
            full
        );
        assert_eq!(d.samples, n as u32);
        // `rebias` with the biases unchanged leaves everything alone, `last` too, whatever
        // reading it is given.
        let mut again = full;
        again.rebias(&bg1, &ba1, &s[(n + 1) % s.len()].accel);
        assert_eq!(again, full, "{n} samples");
    }
}

#[test]
fn jacobian_matches_central_finite_differences() {
    // The bias columns are first order in the interval, the others exact: the difference
    // from finite differences of the interval step is measured per block.
    let s = samples();
    let x = state();
    let acc = |x: &Nominal| {
        let mut d = Delta::start(&x.bg, &x.ba, &s[0].accel);
        for k in 1..6 {
            d.add(&s[k - 1], &s[k]);
        }
        d
    };
    let d0 = acc(&x);
    let x1 = d0.apply(&x, 10.0);
    let f = d0.transition(&x).matrix();
    // The step balances truncation (eps²) against rounding (ulp / eps): in f32 it is near
    // the cube root of its epsilon, where both are about 3e-5.
    let eps = if cfg!(feature = "f32") { 4e-3 } else { 1e-6 };
    let mut worst_state: Real = 0.0;
    let mut worst_bias: Real = 0.0;
    for j in 0..N_ERR {
        let mut dx = SMatrix::<Real, N_ERR, 1>::zeros();
        dx[j] = eps;
        let (xp, xm) = (x.inject(&dx), x.inject(&(-dx)));
        let col = (x1.difference(&acc(&xp).apply(&xp, 10.0))
            - x1.difference(&acc(&xm).apply(&xm, 10.0)))
            / (2.0 * eps);
        let err = (col - f.column(j)).abs().max();
        if j < IBG {
            worst_state = worst_state.max(err);
        } else {
            worst_bias = worst_bias.max(err);
        }
    }
    std::println!("largest Jacobian error: state columns {worst_state:e}, bias {worst_bias:e}");
    // f32: 2.1e-5 measured, the differences' rounding (ulp / eps = 3e-5, 250 ulps).
    assert!(
        worst_state < crate::real::ulps(1e-7, 400.0),
        "{worst_state:e}"
    );
    // Bias columns are of order 0.01 (Δt) and 1e-4 (Δt²): first-order terms within 2e-5;
    // in f32 the same rounding floor (1.4e-5 measured).
    assert!(
        worst_bias < crate::real::ulps(2e-5, 400.0),
        "{worst_bias:e}"
    );
}

#[test]
fn the_first_product_across_columns_is_the_one_by_columns_bit_for_bit() {
    // The host's form against the flight controller's, on a full SPD covariance (every
    // block coupled, with negative entries) and on the propagated one.
    let s = samples();
    let x = state();
    let mut d = Delta::start(&x.bg, &x.ba, &s[0].accel);
    for k in 1..6 {
        d.add(&s[k - 1], &s[k]);
    }
    let b = d.transition(&x);
    let l = Cov::from_fn(|i, j| {
        if j <= i {
            0.7 + ((i * 7 + j * 3) % 5) as Real * 0.3 - ((i + j) % 3) as Real * 0.6
        } else {
            0.0
        }
    });
    let p = l * l.transpose();
    assert_eq!(p, p.transpose());
    let q = b.propagated(&p, &EstimatorConfig::default());
    for p in [p, q] {
        let m = b.first_rows_by_columns(&p);
        assert_eq!(b.first_rows_across_columns(&p), m);
        let t = b.second_by_columns(&m);
        let across = b.second_across_columns(&m);
        // Their lower triangles (the rest is not read).
        for j in 0..IBG {
            assert_eq!(across[j][j..], t[j][j..], "{j}");
        }
        let cfg = EstimatorConfig::default();
        let (mut a, mut c) = (p, p);
        assert!(b.propagate_by(&mut a, &cfg, true) && b.propagate_by(&mut c, &cfg, false));
        assert_eq!(a, c);
    }
}

#[test]
fn the_in_place_propagation_is_the_dense_product_exactly_symmetric() {
    let s = samples();
    let x = state();
    let mut d = Delta::start(&x.bg, &x.ba, &s[0].accel);
    for k in 1..6 {
        d.add(&s[k - 1], &s[k]);
    }
    let b = d.transition(&x);
    let l = Cov::from_fn(|i, j| {
        if j <= i {
            1.0 + ((i * 7 + j * 3) % 5) as Real * 0.3
        } else {
            0.0
        }
    });
    let p = l * l.transpose();
    let f = b.matrix();
    // Large noise densities, so that a misplaced noise term shows.
    let cfg = EstimatorConfig {
        accel_noise_density: 3.0,
        gyro_noise_density: 2.0,
        gyro_bias_random_walk: 1.5,
        accel_bias_random_walk: 2.5,
        ..EstimatorConfig::default()
    };
    let mut dense = f * p * f.transpose();
    crate::estimator::propagate::add_process_noise(&mut dense, b.h, &cfg);
    let mut q = p;
    assert!(b.propagate(&mut q, &cfg));
    let err = (dense - q).abs().max() / dense.abs().max();
    std::println!("relative difference {err:e}");
    // Two products of 15-term sums, ordered differently: f32 9.3e-8 (0.8 ulp) measured.
    assert!(
        err < crate::real::ulps(1e-14, 4.0),
        "relative difference {err:e}"
    );
    assert_eq!(q, q.transpose());
    assert_eq!(b.propagated(&p, &cfg), q);
    // A result that would not be finite leaves `P` as it was.
    let mut huge = p * (Real::MAX / 20.0);
    let before = huge;
    assert!(!b.propagate(&mut huge, &cfg));
    assert_eq!(huge, before);
}
