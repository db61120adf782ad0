//! The crossing between the simulator's double precision and the single-precision core
//! (`neuroquad-core-f32`, the flight build's arithmetic): [`Narrow`] rounds a value to `f32`
//! (what the flight computer receives), [`Widen`] brings one back to `f64` (exactly: every
//! `f32` is an `f64`). One implementation a type, shared by the single-precision controllers
//! ([`crate::controllers::precision`]) and the single-precision estimators
//! ([`crate::runner::single`]), so both cross the same way.
//!
//! Rounding is component by component (`as f32`), a unit quaternion's included: its norm is
//! then within the rounding of one, which is what the C ABI's flight build receives too and what
//! the core's unit-norm tolerance allows.

use nalgebra::{SMatrix, UnitQuaternion};
use neuroquad_core as wide;
use neuroquad_core::estimator as wide_est;
use neuroquad_core_f32 as single;
use neuroquad_core_f32::estimator as single_est;

/// A value rounded into the single-precision core.
pub trait Narrow {
    /// The same value in `f32`.
    type Single;
    /// Rounded to `f32`, component by component.
    fn narrow(&self) -> Self::Single;
}

/// A value of the single-precision core widened to the simulator's `f64` (exact).
pub trait Widen {
    /// The same value in `f64`.
    type Wide;
    /// Widened to `f64`, component by component.
    fn widen(&self) -> Self::Wide;
}

impl Narrow for f64 {
    type Single = f32;
    #[inline]
    fn narrow(&self) -> f32 {
        *self as f32
    }
}

impl Widen for f32 {
    type Wide = f64;
    #[inline]
    fn widen(&self) -> f64 {
        f64::from(*self)
    }
}

impl<const N: usize> Narrow for [f64; N] {
    type Single = [f32; N];
    #[inline]
    fn narrow(&self) -> [f32; N] {
        self.map(|x| x as f32)
    }
}

impl<const N: usize> Widen for [f32; N] {
    type Wide = [f64; N];
    #[inline]
    fn widen(&self) -> [f64; N] {
        self.map(f64::from)
    }
}

/// Vectors and matrices (the covariance included).
impl<const R: usize, const C: usize> Narrow for SMatrix<f64, R, C> {
    type Single = SMatrix<f32, R, C>;
    #[inline]
    fn narrow(&self) -> Self::Single {
        self.map(|x| x as f32)
    }
}

impl<const R: usize, const C: usize> Widen for SMatrix<f32, R, C> {
    type Wide = SMatrix<f64, R, C>;
    #[inline]
    fn widen(&self) -> Self::Wide {
        self.map(f64::from)
    }
}

impl Narrow for UnitQuaternion<f64> {
    type Single = UnitQuaternion<f32>;
    #[inline]
    fn narrow(&self) -> UnitQuaternion<f32> {
        UnitQuaternion::new_unchecked(self.into_inner().cast::<f32>())
    }
}

impl Widen for UnitQuaternion<f32> {
    type Wide = UnitQuaternion<f64>;
    #[inline]
    fn widen(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::new_unchecked(self.into_inner().cast::<f64>())
    }
}

impl<T: Narrow> Narrow for Option<T> {
    type Single = Option<T::Single>;
    #[inline]
    fn narrow(&self) -> Self::Single {
        self.as_ref().map(T::narrow)
    }
}

impl<T: Widen> Widen for Option<T> {
    type Wide = Option<T::Wide>;
    #[inline]
    fn widen(&self) -> Self::Wide {
        self.as_ref().map(T::widen)
    }
}

// The vehicle and the loop's signals.

impl Narrow for wide::Params {
    type Single = single::Params;
    fn narrow(&self) -> single::Params {
        single::Params {
            inertia: self.inertia.narrow(),
            mass: self.mass.narrow(),
            thrust_max: self.thrust_max.narrow(),
            k_s: self.k_s.narrow(),
            arm: self.arm.narrow(),
            rotor_height: self.rotor_height.narrow(),
            gravity: self.gravity.narrow(),
            ts: self.ts.narrow(),
            layout: match self.layout {
                wide::params::Layout::Plus => single::params::Layout::Plus,
                wide::params::Layout::X => single::params::Layout::X,
            },
        }
    }
}

