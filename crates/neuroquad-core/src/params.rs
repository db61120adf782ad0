//! Vehicle parameters: Table II of the paper (Quanser Qball-X4) as a typed, validated set.
//!
//! These are the *nominal* parameters the controller believes in. The truth plant starts from
//! the same numbers and then departs from them (mass events, drag, flapping, wind): the gap is
//! what the identifier has to learn.

/// The physical parameters of the vehicle and the control period.
///
/// Field names carry units where they are not obvious; everything is SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Principal moments of inertia `[I1, I2, I3]` about `b1, b2, b3` in kg m^2.
    pub inertia: [f64; 3],
    /// Total moving mass `m_G` in kg.
    pub mass: f64,
    /// Maximum thrust of one rotor in N (the minimum is 0: rotors do not reverse).
    pub thrust_max: f64,
    /// `kappa_S`: yaw moment per newton of thrust, in m (eq. 5).
    pub k_s: f64,
    /// `L`: horizontal distance from the centre of mass to each rotor, in m.
    pub arm: f64,
    /// `d`: height of the rotor plane above the centre of mass, in m.
    pub rotor_height: f64,
    /// Gravitational acceleration in m/s^2 (the paper uses 10).
    pub gravity: f64,
    /// Control (sampling) period `Ts` in s.
    pub ts: f64,
}

/// Table II of the paper: the Quanser Qball-X4.
pub const QBALL_X4: Params = Params {
    inertia: [0.03, 0.03, 0.04],
    mass: 1.4,
    thrust_max: 15.0,
    k_s: 0.1,
    arm: 0.2,
    rotor_height: 0.02,
    gravity: 10.0,
    ts: 0.02,
};

impl Default for Params {
    fn default() -> Self {
        QBALL_X4
    }
}

/// Why a parameter set was refused. Each variant names the offending field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamError {
    /// The field is NaN or infinite.
    NotFinite(&'static str),
    /// The field must be strictly positive.
    NotPositive(&'static str),
    /// Four rotors at `thrust_max` cannot hold the vehicle up against gravity.
    HoverAboveLimit {
        /// Thrust per rotor needed to hover, N.
        hover_per_rotor: f64,
        /// The per-rotor limit, N.
        thrust_max: f64,
    },
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ParamError::NotFinite(field) => write!(f, "{field}: must be a finite number"),
            ParamError::NotPositive(field) => write!(f, "{field}: must be greater than zero"),
            ParamError::HoverAboveLimit {
                hover_per_rotor,
                thrust_max,
            } => write!(
                f,
                "thrust_max_n: hover needs {hover_per_rotor:.3} N per rotor, above the limit of {thrust_max:.3} N"
            ),
        }
    }
}

impl Params {
    /// Thrust per rotor that balances gravity, `m g / 4`, in N.
    pub fn hover_thrust_per_rotor(&self) -> f64 {
        self.mass * self.gravity / 4.0
    }

    /// Check that every field is finite and positive and that the vehicle can hover.
    pub fn validate(&self) -> Result<(), ParamError> {
        let fields: [(&'static str, f64); 10] = [
            ("inertia[0]", self.inertia[0]),
            ("inertia[1]", self.inertia[1]),
            ("inertia[2]", self.inertia[2]),
            ("mass_kg", self.mass),
            ("thrust_max_n", self.thrust_max),
            ("k_s_m", self.k_s),
            ("arm_m", self.arm),
            ("rotor_height_m", self.rotor_height),
            ("gravity_m_s2", self.gravity),
            ("ts_s", self.ts),
        ];
        for (name, v) in fields {
            if !v.is_finite() {
                return Err(ParamError::NotFinite(name));
            }
        }
        for (name, v) in fields {
            // The rotor plane may sit at the centre of mass (d = 0) but not below zero length.
            let ok = if name == "rotor_height_m" {
                v >= 0.0
            } else {
                v > 0.0
            };
            if !ok {
                return Err(ParamError::NotPositive(name));
            }
        }
        let hover = self.hover_thrust_per_rotor();
        if hover >= self.thrust_max {
            return Err(ParamError::HoverAboveLimit {
                hover_per_rotor: hover,
                thrust_max: self.thrust_max,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_ii_validates_and_hovers_at_3_5_newton() {
        QBALL_X4.validate().unwrap();
        assert!((QBALL_X4.hover_thrust_per_rotor() - 3.5).abs() < 1e-12);
    }

    #[test]
    fn each_bad_field_is_named() {
        let mut p = QBALL_X4;
        p.mass = -1.0;
        assert_eq!(p.validate(), Err(ParamError::NotPositive("mass_kg")));
        let mut p = QBALL_X4;
        p.inertia[2] = f64::NAN;
        assert_eq!(p.validate(), Err(ParamError::NotFinite("inertia[2]")));
        let mut p = QBALL_X4;
        p.thrust_max = 3.0;
        assert!(matches!(
            p.validate(),
            Err(ParamError::HoverAboveLimit { .. })
        ));
        let mut p = QBALL_X4;
        p.rotor_height = -0.01;
        assert_eq!(p.validate(), Err(ParamError::NotPositive("rotor_height_m")));
    }
}
