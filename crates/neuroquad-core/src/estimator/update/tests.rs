//! The updates against hand computations, the dense forms and each other.

use crate::real::Real;

use super::kalman::*;
use super::*;
use crate::estimator::propagate::symmetrise;

#[test]
fn scalar_like_position_update_equals_the_hand_computation() {
    // P = diag(4 m^2 on position, 1 elsewhere), R = 1 m^2, residual 1 m on x:
    // K = 4 / 5, dx = 0.8 m, P_xx = (1 - 0.8)^2 4 + 0.64 = 0.8 m^2, NIS = 1 / 5.
    let cfg = EstimatorConfig::default();
    let mut x = Nominal::default();
    let mut p = Cov::identity();
    for i in 0..3 {
        p[(IP + i, IP + i)] = 4.0;
    }
    let m = PendingPosition {
        z: Vector3::new(1.0, 0.0, 0.0),
        var: Vector3::repeat(1.0),
        tau: 0.0,
    };
    let nis = fuse_position(&mut x, &mut p, &m, None, &cfg).unwrap();
    // f32: 1.5e-8 (an ulp of 0.2) and 6.0e-8 (an ulp of 0.8) measured; P exact.
    assert!((nis - 0.2).abs() < crate::real::ulps(1e-15, 0.5));
    assert!((x.p.x - 0.8).abs() < crate::real::ulps(1e-15, 2.0) && x.p.y == 0.0);
    assert!((p[(IP, IP)] - 0.8).abs() < 1e-15);
    // Uncorrelated states are untouched.
    assert_eq!(p[(IV, IV)], 1.0);
}

#[test]
fn the_arranged_joseph_form_equals_the_dense_one_to_rounding() {
    extern crate std;
    // A full SPD prior (every state coupled) and a position fix 3 ms after the entry.
    let cfg = EstimatorConfig::default();
    let l = Cov::from_fn(|i, j| {
        if j <= i {
            0.01 * (1.0 + ((i * 5 + j * 11) % 7) as Real * 0.2)
        } else {
            0.0
        }
    });
    let p0 = l * l.transpose();
    let m = PendingPosition {
        z: Vector3::new(0.01, -0.02, 0.005),
        var: Vector3::new(1e-4, 2e-4, 3e-4),
        tau: 0.003,
    };
    let (mut x, mut p) = (Nominal::default(), p0);
    fuse_position(&mut x, &mut p, &m, None, &cfg).unwrap();
    // By hand: H = [I, tau I, 0], K = P Hᵀ S⁻¹, P' = (I − KH) P (I − KH)ᵀ + K R Kᵀ, reset.
    let mut h = SMatrix::<Real, 3, N_ERR>::zeros();
    for i in 0..3 {
        h[(i, IP + i)] = 1.0;
        h[(i, IV + i)] = m.tau;
    }
    let r = Matrix3::from_diagonal(&m.var);
    let s = h * p0 * h.transpose() + r;
    let k = p0 * h.transpose() * s.try_inverse().unwrap();
    let ikh = Cov::identity() - k * h;
    let mut want = ikh * p0 * ikh.transpose() + k * r * k.transpose();
    let dx = k * m.z;
    reset_jacobian(&mut want, &Vector3::new(dx[ITH], dx[ITH + 1], dx[ITH + 2]));
    let err = (p - want).abs().max() / want.abs().max();
    std::println!("relative difference {err:e}");
    // f32: 6.6e-8 (0.6 ulp) relative, and 4.2e-9 on the 0.02 m correction, measured.
    assert!(
        err < crate::real::ulps(1e-13, 3.0),
        "relative difference {err:e}"
    );
    let e = (x.p - dx.fixed_view::<3, 1>(IP, 0)).norm();
    assert!(e < crate::real::ulps(1e-15, 0.1), "{e:e}");
}

