//! Vehicle parameters: Table II of the paper (Quanser Qball-X4) as a typed, validated set.
//!
//! These are the *nominal* parameters the controller believes in. The truth plant starts from
//! the same numbers and then departs from them (mass events, drag, flapping, wind): the gap is
//! what the identifier has to learn.

use crate::real::{self, Real};

/// Where the four rotors sit and which way they turn, seen from above (looking down `-b3`,
/// `b1` forward, `b2` left, `b3` up along the thrust).
///
/// | layout | rotor 1 | rotor 2 | rotor 3 | rotor 4 |
/// | --- | --- | --- | --- | --- |
/// | [`Layout::Plus`] | `+b1` (front) | `-b1` (back) | `+b2` (left) | `-b2` (right) |
/// | [`Layout::X`] | front-left | back-right | back-left | front-right |
///
/// In both, rotors 1 and 2 turn clockwise and 3 and 4 counter-clockwise seen from above, so
/// the reaction torque `kappa_S T` of rotors 1-2 pushes the body counter-clockwise (`+b3`).
/// `X` is `+` turned 45 degrees counter-clockwise about `b3`: each rotor sits at `L` from the
/// centre of mass on an arm at 45 degrees to `b1` and `b2`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Layout {
    /// Table II's Qball-X4: rotors on the body axes.
    #[default]
    Plus,
    /// Rotors between the body axes (a Crazyflie, most racing and camera vehicles).
    X,
}

impl Layout {
    /// The layout's name in a scenario (`[airframe] layout`) and in reports: `"+"` or `"x"`.
    pub const fn name(self) -> &'static str {
        match self {
            Layout::Plus => "+",
            Layout::X => "x",
        }
    }

    /// The layout named `name` (`"+"` or `"x"`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "+" => Some(Layout::Plus),
            "x" => Some(Layout::X),
            _ => None,
        }
    }

    /// Rotor `i`'s position `(b1, b2)` over the arm length `L` (unit length).
    pub fn hub(self, i: usize) -> [Real; 2] {
        const H: Real = real::consts::FRAC_1_SQRT_2;
        let plus = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]];
        let x = [[H, H], [-H, -H], [-H, H], [H, -H]];
        match self {
            Layout::Plus => plus[i & 3],
            Layout::X => x[i & 3],
        }
    }
}

/// The physical parameters of the vehicle and the control period.
///
/// Field names carry units where they are not obvious; everything is SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Principal moments of inertia `[I1, I2, I3]` about `b1, b2, b3` in kg m^2.
    pub inertia: [Real; 3],
    /// Total moving mass `m_G` in kg.
    pub mass: Real,
    /// Maximum thrust of one rotor in N (the minimum is 0: rotors do not reverse).
    pub thrust_max: Real,
    /// `kappa_S`: yaw moment per newton of thrust, in m (eq. 5).
    pub k_s: Real,
    /// `L`: horizontal distance from the centre of mass to each rotor, in m.
    pub arm: Real,
    /// `d`: height of the rotor plane above the centre of mass, in m. Only the truth plant's
    /// blade flapping reads it (the moment arm of the flapped thrust); no controller does.
    pub rotor_height: Real,
    /// Gravitational acceleration in m/s^2 (the paper uses 10).
    pub gravity: Real,
    /// Control (sampling) period `Ts` in s.
    pub ts: Real,
    /// Where the rotors sit and which way they turn ([`Layout`]).
    pub layout: Layout,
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
    layout: Layout::Plus,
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
    /// The field lies outside its documented range ([`RANGES`]).
    OutOfRange(&'static str, Range),
    /// Four rotors at `thrust_max` cannot hold the vehicle up against gravity.
    HoverAboveLimit {
        /// Thrust per rotor needed to hover, N.
        hover_per_rotor: Real,
        /// The per-rotor limit, N.
        thrust_max: Real,
    },
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ParamError::NotFinite(field) => write!(f, "{field}: must be a finite number"),
            ParamError::OutOfRange(field, r) => write!(f, "{field}: must lie in {r}"),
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

/// The documented range of one parameter: `lo < v <= hi`, or `lo <= v <= hi` when
/// `lo_included`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The parameter's key (the `[airframe]` key of a scenario, without the section).
    pub key: &'static str,
    /// Lower end.
    pub lo: Real,
    /// Whether `lo` itself is allowed.
    pub lo_included: bool,
    /// Upper end (always allowed).
    pub hi: Real,
}

impl Range {
    /// Whether `v` lies in the range (NaN does not).
    pub fn contains(&self, v: Real) -> bool {
        (if self.lo_included {
            v >= self.lo
        } else {
            v > self.lo
        }) && v <= self.hi
    }
}

impl core::fmt::Display for Range {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let open = if self.lo_included { '[' } else { '(' };
        write!(f, "{open}{}, {}]", self.lo, self.hi)
    }
}

