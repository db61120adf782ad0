//! The identifier's three-weight filter (a velocity neuron with the speed terms,
//! `[w_{i,5}, a_{i,1}, a_{i,2}]` on `[S(v_i), Ts |v| v_i, Ts v_i]`) learns in single precision
//! what it learns in double precision on a steady circle, where the two speed regressors are
//! nearly collinear (`|v|` constant) and the covariance is badly conditioned: the weights the
//! data do not determine keep their prior's large variance, the ones they do shrink to a small
//! one. `neural-smc-vehicle`'s tuning (`NeuralSmcConfig::vehicle`), the Crazyflie's period.
//!
//! `cargo test -p neuroquad-core-f32 --test collinear -- --nocapture` prints what it measures.

use nalgebra::{SVector, Vector3};
use neuroquad_core as wide;
use neuroquad_core_f32 as single;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const TS: f64 = 0.01;
const STEPS: usize = 4000;

/// The regressor of the body x axis' velocity neuron at body velocity `v` (f64).
fn regressor_wide(v: &Vector3<f64>) -> SVector<f64, 3> {
    let h = wide::rhonn::SpeedTerms::of_velocity(v, TS).velocity(0);
    SVector::<f64, 3>::new(wide::math::logistic(v.x, 1.0), h.x, h.y)
}

/// The same in f32, from the f32 velocity.
fn regressor_single(v: &Vector3<f32>) -> SVector<f32, 3> {
    let h = single::rhonn::SpeedTerms::of_velocity(v, TS as f32).velocity(0);
    SVector::<f32, 3>::new(single::math::logistic(v.x, 1.0), h.x, h.y)
}

#[test]
fn three_weight_filter_learns_in_f32_what_it_learns_in_f64() {
    let cw = wide::NeuralSmcConfig::vehicle();
    let cs = single::NeuralSmcConfig::vehicle();
    let p0w = SVector::<f64, 3>::new(cw.ekf_velocity.p0, cw.ekf_speed.p0, cw.ekf_speed.p0);
    let qw = SVector::<f64, 3>::new(cw.ekf_velocity.q, cw.ekf_speed.q, cw.ekf_speed.q);
    let p0s = SVector::<f32, 3>::new(cs.ekf_velocity.p0, cs.ekf_speed.p0, cs.ekf_speed.p0);
    let qs = SVector::<f32, 3>::new(cs.ekf_velocity.q, cs.ekf_speed.q, cs.ekf_speed.q);
    let mut fw = wide::ekf::NeuronFilter::<3>::with_diagonal(&p0w);
    let mut fs = single::ekf::NeuronFilter::<3>::with_diagonal(&p0s);
    let (mut ww, mut ws) = (SVector::<f64, 3>::zeros(), SVector::<f32, 3>::zeros());
    // The airframe the errors come from: a small bias, drag and a flapping force (1/m, 1/s).
    let truth = SVector::<f64, 3>::new(-0.002, -0.06, -0.04);
    let noise = Normal::new(0.0, 2e-5).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // A 0.8 m circle at 1 m/s, heading held: the body velocity turns at 1.25 rad/s.
    let (speed, rate) = (1.0, 1.25);
    let mut worst = 0.0_f64;
    for k in 0..STEPS {
        let t = k as f64 * TS;
        let v = Vector3::new(speed * (rate * t).cos(), speed * (rate * t).sin(), 0.0);
        let hw = regressor_wide(&v);
        let hs = regressor_single(&v.map(|x| x as f32));
        // e_k = x_k − x̂_k: what the weights in use miss of the airframe's, plus noise.
        let n = noise.sample(&mut rng);
        let ew = hw.dot(&(truth - ww)) + n;
        let es = f64::from(hs.dot(&(truth.map(|x| x as f32) - ws))) + n;
        assert!(fw.update_with_q(&mut ww, &hw, ew, &cw.ekf_velocity, &qw));
        assert!(fs.update_with_q(&mut ws, &hs, es as f32, &cs.ekf_velocity, &qs));
        // What the filter has learned where it flies: the speed terms' force at this
        // velocity, m/s per step, the quantity the control law uses.
        let force = |w: &SVector<f64, 3>| w[1] * hw[1] + w[2] * hw[2];
        let gap = (force(&ws.map(f64::from)) - force(&ww)).abs();
        if k >= STEPS / 2 {
            worst = worst.max(gap / force(&ww).abs());
        }
    }
    let eig = fw.p.symmetric_eigenvalues();
    println!(
        "f64 weights {:?}, f32 weights {:?}; P's eigenvalues (f64) {:.2e}..{:.2e}, condition \
         {:.1e}; largest relative gap of the learned speed force over the second half: \
         {worst:.2e}",
        ww.as_slice(),
        ws.as_slice(),
        eig.min(),
        eig.max(),
        eig.max() / eig.min()
    );
    // 3e-6 measured; 7e-2 with `P` recomposed from its eigen-decomposition at every step.
    assert!(
        worst < 1e-4,
        "the f32 filter learns another speed force: {worst:.3e}"
    );
}