#[test]
fn the_standard_form_equals_the_joseph_form_to_rounding() {
    // The same full prior and fixes (position 3 ms off the entry, then attitude) through
    // both forms: one posterior.
    let cfg = EstimatorConfig::default();
    let l = Cov::from_fn(|i, j| {
        if j <= i {
            0.01 * (1.0 + ((i * 5 + j * 11) % 7) as Real * 0.2)
        } else {
            0.0
        }
    });
    let p0 = l * l.transpose();
    let next = ImuSample {
        gyro: Vector3::new(0.3, -0.2, 0.5),
        accel: Vector3::new(0.4, -0.1, 10.2),
        dt: 0.002,
    };
    let pos = PendingPosition {
        z: Vector3::new(0.01, -0.02, 0.005),
        var: Vector3::new(1e-4, 2e-4, 3e-4),
        tau: 0.003,
    };
    let att = PendingAttitude {
        q: UnitQuaternion::from_euler_angles(0.01, -0.02, 0.015),
        var: 1e-4,
        tau: -0.004,
    };
    let run = |form: Form| {
        let (mut x, mut p) = (Nominal::default(), p0);
        let a = fuse_position_in(&mut x, &mut p, &pos, Some(&next), &cfg, form).unwrap();
        let b = fuse_attitude_in(&mut x, &mut p, &att, Some(&next), &cfg, form).unwrap();
        (x, p, a, b)
    };
    let (xj, pj, aj, bj) = run(Form::Joseph);
    let (xs, ps, a_s, bs) = run(Form::Standard);
    let mut ps = ps;
    symmetrise(&mut ps);
    let err = (pj - ps).abs().max() / pj.abs().max();
    // f32: 1.9e-7 (1.6 ulps) relative, 1.2e-8 on the state's correction, measured; the NIS
    // the same.
    assert!(
        err < crate::real::ulps(1e-12, 6.0),
        "relative difference {err:e}"
    );
    assert!(xj.difference(&xs).abs().max() < crate::real::ulps(1e-15, 0.5));
    assert!((aj - a_s).abs() < 1e-12 && (bj - bs).abs() < 1e-12);
}

#[test]
fn the_joint_pose_update_is_the_sequential_one_to_first_order() {
    // A prior of 1 cm / 0.01 rad with correlations, a frame 1 mm and 5 mrad off: the two
    // differ by the re-linearisation of the attitude residual after the position update,
    // second order in the correction (measured 1.2e-7 of the state change, 3e-8 of the
    // covariance).
    let cfg = EstimatorConfig::default();
    let l = Cov::from_fn(|i, j| {
        if j <= i {
            1e-2 * (1.0 + ((i * 5 + j * 11) % 7) as Real * 0.2) / (1.0 + (i - j) as Real)
        } else {
            0.0
        }
    });
    let p0 = l * l.transpose();
    let next = ImuSample {
        gyro: Vector3::new(0.3, -0.2, 0.5),
        accel: Vector3::new(0.4, -0.1, 10.2),
        dt: 0.002,
    };
    let pos = PendingPosition {
        z: Vector3::new(1e-3, -5e-4, 2e-4),
        var: Vector3::repeat(1e-6),
        tau: -0.002,
    };
    let att = PendingAttitude {
        q: UnitQuaternion::from_euler_angles(0.005, -0.003, 0.004),
        var: 1e-4,
        tau: -0.002,
    };
    let (mut xs, mut ps) = (Nominal::default(), p0);
    fuse_position_in(&mut xs, &mut ps, &pos, Some(&next), &cfg, Form::Standard).unwrap();
    fuse_attitude_in(&mut xs, &mut ps, &att, Some(&next), &cfg, Form::Standard).unwrap();
    let (mut xj, mut pj) = (Nominal::default(), p0);
    fuse_pose_standard(&mut xj, &mut pj, &pos, &att, Some(&next), &cfg).unwrap();
    let change = Nominal::default().difference(&xs).abs().max();
    let dx = xs.difference(&xj).abs().max();
    symmetrise(&mut ps);
    symmetrise(&mut pj);
    let dp = (ps - pj).abs().max() / ps.abs().max();
    extern crate std;
    std::println!(
        "joint against sequential: state {:e} of {change:e}, covariance {dp:e}",
        dx
    );
    assert!(dx < 1e-6 * change && dp < 1e-6, "{dx:e} {dp:e}");
}

