//! The position sensor: a motion-capture system (mocap, about 100 Hz, sub-millimetre to
//! millimetre noise, a few ms of latency) or a GNSS-like receiver (5-10 Hz, metres), and the
//! mocap's attitude fixes (`[sensors.position]`, `[sensors.attitude]`; equations in
//! `docs/src/design/actuators-sensors.md`).
//!
//! Frame `j` is taken at `t_j = j / rate` (`j >= 1`) and describes the true state there:
//!
//! ```text
//! p_m = p(t_j) + σ_p n             (n ~ N(0, I), inertial axes)
//! q_m = q(t_j) ⊗ Exp(σ_q n')       (mocap attitude, body-axis rotation-vector noise)
//! ```
//!
//! The attitude's sines and cosines (the three half Euler angles and the noise rotation's half
//! angle) are evaluated side by side ([`crate::plant::sincos`]: `libm`'s numbers, no call).
//!
//! It is lost with probability `dropout` (independently per frame) and otherwise delivered at
//! the first IMU instant at or after `t_j + latency_s` (at the first sub-step end when there is
//! no IMU), carrying its own time stamp, as a mocap frame does. Noise, attitude noise and
//! dropouts draw from three streams, so a change of the dropout rate does not move the noise.
//!
//! Frames are taken at RK4 sub-step ends: the period must be a whole number of sub-steps. At
//! most [`MAX_IN_FLIGHT`] frames may be on their way at once (`latency_s × rate_hz` below it).
//!
//! Not modelled: outliers and marker swaps, occlusion bursts (dropouts are independent),
//! time-stamp jitter, correlated (GNSS multipath) errors, a lever arm between markers and the
//! centre of mass.

use super::imu::whole;
use super::{scaled_normal3, NoiseRng};
use crate::error::ConfigError;
use crate::plant::sincos::sincos4;
use crate::scenario::keys;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use neuroquad_core::state::State;
use rand::Rng;
use serde::Deserialize;

/// Most frames on their way to the flight software at once.
pub const MAX_IN_FLIGHT: usize = 64;

/// The `[sensors.position]` table: a mocap-like default (its values: `scenario::KEYS`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PositionConfig {
    /// Frames per second, Hz.
    pub rate_hz: f64,
    /// 1-sigma noise per inertial axis, m.
    pub std_m: f64,
    /// Time from the instant a frame describes to its delivery, s.
    pub latency_s: f64,
    /// Probability that a frame is lost, in `[0, 1)`.
    pub dropout: f64,
}

impl Default for PositionConfig {
    fn default() -> Self {
        PositionConfig {
            rate_hz: 100.0,
            std_m: 0.001,
            latency_s: 0.010,
            dropout: 0.0,
        }
    }
}

/// Where the controller's attitude information comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttitudeSource {
    /// The IMU alone: no attitude fixes (the estimator infers roll and pitch from the
    /// accelerometer with the position fixes, yaw only while the vehicle accelerates).
    #[default]
    Imu,
    /// The mocap: an attitude fix with every position frame (same instant, latency, dropout).
    Mocap,
}

/// The `[sensors.attitude]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AttitudeConfig {
    /// `"imu"` (default) or `"mocap"`.
    pub source: AttitudeSource,
    /// 1-sigma mocap attitude noise per body axis, degrees.
    pub std_deg: f64,
}

impl Default for AttitudeConfig {
    fn default() -> Self {
        AttitudeConfig {
            source: AttitudeSource::Imu,
            std_deg: 0.5,
        }
    }
}

/// The position sensor of a scenario, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionSensor {
    /// Frame interval, s.
    pub period: f64,
    /// Sub-steps per frame.
    pub every: usize,
    /// Noise per axis, m.
    pub std_m: f64,
    /// Latency, s.
    pub latency_s: f64,
    /// Loss probability.
    pub dropout: f64,
    /// Mocap attitude noise per axis, rad (`None`: no attitude fixes).
    pub attitude_std_rad: Option<f64>,
}