impl Narrow for wide::State {
    type Single = single::State;
    #[inline]
    fn narrow(&self) -> single::State {
        single::State::from_array(self.to_array().narrow())
    }
}

impl Widen for single::State {
    type Wide = wide::State;
    #[inline]
    fn widen(&self) -> wide::State {
        wide::State::from_array(self.to_array().widen())
    }
}

impl Narrow for wide::Thrusts {
    type Single = single::Thrusts;
    #[inline]
    fn narrow(&self) -> single::Thrusts {
        single::Thrusts(self.0.narrow())
    }
}

impl Widen for single::Thrusts {
    type Wide = wide::Thrusts;
    #[inline]
    fn widen(&self) -> wide::Thrusts {
        wide::Thrusts(self.0.widen())
    }
}

impl Narrow for wide::RefPoint {
    type Single = single::RefPoint;
    #[inline]
    fn narrow(&self) -> single::RefPoint {
        single::RefPoint {
            pos: self.pos.narrow(),
            vel: self.vel.narrow(),
            acc: self.acc.narrow(),
            yaw: self.yaw.narrow(),
            yaw_rate: self.yaw_rate.narrow(),
        }
    }
}

impl Narrow for wide::RefWindow {
    type Single = single::RefWindow;
    #[inline]
    fn narrow(&self) -> single::RefWindow {
        single::RefWindow {
            points: self.points.map(|p| p.narrow()),
        }
    }
}

impl Narrow for wide::Measurements {
    type Single = single::Measurements;
    fn narrow(&self) -> single::Measurements {
        use single::controller::{ImuBias, ImuMeasurement, PositionFix};
        let mut out = single::Measurements::EMPTY;
        for s in self.imu() {
            out.push_imu(ImuMeasurement {
                t: s.t.narrow(),
                gyro: s.gyro.narrow(),
                specific_force: s.specific_force.narrow(),
            });
        }
        out.fix = self.fix.map(|f| PositionFix {
            position: f.position.narrow(),
            attitude: f.attitude.narrow(),
            age_s: f.age_s.narrow(),
            new: f.new,
        });
        out.bias = self.bias.map(|b| ImuBias {
            gyro: b.gyro.narrow(),
            accel: b.accel.narrow(),
        });
        out
    }
}

impl Widen for single::Command {
    type Wide = wide::Command;
    fn widen(&self) -> wide::Command {
        let r = &self.requested;
        wide::Command {
            thrusts: self.thrusts.widen(),
            requested: wide::Wrench {
                roll: r.roll.widen(),
                pitch: r.pitch.widen(),
                yaw: r.yaw.widen(),
                thrust: r.thrust.widen(),
            },
            saturated: self.saturated,
        }
    }
}

impl Widen for single::ControlError {
    type Wide = wide::ControlError;
    fn widen(&self) -> wide::ControlError {
        use single::ControlError as N;
        use wide::ControlError as W;
        match *self {
            N::NonFiniteState(name) => W::NonFiniteState(name),
            N::NonFiniteReference => W::NonFiniteReference,
            N::SingularAttitude { theta } => W::SingularAttitude {
                theta: theta.widen(),
            },
            N::External(what) => W::External(what),
        }
    }
}

// The estimator's configuration, inputs and outputs.

impl Narrow for wide_est::InitialStd {
    type Single = single_est::InitialStd;
    fn narrow(&self) -> single_est::InitialStd {
        single_est::InitialStd {
            position: self.position.narrow(),
            velocity: self.velocity.narrow(),
            attitude: self.attitude.narrow(),
            gyro_bias: self.gyro_bias.narrow(),
            accel_bias: self.accel_bias.narrow(),
        }
    }
}