#[test]
fn a_pose_at_the_horizon_is_the_general_update_at_zero_offset() {
    // `τ = 0` takes the selection's copies and the small-angle series; the general path at an
    // offset of 1e-300 s (its products vanish against every number) gives the same posterior
    // to rounding, position and attitude alike.
    let cfg = EstimatorConfig::default();
    let l = Cov::from_fn(|i, j| {
        if j <= i {
            1e-2 * (1.0 + ((i * 5 + j * 11) % 7) as Real * 0.2) / (1.0 + (i - j) as Real)
        } else {
            0.0
        }
    });
    let p0 = l * l.transpose();
    let next = ImuSample {
        gyro: Vector3::new(0.3, -0.2, 0.5),
        accel: Vector3::new(0.4, -0.1, 10.2),
        dt: 0.002,
    };
    let fuse = |tau: Real| {
        let pos = PendingPosition {
            z: Vector3::new(1e-3, -5e-4, 2e-4),
            var: Vector3::repeat(1e-6),
            tau,
        };
        let att = PendingAttitude {
            q: UnitQuaternion::from_euler_angles(0.005, -0.003, 0.004),
            var: 1e-4,
            tau,
        };
        let (mut x, mut p) = (Nominal::default(), p0);
        fuse_pose_standard(&mut x, &mut p, &pos, &att, Some(&next), &cfg).unwrap();
        (x, p)
    };
    // A vanishing offset f32 has (-1e-300 rounds to -0 there).
    let tiny = if cfg!(feature = "f32") {
        -1e-38
    } else {
        -1e-300
    };
    let ((x0, p0), (x1, p1)) = (fuse(0.0), fuse(tiny));
    let change = Nominal::default().difference(&x0).abs().max();
    // f32: 6.9e-10 of the change measured (an ulp of a 2e-5 component); P the same.
    assert!(x0.difference(&x1).abs().max() < crate::real::ulps(1e-12, 0.025) * change);
    assert!((p0 - p1).abs().max() < 1e-12 * p0.abs().max());
    assert_eq!(p0, p0.transpose());
}

#[test]
fn gated_or_non_finite_updates_change_nothing() {
    let cfg = EstimatorConfig {
        innovation_gate: 9.0,
        ..EstimatorConfig::default()
    };
    let mut x = Nominal::default();
    let mut p = Cov::identity() * 1e-4;
    let (x0, p0) = (x, p);
    let m = PendingPosition {
        z: Vector3::new(1.0, 0.0, 0.0), // 100 sigma away
        var: Vector3::repeat(1e-6),
        tau: 0.0,
    };
    let e = fuse_position(&mut x, &mut p, &m, None, &cfg).unwrap_err();
    assert!(matches!(e, EstimatorError::Gated { .. }), "{e:?}");
    assert_eq!((x, p), (x0, p0));
}

#[test]
fn attitude_update_pulls_toward_the_measurement() {
    let cfg = EstimatorConfig::default();
    let mut x = Nominal::default();
    let mut p = Cov::identity() * 1e-2;
    let truth = UnitQuaternion::from_euler_angles(0.05, -0.03, 0.1);
    let m = PendingAttitude {
        q: truth,
        var: 1e-2,
        tau: 0.0,
    };
    fuse_attitude(&mut x, &mut p, &m, None, &cfg).unwrap();
    // Equal prior and measurement variance: the error is halved (to first order).
    let before = truth.angle();
    let after = (x.q.inverse() * truth).angle();
    assert!((after / before - 0.5).abs() < 2e-3, "{after} / {before}");
}