impl PositionConfig {
    /// The sensor for sub-steps of `h`, with the attitude of `att` (errors name the key relative
    /// to `[sensors.position]`, or `attitude.<key>` for the attitude table).
    pub fn build(&self, h: f64, att: &AttitudeConfig) -> Result<PositionSensor, ConfigError> {
        let check = |key: &str, v: f64| keys::check("sensors.position", key, v);
        let rate = check("rate_hz", self.rate_hz)?;
        check("std_m", self.std_m)?;
        check("latency_s", self.latency_s)?;
        check("dropout", self.dropout)?;
        let period = 1.0 / rate;
        let every = whole(period, h).ok_or_else(|| {
            ConfigError::new(
                "rate_hz",
                format!(
                    "{rate} Hz: its period ({period} s) must be a whole number of RK4 sub-steps (Ts / plant.substeps = {h} s)"
                ),
            )
        })?;
        if self.latency_s * rate + 1.0 >= MAX_IN_FLIGHT as f64 {
            return Err(ConfigError::new(
                "latency_s",
                format!(
                    "{} s at {rate} Hz puts more than {MAX_IN_FLIGHT} frames on their way at once",
                    self.latency_s
                ),
            ));
        }
        let attitude_std_rad = match att.source {
            AttitudeSource::Imu => None,
            AttitudeSource::Mocap => Some(
                keys::check("sensors.attitude", "std_deg", att.std_deg)
                    .map_err(|e| e.within("attitude"))?
                    .to_radians(),
            ),
        };
        Ok(PositionSensor {
            period,
            every,
            std_m: self.std_m,
            latency_s: self.latency_s,
            dropout: self.dropout,
            attitude_std_rad,
        })
    }
}

/// The attitude of `x` turned by the body-axis rotation vector `noise`:
/// `q(phi, theta, psi) ⊗ Exp(noise)`, nalgebra's `from_euler_angles` and `from_scaled_axis`
/// (identity below its epsilon) with the four half angles' sines and cosines evaluated at once.
#[inline]
fn attitude_fix(x: &State, noise: &Vector3<f64>) -> UnitQuaternion<f64> {
    let half = noise * 0.5;
    let nn = half.norm_squared();
    let n = nn.sqrt();
    let (s, c) = sincos4([0.5 * x.phi, 0.5 * x.theta, 0.5 * x.psi, n]);
    let ([sr, sp, sy, sn], [cr, cp, cy, cn]) = (s, c);
    let level = Quaternion::new(
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    );
    let turn = if nn <= f64::EPSILON * f64::EPSILON {
        Quaternion::identity()
    } else {
        Quaternion::from_parts(cn, half * (sn / n))
    };
    UnitQuaternion::new_unchecked(level * turn)
}

/// A frame: what the sensor reported about one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fix {
    /// The instant it describes, s.
    pub t_valid: f64,
    /// When the flight software got it, s (`t_valid + latency`, rounded up to its next IMU
    /// instant).
    pub t_arrived: f64,
    /// Measured inertial position, m.
    pub position: Vector3<f64>,
    /// Measured attitude (mocap), body to inertial.
    pub attitude: Option<UnitQuaternion<f64>>,
}

/// One run's position sensor: its streams and the frames on their way.
#[derive(Debug, Clone)]
pub struct PositionState {
    noise: NoiseRng,
    attitude: NoiseRng,
    dropout: NoiseRng,
    queue: [Fix; MAX_IN_FLIGHT],
    head: usize,
    len: usize,
    /// Frames taken so far (delivered, lost or on their way).
    pub taken: u64,
    /// Frames lost so far.
    pub lost: u64,
}

impl PositionSensor {
    /// A run's sensor on the streams `noise`, `attitude`, `dropout`.
    pub fn start(&self, noise: NoiseRng, attitude: NoiseRng, dropout: NoiseRng) -> PositionState {
        PositionState {
            noise,
            attitude,
            dropout,
            queue: [Fix {
                t_valid: 0.0,
                t_arrived: 0.0,
                position: Vector3::zeros(),
                attitude: None,
            }; MAX_IN_FLIGHT],
            head: 0,
            len: 0,
            taken: 0,
            lost: 0,
        }
    }

