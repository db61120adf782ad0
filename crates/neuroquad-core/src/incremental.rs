//! The measurement side of incremental nonlinear dynamic inversion (INDI; Smeur, Chu and de
//! Croon, JGCD 2016): the period means of the bias-corrected IMU and one low-pass filter, the
//! same on the measurement and on the believed actuator output, so that the difference of the
//! two filtered signals is what the actuators did not cause (a disturbance) and nothing of the
//! filter's lag. Shared by [`crate::indi`] and the `incremental_moments` option of
//! [`crate::neural`].
//!
//! * [`imu_means`]: the period's mean gyro and specific force, less the on-board estimator's
//!   bias estimate when one runs.
//! * [`LowPass`]: a critically damped second-order low-pass stepped at the control period.
//! * [`RotationalIncrement`]: the filtered angular acceleration `alpha_f` (the difference of two
//!   filtered period means of the gyro over `Ts`, which weights the two periods) and the moment
//!   it is compared with, the filtered mean of the two periods' believed moments `M_f`; the
//!   disturbance angular acceleration is `alpha_f - J^{-1} M_f`.
//! * [`ForceIncrement`]: the filtered specific force `f_f` and believed collective `T_f`; the
//!   disturbance force is `m R f_f - T_f R e3`.

use crate::real::{self, Real};

use crate::measurements::Measurements;
use nalgebra::Vector3;

/// The gain `α = 1 − e^{−2π f Ts}` of a first-order low-pass `y ← y + α (x − y)` of cut-off
/// `hz` stepped every `ts` seconds; 1 (pass-through) for a non-positive or non-finite cut-off.
pub fn stage_gain(hz: Real, ts: Real) -> Real {
    if hz > 0.0 && hz.is_finite() && ts > 0.0 {
        1.0 - real::exp(-2.0 * real::consts::PI * hz * ts)
    } else {
        1.0
    }
}

/// A critically damped second-order low-pass (two equal first-order stages), `N` channels,
/// stepped once per control period. It starts at its first input (no start-up transient).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass<const N: usize> {
    alpha: Real,
    s1: [Real; N],
    s2: [Real; N],
    started: bool,
}

impl<const N: usize> LowPass<N> {
    /// A filter of cut-off `hz` (each stage's) stepped every `ts` seconds; a non-positive or
    /// non-finite cut-off passes its input through.
    pub fn new(hz: Real, ts: Real) -> Self {
        LowPass {
            alpha: stage_gain(hz, ts),
            s1: [0.0; N],
            s2: [0.0; N],
            started: false,
        }
    }

    /// Filter the next input; returns the output.
    pub fn step(&mut self, x: [Real; N]) -> [Real; N] {
        if !self.started {
            self.s1 = x;
            self.s2 = x;
            self.started = true;
        }
        for (i, xi) in x.iter().enumerate() {
            // A non-finite input is held out of the state (finite input, finite output).
            if xi.is_finite() {
                self.s1[i] += self.alpha * (xi - self.s1[i]);
                self.s2[i] += self.alpha * (self.s1[i] - self.s2[i]);
            }
        }
        self.s2
    }

    /// The output now.
    pub fn output(&self) -> [Real; N] {
        self.s2
    }
}

/// The period's mean gyro and specific force (body axes) over its finite IMU samples, less the
/// estimator's bias estimate when `m` carries one; `None` without a finite sample.
pub fn imu_means(m: &Measurements) -> Option<(Vector3<Real>, Vector3<Real>)> {
    let (mut w, mut f, mut n) = (Vector3::zeros(), Vector3::zeros(), 0u32);
    for s in m.imu().iter().filter(|s| s.is_finite()) {
        w += s.gyro;
        f += s.specific_force;
        n += 1;
    }
    if n == 0 {
        return None;
    }
    // A body-fixed accelerometer bias would otherwise be measured as a force that turns with
    // the heading, a gyro bias as a constant angular rate.
    let b = m.bias.unwrap_or_default();
    Some((w / n as Real - b.gyro, f / n as Real - b.accel))
}

/// The filtered angular acceleration and the believed moment it is compared with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotationalIncrement {
    gyro: LowPass<3>,
    moment: LowPass<3>,
    /// The period-mean believed moment of the previous period.
    moment_before: Option<Vector3<Real>>,
    /// The filtered gyro of the previous step.
    gyro_before: Option<Vector3<Real>>,
}

/// One step of [`RotationalIncrement`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RotationalSample {
    /// The filtered gyro, rad/s.
    pub rate: Vector3<Real>,
    /// The filtered angular acceleration `alpha_f`, rad/s² (zero at the first step).
    pub alpha: Vector3<Real>,
    /// The filtered believed moment `M_f` that goes with `alpha`, N m.
    pub moment: Vector3<Real>,
}

impl RotationalIncrement {
    /// Filters of cut-off `hz` stepped every `ts` seconds.
    pub fn new(hz: Real, ts: Real) -> Self {
        RotationalIncrement {
            gyro: LowPass::new(hz, ts),
            moment: LowPass::new(hz, ts),
            moment_before: None,
            gyro_before: None,
        }
    }

    /// The next period: its mean gyro `w_bar` and the believed mean moment over it `m_bar`.
    /// The angular acceleration is the difference of two period means, so the moment it is
    /// compared with is the mean of the two periods' moments.
    pub fn step(
        &mut self,
        w_bar: &Vector3<Real>,
        m_bar: &Vector3<Real>,
        ts: Real,
    ) -> RotationalSample {
        let m_sync = 0.5 * (m_bar + self.moment_before.unwrap_or(*m_bar));
        self.moment_before = Some(*m_bar);
        let w_f = Vector3::from(self.gyro.step([w_bar.x, w_bar.y, w_bar.z]));
        let m_f = Vector3::from(self.moment.step([m_sync.x, m_sync.y, m_sync.z]));
        let alpha = match self.gyro_before {
            Some(b) if ts > 0.0 => (w_f - b) / ts,
            _ => Vector3::zeros(),
        };
        self.gyro_before = Some(w_f);
        RotationalSample {
            rate: w_f,
            alpha,
            moment: m_f,
        }
    }
}

/// The filtered specific force and the believed collective thrust it is compared with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceIncrement {
    force: LowPass<3>,
    thrust: LowPass<1>,
}

impl ForceIncrement {
    /// Filters of cut-off `hz` stepped every `ts` seconds.
    pub fn new(hz: Real, ts: Real) -> Self {
        ForceIncrement {
            force: LowPass::new(hz, ts),
            thrust: LowPass::new(hz, ts),
        }
    }

    /// The next period: its mean specific force `f_bar` (body, m/s²) and believed mean
    /// collective `t_bar` (N); returns the filtered `(f_f, T_f)`.
    pub fn step(&mut self, f_bar: &Vector3<Real>, t_bar: Real) -> (Vector3<Real>, Real) {
        let f_f = Vector3::from(self.force.step([f_bar.x, f_bar.y, f_bar.z]));
        (f_f, self.thrust.step([t_bar])[0])
    }
}