#[test]
fn an_update_that_could_overflow_is_refused_and_changes_nothing() {
    // Variances near the largest number: the Joseph form's intermediate products could
    // overflow, so the in-place update refuses before writing.
    let cfg = EstimatorConfig::default();
    let p0 = Cov::identity() * (Real::MAX / 16.0);
    let m = PendingPosition {
        z: Vector3::new(0.01, -0.02, 0.005),
        var: Vector3::new(1e-4, 2e-4, 3e-4),
        tau: 0.003,
    };
    let (mut x, mut p) = (Nominal::default(), p0);
    let r = fuse_position(&mut x, &mut p, &m, None, &cfg);
    assert_eq!(r, Err(EstimatorError::Numerical("update result")));
    assert_eq!((x, p), (Nominal::default(), p0));
    // An ordinary prior is fused.
    let (mut x, mut p) = (Nominal::default(), Cov::identity());
    assert!(fuse_position(&mut x, &mut p, &m, None, &cfg).is_ok());
    assert!(p[(IP, IP)] < 1e-3);
}

#[test]
fn the_unrolled_cholesky_is_the_general_one_bit_for_bit() {
    extern crate std;
    // SPD matrices of every coupling (negative entries, a wide range of scales) and ones that
    // are not positive definite (a pivot zero, negative or not finite).
    let spd = |scale: Real| -> [[Real; 6]; 6] {
        let l = |i: usize, j: usize| -> Real {
            if j <= i {
                0.3 + ((i * 5 + j * 3) % 7) as Real * 0.21 - ((i + 2 * j) % 3) as Real * 0.4
            } else {
                0.0
            }
        };
        core::array::from_fn(|i| {
            core::array::from_fn(|j| (0..6).map(|k| l(i, k) * l(j, k)).sum::<Real>() * scale)
        })
    };
    let mut cases = std::vec![spd(1.0), spd(1e-7), spd(3e5)];
    let mut singular = spd(1.0);
    singular[3] = singular[2];
    for r in singular.iter_mut() {
        r[3] = r[2];
    }
    cases.push(singular);
    let mut negative = spd(1.0);
    negative[4][4] = -1.0;
    cases.push(negative);
    let mut nan = spd(1.0);
    nan[5][2] = Real::NAN;
    cases.push(nan);
    // A negative pivot and a NaN entry are refused (and, below, by both forms alike).
    assert!(cholesky6(&cases[4]).is_none() && cholesky6(&cases[5]).is_none());
    for (n, s) in cases.iter().enumerate() {
        let (a, b) = (cholesky(s), cholesky6(s));
        match (a, b) {
            (Some((la, ia)), Some((lb, ib))) => {
                let bits = |m: &[[Real; 6]; 6]| m.map(|r| r.map(Real::to_bits));
                assert_eq!(bits(&la), bits(&lb), "case {n}");
                assert_eq!(ia.map(Real::to_bits), ib.map(Real::to_bits), "case {n}");
            }
            (None, None) => assert!(n >= 3, "case {n} refused"),
            _ => panic!("case {n}: {a:?} against {b:?}"),
        }
    }
}

#[test]
fn the_forward_substitution_in_a_local_is_the_one_in_place_bit_for_bit() {
    // The host's form against the flight controller's, for the 3-D updates' `M = 3` and the
    // pose update's `M = 6`, on a factor with negative entries and rows of every sign.
    fn case<const M: usize>() {
        let l: [[Real; M]; M] = core::array::from_fn(|i| {
            core::array::from_fn(|j| match j.cmp(&i) {
                core::cmp::Ordering::Less => 0.3 - ((i * 3 + j * 5) % 7) as Real * 0.17,
                core::cmp::Ordering::Equal => 0.9 + i as Real * 0.25,
                core::cmp::Ordering::Greater => 0.0,
            })
        });
        let inv: [Real; M] = core::array::from_fn(|i| 1.0 / l[i][i]);
        let w0: [[Real; N_ERR]; M] = core::array::from_fn(|i| {
            core::array::from_fn(|c| ((i * 11 + c * 7) % 13) as Real * 0.37 - 2.1)
        });
        let (mut a, mut b) = (w0, w0);
        forward_rows_by(&l, &inv, &mut a, true);
        forward_rows_by(&l, &inv, &mut b, false);
        let bits = |m: &[[Real; N_ERR]; M]| m.map(|r| r.map(Real::to_bits));
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(bits(&a), bits(&w0));
    }
    case::<3>();
    case::<6>();
}