impl Narrow for wide_est::EstimatorConfig {
    type Single = single_est::EstimatorConfig;
    fn narrow(&self) -> single_est::EstimatorConfig {
        single_est::EstimatorConfig {
            gravity: self.gravity.narrow(),
            gyro_noise_density: self.gyro_noise_density.narrow(),
            accel_noise_density: self.accel_noise_density.narrow(),
            gyro_bias_random_walk: self.gyro_bias_random_walk.narrow(),
            accel_bias_random_walk: self.accel_bias_random_walk.narrow(),
            max_imu_dt: self.max_imu_dt.narrow(),
            innovation_gate: self.innovation_gate.narrow(),
            variance_floor: self.variance_floor.narrow(),
            initial_std: self.initial_std.narrow(),
        }
    }
}

impl Narrow for wide_est::HorizonConfig {
    type Single = single_est::HorizonConfig;
    fn narrow(&self) -> single_est::HorizonConfig {
        single_est::HorizonConfig {
            filter: self.filter.narrow(),
            fusion_period_s: self.fusion_period_s.narrow(),
            delay_s: self.delay_s.narrow(),
        }
    }
}

impl Narrow for wide_est::Init {
    type Single = single_est::Init;
    fn narrow(&self) -> single_est::Init {
        single_est::Init {
            state: self.state.narrow(),
            gyro_bias: self.gyro_bias.narrow(),
            accel_bias: self.accel_bias.narrow(),
            std: self.std.narrow(),
        }
    }
}

impl Narrow for wide_est::ImuSample {
    type Single = single_est::ImuSample;
    #[inline]
    fn narrow(&self) -> single_est::ImuSample {
        single_est::ImuSample {
            gyro: self.gyro.narrow(),
            accel: self.accel.narrow(),
            dt: self.dt.narrow(),
        }
    }
}

impl Narrow for wide_est::PositionMeasurement {
    type Single = single_est::PositionMeasurement;
    fn narrow(&self) -> single_est::PositionMeasurement {
        single_est::PositionMeasurement {
            position: self.position.narrow(),
            std: self.std.narrow(),
            latency_s: self.latency_s.narrow(),
        }
    }
}

impl Narrow for wide_est::PoseMeasurement {
    type Single = single_est::PoseMeasurement;
    fn narrow(&self) -> single_est::PoseMeasurement {
        single_est::PoseMeasurement {
            position: self.position.narrow(),
            position_std: self.position_std.narrow(),
            attitude: self.attitude.narrow(),
            attitude_std: self.attitude_std.narrow(),
            latency_s: self.latency_s.narrow(),
        }
    }
}

impl Narrow for wide_est::AtRest {
    type Single = single_est::AtRest;
    fn narrow(&self) -> single_est::AtRest {
        single_est::AtRest {
            gyro_mean: self.gyro_mean.narrow(),
            accel_mean: self.accel_mean.narrow(),
            duration_s: self.duration_s.narrow(),
        }
    }
}

impl Widen for single_est::Nominal {
    type Wide = wide_est::Nominal;
    fn widen(&self) -> wide_est::Nominal {
        wide_est::Nominal {
            p: self.p.widen(),
            v: self.v.widen(),
            q: self.q.widen(),
            bg: self.bg.widen(),
            ba: self.ba.widen(),
        }
    }
}

impl Widen for single_est::ConfigError {
    type Wide = wide_est::ConfigError;
    fn widen(&self) -> wide_est::ConfigError {
        use single_est::ConfigError as N;
        use wide_est::ConfigError as W;
        match *self {
            N::NotFinite(k) => W::NotFinite(k),
            N::NotPositive(k) => W::NotPositive(k),
            N::Negative(k) => W::Negative(k),
        }
    }
}

