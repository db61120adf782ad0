//! `indi`: physics facts of the incremental law on the nominal rigid body of eq. (4), flown in
//! 2 ms sub-steps with ideal rotors and a 500 Hz IMU that reads the true rate and specific force.

use nalgebra::Vector3;
use neuroquad_core::controller::{ImuMeasurement, Measurements};
use neuroquad_core::indi::{Indi, IndiDesign};
use neuroquad_core::mixer;
use neuroquad_core::model::{derivative, rotation_body_to_inertial};
use neuroquad_core::se3_tuned::ActuatorBelief;
use neuroquad_core::{Controller, Params, RefPoint, RefWindow, State, Thrusts};

const SUB: usize = 10;

struct Flight {
    p: Params,
    x: State,
    c: Indi,
    k: usize,
    m: Measurements,
    /// Inertial force on the body besides the rotors and gravity, N.
    force: Vector3<f64>,
    imu: bool,
}

impl Flight {
    fn new(offset: Vector3<f64>, imu: bool) -> Self {
        let p = Params::default();
        let x = State {
            x: offset.x,
            y: offset.y,
            z: 1.0 + offset.z,
            ..State::default()
        };
        Flight {
            p,
            x,
            c: Indi::new(p, IndiDesign::DEFAULT, ActuatorBelief::IDEAL),
            k: 0,
            m: Measurements::EMPTY,
            force: Vector3::zeros(),
            imu,
        }
    }

    fn t(&self) -> f64 {
        self.k as f64 * self.p.ts
    }

    /// One control period holding `target`; returns the thrusts commanded.
    fn step(&mut self, target: Vector3<f64>) -> Thrusts {
        let r = RefWindow::constant(RefPoint::hold(target, 0.0));
        let cmd = if self.imu {
            self.c
                .step_measured(&self.m, &self.x, &r, &Thrusts::default())
                .unwrap()
        } else {
            self.c.step(&self.x, &r, &Thrusts::default()).unwrap()
        };
        let w = mixer::mix(&self.p, &cmd.thrusts);
        let h = self.p.ts / SUB as f64;
        self.m.clear_imu();
        for i in 0..SUB {
            let rot = rotation_body_to_inertial(self.x.phi, self.x.theta, self.x.psi);
            let d_body = rot.transpose() * self.force / self.p.mass;
            let dx = derivative(&self.p, &self.x, &w, d_body);
            self.x = self.x.add_scaled(h, &dx);
            self.m.push_imu(ImuMeasurement {
                t: self.t() + (i + 1) as f64 * h,
                gyro: self.x.rates(),
                specific_force: Vector3::new(0.0, 0.0, w.thrust / self.p.mass) + d_body,
            });
        }
        self.k += 1;
        cmd.thrusts
    }

    fn error(&self, target: Vector3<f64>) -> f64 {
        (self.x.position() - target).norm()
    }
}

fn hover() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, 1.0)
}

#[test]
fn hover_is_an_equilibrium() {
    let mut f = Flight::new(Vector3::zeros(), true);
    let t_hover = f.p.hover_thrust_per_rotor();
    for _ in 0..250 {
        let t = f.step(hover());
        assert!(t.0.iter().all(|v| (v - t_hover).abs() < 1e-9), "{t:?}");
    }
    assert!(f.error(hover()) < 1e-9);
    assert!(f.c.disturbance().norm() < 1e-9);
}

#[test]
fn a_position_step_converges_without_large_overshoot() {
    let mut f = Flight::new(Vector3::new(0.3, -0.2, 0.1), true);
    let mut worst_after_crossing = 0.0f64;
    for k in 0..400 {
        f.step(hover());
        if k > 100 {
            worst_after_crossing = worst_after_crossing.max(f.x.x.abs());
        }
    }
    assert!(f.error(hover()) < 0.005, "{}", f.error(hover()));
    // The integrator's overshoot of the 0.3 m step along x (18 % with the untuned defaults).
    assert!(worst_after_crossing < 0.3 * 0.3, "{worst_after_crossing}");
}

#[test]
fn a_force_step_is_measured_within_the_filter_time_and_rejected() {
    let step = Vector3::new(2.0, -1.0, 0.0);
    let fly = |imu: bool| {
        let mut f = Flight::new(Vector3::zeros(), imu);
        for _ in 0..100 {
            f.step(hover());
        }
        f.force = step;
        let mut reached = None;
        let mut peak = 0.0f64;
        for k in 0..250 {
            f.step(hover());
            peak = peak.max(f.error(hover()));
            if reached.is_none() && f.c.disturbance().dot(&step) >= 0.63 * step.norm_squared() {
                reached = Some(k + 1);
            }
        }
        (reached, peak, f.error(hover()))
    };
    let (reached, peak, end) = fly(true);
    // Two first-order stages of time constant 1 / (2 pi filter_hz) each, after one period of
    // averaging: 63 % of the step is measured within their two time constants plus a period.
    let tau = 1.0 / (2.0 * core::f64::consts::PI * IndiDesign::DEFAULT.filter_hz);
    let ts = Params::default().ts;
    let periods = reached.expect("the disturbance is measured") as f64;
    assert!(periods * ts <= 2.15 * tau + 2.0 * ts, "{periods} periods");
    assert!(end < 0.003, "{end}");
    // Without the accelerometer only the integrator rejects it: a much larger excursion.
    let (none, blind_peak, _) = fly(false);
    assert!(none.is_none());
    assert!(peak < 0.5 * blind_peak, "{peak} vs {blind_peak}");
}

#[test]
fn commands_stay_inside_the_thrust_limits_far_from_the_target() {
    let mut f = Flight::new(Vector3::zeros(), true);
    let far = Vector3::new(80.0, -60.0, 40.0);
    for _ in 0..200 {
        let t = f.step(far);
        assert!(t
            .0
            .iter()
            .all(|v| v.is_finite() && (0.0..=f.p.thrust_max).contains(v)));
    }
}

#[test]
fn finite_inputs_never_panic_and_give_bounded_thrusts() {
    let p = Params::default();
    let mut c = Indi::new(
        p,
        IndiDesign::DEFAULT,
        ActuatorBelief {
            time_constant_s: 0.05,
            delay_steps: 2,
        },
    );
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = |scale: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * scale
    };
    for i in 0..2000 {
        let scale = [1.0, 1e3, 1e12, 1e300][i % 4];
        let x = State::from_array(core::array::from_fn(|j| {
            if (6..9).contains(&j) {
                next(1.2)
            } else {
                next(scale)
            }
        }));
        let r = RefWindow::constant(RefPoint::hold(
            Vector3::new(next(scale), next(scale), next(scale)),
            next(10.0),
        ));
        let mut m = Measurements::EMPTY;
        for k in 0..(i % 12) {
            m.push_imu(ImuMeasurement {
                t: k as f64,
                gyro: Vector3::new(next(scale), next(scale), next(scale)),
                specific_force: Vector3::new(next(scale), next(scale), next(scale)),
            });
        }
        if let Ok(cmd) = c.step_measured(&m, &x, &r, &Thrusts::default()) {
            assert!(cmd
                .thrusts
                .0
                .iter()
                .all(|v| v.is_finite() && (0.0..=p.thrust_max).contains(v)));
        }
    }
}
