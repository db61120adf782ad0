//! Each episode's random start and vehicle: uniform draws within `+-` each range around the
//! scenario's start, and the true mass and inertia scaled, from the episode's seed (stream
//! `runner::stream::TASK`).

use crate::error::ConfigError;
use neuroquad_core::state::State;

/// The ranges of each episode's random start and vehicle (see the module documentation). All
/// finite and not negative; `attitude_deg` and `yaw_deg` below 90, `mass` and `inertia` below 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Randomization {
    /// Start position off the scenario's start, per axis, m.
    pub position_m: f64,
    /// Start body velocity, per axis, m/s.
    pub velocity_m_s: f64,
    /// Start roll and pitch, degrees.
    pub attitude_deg: f64,
    /// Start yaw off the scenario's, degrees.
    pub yaw_deg: f64,
    /// Start body rates, per axis, rad/s.
    pub rates_rad_s: f64,
    /// Relative spread of the true mass.
    pub mass: f64,
    /// Relative spread of the true principal inertia (one factor for the three axes).
    pub inertia: f64,
}

impl Randomization {
    /// No randomisation: every episode starts at the scenario's start with its vehicle.
    pub const NONE: Randomization = Randomization {
        position_m: 0.0,
        velocity_m_s: 0.0,
        attitude_deg: 0.0,
        yaw_deg: 0.0,
        rates_rad_s: 0.0,
        mass: 0.0,
        inertia: 0.0,
    };

    /// The `learn` preset's: 0.2 m, 0.2 m/s, 10 deg of roll and pitch, 10 deg of yaw,
    /// 0.2 rad/s, the nominal vehicle.
    pub const LEARN: Randomization = Randomization {
        position_m: 0.2,
        velocity_m_s: 0.2,
        attitude_deg: 10.0,
        yaw_deg: 10.0,
        rates_rad_s: 0.2,
        mass: 0.0,
        inertia: 0.0,
    };

    /// The keys, as [`Randomization::set`] takes them.
    pub const KEYS: [&'static str; 7] = [
        "position_m",
        "velocity_m_s",
        "attitude_deg",
        "yaw_deg",
        "rates_rad_s",
        "mass",
        "inertia",
    ];

    fn slot(&mut self, key: &str) -> Option<(&mut f64, f64)> {
        Some(match key {
            "position_m" => (&mut self.position_m, f64::INFINITY),
            "velocity_m_s" => (&mut self.velocity_m_s, f64::INFINITY),
            "attitude_deg" => (&mut self.attitude_deg, 90.0),
            "yaw_deg" => (&mut self.yaw_deg, 90.0),
            "rates_rad_s" => (&mut self.rates_rad_s, f64::INFINITY),
            "mass" => (&mut self.mass, 1.0),
            "inertia" => (&mut self.inertia, 1.0),
            _ => return None,
        })
    }

    /// Set the range `key` (field `randomize.KEY` in errors).
    pub fn set(&mut self, key: &str, value: f64) -> Result<(), ConfigError> {
        let field = format!("randomize.{key}");
        let (slot, max) = self.slot(key).ok_or_else(|| {
            ConfigError::new(
                &field,
                format!("unknown range (known: {})", Self::KEYS.join(", ")),
            )
        })?;
        crate::error::non_negative(&field, value)?;
        if value >= max {
            return Err(ConfigError::new(
                &field,
                format!("must be below {max} (got {value})"),
            ));
        }
        *slot = value;
        Ok(())
    }

    /// The ranges by name, in [`Randomization::KEYS`] order.
    pub fn values(&self) -> [(&'static str, f64); 7] {
        let mut r = *self;
        Self::KEYS.map(|k| (k, *r.slot(k).expect("every key has a slot").0))
    }

    /// Check every range (the errors of [`Randomization::set`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut r = Randomization::NONE;
        for (k, v) in self.values() {
            r.set(k, v)?;
        }
        Ok(())
    }

    /// True when every range is 0.
    pub fn is_none(&self) -> bool {
        self.values().iter().all(|(_, v)| *v == 0.0)
    }

    /// The start and vehicle scales of one episode: `start` moved by seven draws `u` in
    /// `[-1, 1]` per range (always all drawn, in [`Randomization::KEYS`] order with three per
    /// vector, so one range does not change another's numbers). Returns the start state, the
    /// mass scale and the inertia scale.
    pub fn draw(&self, start: &State, u: &[f64; RANDOM_DRAWS]) -> (State, f64, f64) {
        let mut x = *start;
        x.x += self.position_m * u[0];
        x.y += self.position_m * u[1];
        x.z += self.position_m * u[2];
        x.u += self.velocity_m_s * u[3];
        x.v += self.velocity_m_s * u[4];
        x.w += self.velocity_m_s * u[5];
        x.phi += self.attitude_deg.to_radians() * u[6];
        x.theta += self.attitude_deg.to_radians() * u[7];
        x.psi += self.yaw_deg.to_radians() * u[8];
        x.p += self.rates_rad_s * u[9];
        x.q += self.rates_rad_s * u[10];
        x.r += self.rates_rad_s * u[11];
        (x, 1.0 + self.mass * u[12], 1.0 + self.inertia * u[13])
    }
}

/// Uniform draws one random start takes ([`Randomization::draw`]).
pub const RANDOM_DRAWS: usize = 14;