/// The range of every parameter, declared once: the scenario's `[airframe]` validation, the C
/// ABI's `nq_params_validate` and [`Params::validate`] all check these. Wide enough for any
/// vehicle from a micro quadrotor (a 27 g Crazyflie has `I ~ 1.4e-5 kg m^2`) to a heavy-lift
/// one, narrow enough that no quotient of them overflows and `duration / Ts` stays a countable
/// number of steps.
pub const RANGES: [Range; 8] = [
    Range {
        key: "inertia_kg_m2",
        lo: 1e-7,
        lo_included: true,
        hi: 1e3,
    },
    Range {
        key: "mass_kg",
        lo: 1e-3,
        lo_included: true,
        hi: 1e4,
    },
    Range {
        key: "thrust_max_n",
        lo: 0.0,
        lo_included: false,
        hi: 1e6,
    },
    Range {
        key: "k_s_m",
        lo: 0.0,
        lo_included: false,
        hi: 10.0,
    },
    Range {
        key: "arm_m",
        lo: 0.0,
        lo_included: false,
        hi: 100.0,
    },
    Range {
        key: "rotor_height_m",
        lo: 0.0,
        lo_included: true,
        hi: 10.0,
    },
    Range {
        key: "gravity_m_s2",
        lo: 0.0,
        lo_included: false,
        hi: 100.0,
    },
    Range {
        key: "ts_s",
        lo: 1e-4,
        lo_included: true,
        hi: 1.0,
    },
];

/// The range of the parameter `key` (one of [`RANGES`]), or `None` for another key.
pub fn range(key: &str) -> Option<Range> {
    RANGES.iter().find(|r| r.key == key).copied()
}

impl Params {
    /// Thrust per rotor that balances gravity, `m g / 4`, in N.
    pub fn hover_thrust_per_rotor(&self) -> Real {
        self.mass * self.gravity / 4.0
    }

    /// Check that every field is finite and within its range ([`RANGES`]: each is positive,
    /// except that the rotor plane may sit at the centre of mass), and that the vehicle can
    /// hover.
    pub fn validate(&self) -> Result<(), ParamError> {
        let fields: [(&'static str, Real); 10] = [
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
        // `fields` in the order of RANGES, the three inertias sharing its first row.
        for (i, (name, v)) in fields.into_iter().enumerate() {
            let r = RANGES[i.saturating_sub(2)];
            if !r.contains(v) {
                return Err(ParamError::OutOfRange(name, r));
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
        assert_eq!(
            p.validate(),
            Err(ParamError::OutOfRange("mass_kg", RANGES[1]))
        );
        let mut p = QBALL_X4;
        p.arm = 0.0;
        assert_eq!(
            p.validate(),
            Err(ParamError::OutOfRange("arm_m", RANGES[4]))
        );
        let mut p = QBALL_X4;
        p.k_s = 0.0;
        assert_eq!(
            p.validate(),
            Err(ParamError::OutOfRange("k_s_m", RANGES[3]))
        );
        let mut p = QBALL_X4;
        p.inertia[2] = Real::NAN;
        assert_eq!(p.validate(), Err(ParamError::NotFinite("inertia[2]")));
        let mut p = QBALL_X4;
        p.thrust_max = 3.0;
        assert!(matches!(
            p.validate(),
            Err(ParamError::HoverAboveLimit { .. })
        ));
        let mut p = QBALL_X4;
        p.rotor_height = -0.01;
        assert_eq!(
            p.validate(),
            Err(ParamError::OutOfRange("rotor_height_m", RANGES[5]))
        );
        // The rotor plane may sit at the centre of mass.
        let mut p = QBALL_X4;
        p.rotor_height = 0.0;
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn the_ranges_are_in_the_order_validate_reads_them() {
        let keys = RANGES.map(|r| r.key);
        assert_eq!(
            keys,
            [
                "inertia_kg_m2",
                "mass_kg",
                "thrust_max_n",
                "k_s_m",
                "arm_m",
                "rotor_height_m",
                "gravity_m_s2",
                "ts_s"
            ]
        );
        assert_eq!(range("ts_s"), Some(RANGES[7]));
        assert_eq!(range("ts"), None);
    }

    #[test]
    fn fields_outside_their_ranges_are_named() {
        let out = |p: Params| match p.validate() {
            Err(ParamError::OutOfRange(name, _)) => name,
            other => panic!("{other:?}"),
        };
        let mut p = QBALL_X4;
        p.ts = 5e-324;
        assert_eq!(out(p), "ts_s");
        p.ts = 2.0;
        assert_eq!(out(p), "ts_s");
        let mut p = QBALL_X4;
        p.inertia[1] = Real::MAX;
        assert_eq!(out(p), "inertia[1]");
        let mut p = QBALL_X4;
        p.mass = 5e-324;
        assert_eq!(out(p), "mass_kg");
        p.mass = 2e4;
        assert_eq!(out(p), "mass_kg");
        let mut p = QBALL_X4;
        p.ts = 1e-4;
        assert!(p.validate().is_ok());
    }
}