    /// Take the frame of the true state `x` at `t`: noisy, and either lost or put on its way.
    /// Returns false when it is lost.
    pub fn take(&self, s: &mut PositionState, t: f64, x: &State) -> bool {
        // Every frame draws its noise and its fate, lost or not, so the streams stay aligned.
        // Each noise generator is drawn from as a local and written back once (through `s` its state
        // would be stored and loaded around each draw; the dropout's single draw gains nothing).
        let mut noise = s.noise.clone();
        let position = x.position() + scaled_normal3(&mut noise, self.std_m);
        s.noise = noise;
        let attitude = self.attitude_std_rad.map(|sd| {
            let mut rng = s.attitude.clone();
            let n = scaled_normal3(&mut rng, sd);
            s.attitude = rng;
            attitude_fix(x, &n)
        });
        let lost = self.dropout > 0.0 && s.dropout.random::<f64>() < self.dropout;
        s.taken += 1;
        if lost || s.len == MAX_IN_FLIGHT {
            s.lost += 1;
            return false;
        }
        let slot = (s.head + s.len) % MAX_IN_FLIGHT;
        s.queue[slot] = Fix {
            t_valid: t,
            t_arrived: f64::NAN,
            position,
            attitude,
        };
        s.len += 1;
        true
    }

    /// Hand every frame whose latency has elapsed by `t` to `deliver`, oldest first.
    // Called at every sub-step and nearly always finding nothing due: inlined, the check is a
    // compare in the caller's loop.
    #[inline(always)]
    pub fn deliver(&self, s: &mut PositionState, t: f64, mut deliver: impl FnMut(&Fix)) {
        // The oldest frame is read in place: most calls find it still on its way.
        while s.len > 0 && s.queue[s.head].t_valid + self.latency_s <= t + 1e-9 {
            let mut f = s.queue[s.head];
            f.t_arrived = t;
            s.head = (s.head + 1) % MAX_IN_FLIGHT;
            s.len -= 1;
            deliver(&f);
        }
    }

    /// Report the sensor's numbers as `sensors.position.<key>` (and `sensors.attitude.*`).
    pub fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        visit("sensors.position.rate_hz", 1.0 / self.period);
        visit("sensors.position.std_m", self.std_m);
        visit("sensors.position.latency_s", self.latency_s);
        visit("sensors.position.dropout", self.dropout);
        visit(
            "sensors.attitude.mocap",
            self.attitude_std_rad.is_some() as u8 as f64,
        );
        if let Some(sd) = self.attitude_std_rad {
            visit("sensors.attitude.std_deg", sd.to_degrees());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_attitude_fix_is_nalgebras_construction() {
        // Angles in and out of the sine kernel's range, a zero and a tiny noise (the identity
        // below nalgebra's epsilon) and a large one.
        let angles = [
            (0.0, 0.0, 0.0),
            (0.3, -0.2, 0.1),
            (-1.2, 1.4, 3.1),
            (2.0, -0.7, -2.9),
            (0.01, 0.02, 7.5),
        ];
        let noises = [
            Vector3::zeros(),
            Vector3::new(1e-17, 0.0, 0.0),
            Vector3::new(1e-3, -2e-3, 5e-4),
            Vector3::new(0.4, 0.9, -1.3),
        ];
        for (phi, theta, psi) in angles {
            let x = State {
                phi,
                theta,
                psi,
                ..State::default()
            };
            for n in &noises {
                let got = attitude_fix(&x, n);
                let want = UnitQuaternion::from_euler_angles(phi, theta, psi)
                    * UnitQuaternion::from_scaled_axis(*n);
                let d = (got.coords - want.coords).amax();
                assert!(d < 4e-16, "({phi}, {theta}, {psi}), {n:?}: off by {d:e}");
            }
        }
    }
}