impl Widen for single_est::EstimatorError {
    type Wide = wide_est::EstimatorError;
    fn widen(&self) -> wide_est::EstimatorError {
        use single_est::EstimatorError as N;
        use wide_est::EstimatorError as W;
        match *self {
            N::Config(c) => W::Config(c.widen()),
            N::NonFinite(k) => W::NonFinite(k),
            N::NotPositive(k) => W::NotPositive(k),
            N::BadInterval { dt, max } => W::BadInterval {
                dt: dt.widen(),
                max: max.widen(),
            },
            N::NegativeLatency(l) => W::NegativeLatency(l.widen()),
            N::TooOld {
                latency_s,
                covered_s,
            } => W::TooOld {
                latency_s: latency_s.widen(),
                covered_s: covered_s.widen(),
            },
            N::SlotTaken(k) => W::SlotTaken(k),
            N::Gated { nis, gate } => W::Gated {
                nis: nis.widen(),
                gate: gate.widen(),
            },
            N::Numerical(k) => W::Numerical(k),
            N::QueueFull => W::QueueFull,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use wide::controller::{ImuBias, ImuMeasurement, PositionFix};

    fn rounded(v: &Vector3<f64>) -> Vector3<f32> {
        Vector3::new(v.x as f32, v.y as f32, v.z as f32)
    }

    #[test]
    fn narrowing_rounds_every_component_and_widening_back_is_exact() {
        let x = wide::State::from_array(core::array::from_fn(|i| 0.1 + i as f64 / 3.0));
        let n = x.narrow();
        assert_eq!(n.to_array(), x.to_array().map(|v| v as f32));
        assert_eq!(n.widen().narrow(), n);
        assert_eq!(n.widen().to_array(), n.to_array().map(f64::from));

        // Every field of the period's measurements crosses: a field left out keeps the f32
        // default (zero, `None`) and fails.
        let mut m = wide::Measurements::EMPTY;
        for k in 1..=3 {
            let s = k as f64;
            m.push_imu(ImuMeasurement {
                t: 0.002 * s,
                gyro: Vector3::new(0.1, -0.2, 0.3) * s,
                specific_force: Vector3::new(0.01, 0.02, 9.81) * s,
            });
        }
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        m.fix = Some(PositionFix {
            position: Vector3::new(1.0 / 3.0, -2.0, 0.7),
            attitude: Some(q),
            age_s: 0.011,
            new: true,
        });
        m.bias = Some(ImuBias {
            gyro: Vector3::new(1e-3, -2e-3, 3e-3),
            accel: Vector3::new(0.05, -0.04, 0.03),
        });
        let n = m.narrow();
        assert_eq!(n.imu().len(), 3);
        for (a, b) in m.imu().iter().zip(n.imu()) {
            assert_eq!(b.t, a.t as f32);
            assert_eq!(b.gyro, rounded(&a.gyro));
            assert_eq!(b.specific_force, rounded(&a.specific_force));
        }
        let (f, g) = (m.fix.unwrap(), n.fix.unwrap());
        assert_eq!(g.position, rounded(&f.position));
        assert_eq!(g.age_s, f.age_s as f32);
        assert!(g.new);
        let c = q.into_inner().coords;
        let d = g.attitude.unwrap().into_inner().coords;
        assert_eq!([d.w, d.x, d.y, d.z], [c.w, c.x, c.y, c.z].map(|v| v as f32));
        let (b, e) = (m.bias.unwrap(), n.bias.unwrap());
        assert_eq!(e.gyro, rounded(&b.gyro));
        assert_eq!(e.accel, rounded(&b.accel));
    }

    #[test]
    fn a_refusal_of_the_single_precision_core_keeps_its_kind_and_numbers() {
        use single_est::EstimatorError as N;
        use wide_est::EstimatorError as W;
        assert_eq!(
            N::Gated {
                nis: 31.5,
                gate: 16.25
            }
            .widen(),
            W::Gated {
                nis: 31.5,
                gate: 16.25
            }
        );
        assert_eq!(
            N::Config(single_est::ConfigError::NotPositive("gravity")).widen(),
            W::Config(wide_est::ConfigError::NotPositive("gravity"))
        );
        assert_eq!(
            single::ControlError::SingularAttitude { theta: 1.5 }.widen(),
            wide::ControlError::SingularAttitude { theta: 1.5 }
        );
    }
}
