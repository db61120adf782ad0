//! What a flight computer measures, as a controller receives it each control period: the IMU
//! samples taken since the last step (gyro and specific force with their instants) and the
//! latest position fix with its age. Never the truth: these are the sensors' raw outputs, with
//! their noise, biases, latency and dropouts.
//!
//! [`Measurements`] is a fixed-capacity value (no heap): at most [`MAX_IMU_SAMPLES`] samples a
//! period, enough for a 3.2 kHz IMU at the 50 Hz control rate of Table II. Beyond that the
//! rule is *keep the newest*: [`Measurements::push_imu`] drops the oldest sample held and
//! counts it in [`Measurements::dropped`], so a controller always sees the most recent
//! [`MAX_IMU_SAMPLES`] samples, in time order, and can tell that some were lost.
//!
//! The on-board estimator's current estimate of the IMU biases comes with them when one runs
//! ([`Measurements::bias`]), as a flight stack publishes its bias-corrected IMU data: a
//! controller that feeds the raw specific force back subtracts it, or it takes the
//! accelerometer's bias for a force (one that turns with the vehicle's heading).
//!
//! Without simulated sensors (the paper's idealised loop) the value is empty: no sample, no fix.

use crate::real::Real;

use nalgebra::{UnitQuaternion, Vector3};

/// The most IMU samples one control period carries.
pub const MAX_IMU_SAMPLES: usize = 64;

/// One IMU sample as the flight computer reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuMeasurement {
    /// Its instant, s (the run's clock: the control instant `t_k` is `k Ts`).
    pub t: Real,
    /// Angular rate in body axes, rad/s.
    pub gyro: Vector3<Real>,
    /// Specific force in body axes (every load on the body but gravity, over the mass), m/s²;
    /// level at rest it reads `[0, 0, +g]`.
    pub specific_force: Vector3<Real>,
}

impl ImuMeasurement {
    const ZERO: ImuMeasurement = ImuMeasurement {
        t: 0.0,
        gyro: Vector3::new(0.0, 0.0, 0.0),
        specific_force: Vector3::new(0.0, 0.0, 0.0),
    };

    /// True when every number is finite.
    pub fn is_finite(&self) -> bool {
        self.t.is_finite()
            && self.gyro.iter().all(|v| v.is_finite())
            && self.specific_force.iter().all(|v| v.is_finite())
    }
}

/// The latest position fix (mocap, GNSS/RTK) the flight computer holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionFix {
    /// Measured inertial position, m.
    pub position: Vector3<Real>,
    /// Measured attitude, body to inertial, when the source gives one (mocap).
    pub attitude: Option<UnitQuaternion<Real>>,
    /// How old the fix is at the control instant (`t_k - t_valid`), s.
    pub age_s: Real,
    /// True when the fix arrived during the period that ended at `t_k` (false: the last one
    /// held, e.g. after dropouts).
    pub new: bool,
}

/// The on-board estimator's estimate of the IMU biases (body axes).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ImuBias {
    /// Gyro bias, rad/s (the true rate is the reading minus it).
    pub gyro: Vector3<Real>,
    /// Accelerometer bias, m/s² (the true specific force is the reading minus it).
    pub accel: Vector3<Real>,
}

/// The measurements of one control period (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurements {
    imu: [ImuMeasurement; MAX_IMU_SAMPLES],
    len: usize,
    dropped: u32,
    /// The latest position fix, if any has arrived since the run started.
    pub fix: Option<PositionFix>,
    /// The estimator's IMU bias estimate at the control instant, when an estimator runs.
    pub bias: Option<ImuBias>,
}

impl Default for Measurements {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Measurements {
    /// No sample and no fix (the idealised loop).
    pub const EMPTY: Measurements = Measurements {
        imu: [ImuMeasurement::ZERO; MAX_IMU_SAMPLES],
        len: 0,
        dropped: 0,
        fix: None,
        bias: None,
    };

    /// Forget the period's IMU samples (the fix is kept: it is the latest held). Call at the
    /// start of a period.
    pub fn clear_imu(&mut self) {
        self.len = 0;
        self.dropped = 0;
    }

    /// Append a sample (in time order). When [`MAX_IMU_SAMPLES`] are held, the oldest is
    /// dropped and counted in [`Measurements::dropped`].
    #[inline]
    pub fn push_imu(&mut self, s: ImuMeasurement) {
        if self.len == MAX_IMU_SAMPLES {
            self.imu.copy_within(1.., 0);
            self.imu[MAX_IMU_SAMPLES - 1] = s;
            self.dropped = self.dropped.saturating_add(1);
        } else {
            self.imu[self.len] = s;
            self.len += 1;
        }
    }

    /// The period's IMU samples, oldest first.
    pub fn imu(&self) -> &[ImuMeasurement] {
        &self.imu[..self.len]
    }

    /// The newest IMU sample of the period.
    pub fn latest_imu(&self) -> Option<&ImuMeasurement> {
        self.imu().last()
    }

    /// Samples of the period dropped because more than [`MAX_IMU_SAMPLES`] arrived.
    pub fn dropped(&self) -> u32 {
        self.dropped
    }

    /// True when there is neither an IMU sample nor a fix.
    pub fn is_empty(&self) -> bool {
        self.len == 0 && self.fix.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: Real) -> ImuMeasurement {
        ImuMeasurement {
            t,
            ..ImuMeasurement::ZERO
        }
    }

    #[test]
    fn beyond_capacity_the_newest_are_kept_in_order() {
        let mut m = Measurements::EMPTY;
        assert!(m.is_empty());
        for i in 0..MAX_IMU_SAMPLES + 3 {
            m.push_imu(sample(i as Real));
        }
        assert_eq!(m.imu().len(), MAX_IMU_SAMPLES);
        assert_eq!(m.dropped(), 3);
        assert_eq!(m.imu()[0].t, 3.0);
        assert_eq!(m.latest_imu().unwrap().t, (MAX_IMU_SAMPLES + 2) as Real);
        assert!(m.imu().windows(2).all(|w| w[0].t < w[1].t));
        m.clear_imu();
        assert!(m.imu().is_empty() && m.dropped() == 0);
    }
}
