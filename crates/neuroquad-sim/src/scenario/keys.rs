//! The scenario schema as the reference shows it and validation reads it: every key's unit,
//! default and range, declared once ([`KEYS`]). A number's range is data ([`Number`]): the
//! book's scenario-keys page prints it and every section's `validate` checks the value against
//! it through [`check`] (the message names the key as the user wrote it). Conditions that
//! involve other keys (`settle_s` below `duration_s`, hover below the thrust limit) are code in
//! the section that knows both, and written in the declaration's `note`. Tests tie the list to
//! the parser both ways and fly every default and range end through validation.

use crate::error::{ConfigError, Num};
use crate::plant::actuator::MAX_DELAY_STEPS;
use crate::plant::MAX_SUBSTEPS;
use crate::trajectory::MAX_BURN_IN_STEPS;
use crate::wind::MAX_ALTITUDE_M;
use neuroquad_core::options::Bounds;
use neuroquad_core::params::RANGES;

/// What kind of value a key takes, and for a number its range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Number {
    /// Not a number: a name, a flag or a table; the values it takes are the key's `note`.
    No,
    /// A finite real number in the bounds.
    Real(Bounds),
    /// A whole number in the bounds.
    Whole(Bounds),
    /// An array of finite real numbers, each in the bounds.
    Each(Bounds),
}

/// One key of the scenario schema: its dotted path (`[i]`: an array's element), unit (`1`:
/// dimensionless; empty: not a number), default (`required`: no default), the range of a
/// number, and a note (for a number, any condition that involves other keys; for anything
/// else, the values it takes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyDoc {
    /// Dotted path.
    pub key: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Default, as written in a scenario file where it is a value.
    pub default: &'static str,
    /// The number's kind and range, the one validation checks.
    pub number: Number,
    /// The rest of the range, in words.
    pub note: &'static str,
}

impl KeyDoc {
    /// The number's bounds (`None`: not a number).
    pub fn bounds(&self) -> Option<Bounds> {
        match self.number {
            Number::No => None,
            Number::Real(b) | Number::Whole(b) | Number::Each(b) => Some(b),
        }
    }

    /// The range as the reference prints it: the bounds (`[lo, hi]`, `(`/`)` for an open end,
    /// `each` for an array's elements, `an integer`), then the note.
    pub fn range(&self) -> String {
        let number = match self.number {
            Number::No => return self.note.to_string(),
            Number::Real(b) => b.to_string(),
            Number::Whole(b) => format!("{b}, an integer"),
            Number::Each(b) => format!("{b} each"),
        };
        if self.note.is_empty() {
            number
        } else {
            format!("{number}; {}", self.note)
        }
    }
}

type Text = &'static str;

const fn row(key: Text, unit: Text, default: Text, number: Number, note: Text) -> KeyDoc {
    KeyDoc {
        key,
        unit,
        default,
        number,
        note,
    }
}

/// A key that is not a number (or one whose range is only words, `seed`).
const fn key(key: Text, unit: Text, default: Text, note: Text) -> KeyDoc {
    row(key, unit, default, Number::No, note)
}

const fn real(key: Text, unit: Text, default: Text, bounds: Bounds, note: Text) -> KeyDoc {
    row(key, unit, default, Number::Real(bounds), note)
}

const fn whole(key: Text, unit: Text, default: Text, bounds: Bounds, note: Text) -> KeyDoc {
    row(key, unit, default, Number::Whole(bounds), note)
}

const fn each(key: Text, unit: Text, default: Text, bounds: Bounds, note: Text) -> KeyDoc {
    row(key, unit, default, Number::Each(bounds), note)
}

/// A vehicle parameter, of the true airframe (`[airframe]`) or of what the controllers believe
/// (`[controller.model]`): its range is the core's (`neuroquad_core::params::RANGES`, the one
/// the C ABI and the Python `Params` check too), found by the key's last name at compile time.
const fn vehicle(key: Text, unit: Text, default: Text, note: Text) -> KeyDoc {
    real(key, unit, default, core_bounds(key), note)
}

/// An `[airframe]` array (the inertia), each element in the core's range.
const fn vehicle_each(key: Text, unit: Text, default: Text, note: Text) -> KeyDoc {
    each(key, unit, default, core_bounds(key), note)
}

/// The core's range of the vehicle key `key` by its last name (`controller.model.mass_kg`:
/// `RANGES`' `mass_kg`); a key the core does not declare stops the build.
const fn core_bounds(key: Text) -> Bounds {
    let k = key.as_bytes();
    // The last name starts after the last '.'.
    let mut start = k.len();
    while start > 0 && k[start - 1] != b'.' {
        start -= 1;
    }
    let mut i = 0;
    while i < RANGES.len() {
        let r = RANGES[i];
        let c = r.key.as_bytes();
        let mut j = 0;
        while k.len() == start + c.len() && j < c.len() && k[start + j] == c[j] {
            j += 1;
        }
        if k.len() == start + c.len() && j == c.len() {
            return Bounds {
                lo: r.lo,
                lo_closed: r.lo_included,
                hi: r.hi,
                hi_closed: true,
            };
        }
        i += 1;
    }
    panic!("a vehicle key without a range in neuroquad_core::params::RANGES")
}

/// The declaration of the key the user wrote (`wind.gusts[2].amplitude_m_s[1]` is declared as
/// `wind.gusts[i].amplitude_m_s`, an array's elements under the array's key).
pub fn declared(written: &str) -> Option<&'static KeyDoc> {
    let mut key = String::with_capacity(written.len());
    let mut rest = written;
    while let Some(open) = rest.find('[') {
        key.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        match after.find(']') {
            Some(close) if after[..close].bytes().all(|b| b.is_ascii_digit()) => {
                key.push_str("[i]");
                rest = &after[close + 1..];
            }
            _ => {
                key.push('[');
                rest = after;
            }
        }
    }
    key.push_str(rest);
    let find = |k: &str| KEYS.iter().find(|d| d.key == k);
    find(&key).or_else(|| {
        key.strip_suffix("[i]")
            .and_then(find)
            .filter(|d| matches!(d.number, Number::Each(_)))
    })
}

/// Check `v` for the key `field` of the section `section` (`""`: the top level) against the
/// key's declared range: `Ok(v)` inside it, else an error naming `field` (the section's own
/// name for it, as every section's errors are relative to the section), with the range.
pub fn check(section: &str, field: &str, v: f64) -> Result<f64, ConfigError> {
    let written = if section.is_empty() {
        field.to_string()
    } else {
        format!("{section}.{field}")
    };
    let Some(d) = declared(&written) else {
        return Err(ConfigError::new(field, "has no declared range"));
    };
    let Some(b) = d.bounds() else {
        return Err(ConfigError::new(field, "is not a number"));
    };
    if !v.is_finite() {
        return Err(ConfigError::new(field, "must be a finite number"));
    }
    if b.contains(v) {
        return Ok(v);
    }
    let unbounded = b.lo == 0.0 && b.hi == f64::INFINITY;
    let reason = if matches!(d.number, Number::Whole(_)) {
        format!(
            "must be between {} and {} (got {})",
            Num(b.lo),
            Num(b.hi),
            Num(v)
        )
    } else if unbounded && b.lo_closed {
        format!("must not be negative (got {})", Num(v))
    } else if unbounded {
        format!("must be greater than zero (got {})", Num(v))
    } else {
        format!("must lie in {b} (got {})", Num(v))
    };
    Err(ConfigError::new(field, reason))
}

/// [`check`] of a whole number.
pub fn check_whole(section: &str, field: &str, n: usize) -> Result<usize, ConfigError> {
    check(section, field, n as f64).map(|_| n)
}

/// [`check`] of every element of an array, naming `field[i]`.
pub fn check_each(section: &str, field: &str, v: &[f64]) -> Result<(), ConfigError> {
    for (i, x) in v.iter().enumerate() {
        check(section, &format!("{field}[{i}]"), *x)?;
    }
    Ok(())
}

/// Every key of the scenario schema with its unit, default and range: the one list the book's
/// scenario-keys page is generated from and validation's [`check`] reads. A test walks the
/// parser and fails on a key it accepts that this does not list (and the other way round), and
/// flies each default and each end of each number range through the parser
/// (`tests/scenario_keys.rs`). The controllers' own tables (`controller.<family>.*`) are
/// declared with their controllers (`neuroquad_core::options`).
pub const KEYS: &[KeyDoc] = &[
    key(
        "name",
        "",
        "required",
        "safe characters: letters, digits, `_`, `-`, `.`; not starting with `.` or `-`; at most 64",
    ),
    key("description", "", "\"\"", "at most 1000 bytes"),
    real(
        "duration_s",
        "s",
        "required",
        Bounds::open(0.0, f64::INFINITY),
        "at most 1e7 control periods (airframe.ts_s)",
    ),
    real(
        "settle_s",
        "s",
        "10",
        Bounds::below(0.0, f64::INFINITY),
        "below duration_s",
    ),
    key("seed", "1", "0", "an integer in [0, 2^64)"),
    vehicle_each("airframe.inertia_kg_m2", "kg m^2", "[0.03, 0.03, 0.04]", ""),
    vehicle(
        "airframe.mass_kg",
        "kg",
        "1.4",
        "hover below the thrust limit",
    ),
    vehicle(
        "airframe.thrust_max_n",
        "N",
        "15",
        "above the hover thrust per rotor",
    ),
    vehicle("airframe.k_s_m", "m", "0.1", ""),
    vehicle("airframe.arm_m", "m", "0.2", ""),
    vehicle("airframe.rotor_height_m", "m", "0.02", ""),
    vehicle(
        "airframe.gravity_m_s2",
        "m/s^2",
        "10",
        "hover below the thrust limit",
    ),
    vehicle(
        "airframe.ts_s",
        "s",
        "0.02",
        "the controllers' filters below its Nyquist frequency",
    ),
    key("airframe.layout", "", "\"+\"", "\"+\", \"x\""),
    whole(
        "plant.substeps",
        "1",
        "5",
        Bounds::closed(1.0, MAX_SUBSTEPS as f64),
        "",
    ),
    key(
        "plant.rk4_substeps",
        "1",
        "plant.substeps",
        "a divisor of plant.substeps (the sensors' sub-step grid), an integer",
    ),
    key("plant.drag", "", "true", "true, false"),
    real(
        "plant.cd",
        "N s^2/m^2",
        "0.05",
        Bounds::closed(0.0, 10.0),
        "",
    ),
    key("plant.flapping", "", "false", "true, false"),
    real(
        "plant.flap_angle_deg",
        "deg",
        "5",
        Bounds::below(0.0, 90.0),
        "",
    ),
    real(
        "plant.flap_saturation_m_s",
        "m/s",
        "5",
        Bounds::above(0.0, 1000.0),
        "",
    ),
    real(
        "plant.inertia_scale",
        "1",
        "1",
        Bounds::above(0.0, 100.0),
        "",
    ),
    real(
        "actuators.time_constant_s",
        "s",
        "0",
        Bounds::closed(0.0, 10.0),
        "",
    ),
    real(
        "actuators.time_constant_down_s",
        "s",
        "time_constant_s",
        Bounds::closed(0.0, 10.0),
        "",
    ),
    real(
        "actuators.rate_limit_n_s",
        "N/s",
        "none (unlimited)",
        Bounds::above(0.0, 1e6),
        "",
    ),
    whole(
        "actuators.delay_steps",
        "control periods",
        "0",
        Bounds::closed(0.0, MAX_DELAY_STEPS as f64),
        "",
    ),
    whole(
        "actuators.faults[i].rotor",
        "1",
        "required",
        Bounds::closed(1.0, 4.0),
        "",
    ),
    real(
        "actuators.faults[i].t_s",
        "s",
        "required",
        Bounds::below(0.0, f64::INFINITY),
        "below duration_s, in time order; at most 64 faults",
    ),
    real(
        "actuators.faults[i].efficiency",
        "1",
        "required",
        Bounds::closed(0.0, 1.0),
        "",
    ),
    real(
        "wind.mean_speed_m_s",
        "m/s",
        "0",
        Bounds::closed(0.0, 100.0),
        "",
    ),
    real(
        "wind.mean_dir_deg",
        "deg",
        "0",
        Bounds::closed(-3600.0, 3600.0),
        "",
    ),
    real(
        "wind.mean_vertical_m_s",
        "m/s",
        "0",
        Bounds::closed(-50.0, 50.0),
        "",
    ),
    key(
        "wind.turbulence.intensity",
        "",
        "none",
        "light, moderate, severe; one of intensity, w20_kt, sigma_m_s + length_m",
    ),
    real(
        "wind.turbulence.w20_kt",
        "kt",
        "none",
        Bounds::closed(0.0, 200.0),
        "",
    ),
    each(
        "wind.turbulence.sigma_m_s",
        "m/s",
        "none",
        Bounds::closed(0.0, 50.0),
        "with length_m",
    ),
    each(
        "wind.turbulence.length_m",
        "m",
        "none",
        Bounds::above(0.0, 1e5),
        "with sigma_m_s",
    ),
    real(
        "wind.turbulence.altitude_m",
        "m",
        "1",
        Bounds::closed(0.0, MAX_ALTITUDE_M),
        "",
    ),
    real(
        "wind.turbulence.min_airspeed_m_s",
        "m/s",
        "1",
        Bounds::above(0.0, 100.0),
        "",
    ),
    real(
        "wind.gusts[i].start_s",
        "s",
        "required",
        Bounds::below(0.0, f64::INFINITY),
        "below duration_s; at most 1000 gusts",
    ),
    real(
        "wind.gusts[i].duration_s",
        "s",
        "required",
        Bounds::above(0.0, 1e5),
        "",
    ),
    each(
        "wind.gusts[i].amplitude_m_s",
        "m/s",
        "required",
        Bounds::closed(-100.0, 100.0),
        "",
    ),
    real(
        "events[i].t_s",
        "s",
        "required",
        Bounds::below(0.0, f64::INFINITY),
        "below duration_s, in time order; at most 10000 events",
    ),
    real(
        "events[i].mass_scale",
        "1",
        "required",
        Bounds::above(0.0, 100.0),
        "hover below the thrust limit",
    ),
    real(
        "events[i].inertia_scale",
        "1",
        "1",
        Bounds::above(0.0, 100.0),
        "",
    ),
    key(
        "trajectory.path.kind",
        "",
        "required",
        "hover, circle, helix, figure8, rossler",
    ),
    each(
        "trajectory.path.position_m",
        "m",
        "required (hover)",
        Bounds::closed(-1e4, 1e4),
        "",
    ),
    real(
        "trajectory.path.radius_m",
        "m",
        "required (circle, helix)",
        Bounds::above(0.0, 1e4),
        "",
    ),
    real(
        "trajectory.path.half_width_m",
        "m",
        "required (figure8)",
        Bounds::above(0.0, 1e4),
        "",
    ),
    real(
        "trajectory.path.period_s",
        "s",
        "required (circle, helix, figure8)",
        Bounds::above(0.0, 1e7),
        "",
    ),
    real(
        "trajectory.path.altitude_m",
        "m",
        "required (circle, helix, figure8)",
        Bounds::closed(-1e4, 1e4),
        "",
    ),
    real(
        "trajectory.path.climb_m_s",
        "m/s",
        "required (helix)",
        Bounds::closed(-100.0, 100.0),
        "",
    ),
    each(
        "trajectory.path.center_m",
        "m",
        "[0, 0]",
        Bounds::closed(-1e4, 1e4),
        "",
    ),
    real(
        "trajectory.path.a",
        "1",
        "0.2",
        Bounds::closed(-100.0, 100.0),
        "",
    ),
    real(
        "trajectory.path.b",
        "1",
        "0.2",
        Bounds::closed(-100.0, 100.0),
        "",
    ),
    real(
        "trajectory.path.c",
        "1",
        "5.7",
        Bounds::closed(-100.0, 100.0),
        "",
    ),
    real(
        "trajectory.path.tau_s",
        "s",
        "5",
        Bounds::above(0.0, 1e6),
        "",
    ),
    whole(
        "trajectory.path.burn_in_steps",
        "1",
        "50000",
        Bounds::closed(0.0, MAX_BURN_IN_STEPS as f64),
        "",
    ),
    each(
        "trajectory.path.initial_state",
        "1",
        "[1, 1, 0]",
        Bounds::closed(-1000.0, 1000.0),
        "",
    ),
    each(
        "trajectory.path.scale",
        "m",
        "[0.1, 0.1, 0.05]",
        Bounds::closed(-1000.0, 1000.0),
        "",
    ),
    each(
        "trajectory.path.offset_m",
        "m",
        "[0, 0, 1]",
        Bounds::closed(-1e4, 1e4),
        "",
    ),
    key("trajectory.yaw.kind", "", "\"hold\"", "hold, ramp"),
    real(
        "trajectory.yaw.yaw_deg",
        "deg",
        "0",
        Bounds::closed(-3600.0, 3600.0),
        "",
    ),
    real(
        "trajectory.yaw.rate_deg_s",
        "deg/s",
        "required (ramp)",
        Bounds::closed(-3600.0, 3600.0),
        "",
    ),
    real(
        "trajectory.yaw.start_deg",
        "deg",
        "0",
        Bounds::closed(-3600.0, 3600.0),
        "",
    ),
    real(
        "trajectory.join_s",
        "s",
        "5",
        Bounds::closed(0.0, 1e4),
        "0 (no join) or at least 0.001",
    ),
    each(
        "initial.offset_m",
        "m",
        "[0, 0, 0]",
        Bounds::closed(-1000.0, 1000.0),
        "",
    ),
    real(
        "initial.yaw_offset_deg",
        "deg",
        "0",
        Bounds::closed(-3600.0, 3600.0),
        "",
    ),
    real(
        "sensors.attitude_std_rad",
        "rad",
        "0",
        Bounds::closed(0.0, 1.0),
        "",
    ),
    real(
        "sensors.rate_std_rad_s",
        "rad/s",
        "0",
        Bounds::closed(0.0, 10.0),
        "",
    ),
    real(
        "sensors.position_std_m",
        "m",
        "0",
        Bounds::closed(0.0, 10.0),
        "",
    ),
    real(
        "sensors.velocity_std_m_s",
        "m/s",
        "0",
        Bounds::closed(0.0, 10.0),
        "",
    ),
    real(
        "sensors.noise_scale",
        "1",
        "1",
        Bounds::closed(0.0, 100.0),
        "",
    ),
    real(
        "sensors.imu.rate_hz",
        "Hz",
        "one sample per RK4 sub-step",
        Bounds::open(0.0, f64::INFINITY),
        "a whole number of sub-steps per sample and samples per control period",
    ),
    real(
        "sensors.imu.gyro_noise_deg_s_rthz",
        "deg/s/sqrt(Hz)",
        "0.014",
        Bounds::below(0.0, f64::INFINITY),
        "",
    ),
    real(
        "sensors.imu.accel_noise_ug_rthz",
        "ug/sqrt(Hz)",
        "190",
        Bounds::below(0.0, f64::INFINITY),
        "",
    ),
    real(
        "sensors.imu.gyro_bias_walk_rad_s2_rthz",
        "rad/s^2/sqrt(Hz)",
        "1.9393e-5",
        Bounds::below(0.0, f64::INFINITY),
        "",
    ),
    real(
        "sensors.imu.accel_bias_walk_m_s3_rthz",
        "m/s^3/sqrt(Hz)",
        "0.003",
        Bounds::below(0.0, f64::INFINITY),
        "",
    ),
    real(
        "sensors.imu.gyro_bias_deg_s",
        "deg/s",
        "1",
        Bounds::below(0.0, f64::INFINITY),
        "",
    ),
    real(
        "sensors.imu.accel_bias_mg",
        "mg",
        "20",
        Bounds::below(0.0, f64::INFINITY),
        "",
    ),
    real(
        "sensors.position.rate_hz",
        "Hz",
        "100",
        Bounds::open(0.0, f64::INFINITY),
        "a whole number of sub-steps per frame",
    ),
    real(
        "sensors.position.std_m",
        "m",
        "0.001",
        Bounds::below(0.0, f64::INFINITY),
        "",
    ),
    real(
        "sensors.position.latency_s",
        "s",
        "0.01",
        Bounds::below(0.0, f64::INFINITY),
        "fewer than 64 frames in flight",
    ),
    real(
        "sensors.position.dropout",
        "1",
        "0",
        Bounds::below(0.0, 1.0),
        "",
    ),
    key("sensors.attitude.source", "", "\"imu\"", "imu, mocap"),
    real(
        "sensors.attitude.std_deg",
        "deg",
        "0.5",
        Bounds::below(0.0, f64::INFINITY),
        "",
    ),
    key(
        "estimator.kind",
        "",
        "noisy with [sensors] white noise, else truth",
        "truth, noisy, ekf, ekf-horizon",
    ),
    key(
        "estimator.precision",
        "",
        "\"f64\"",
        "f64, f32; kind = \"ekf\" or \"ekf-horizon\" only",
    ),
    real(
        "estimator.fusion_rate_hz",
        "Hz",
        "100",
        Bounds::open(0.0, f64::INFINITY),
        "at most the IMU's rate; kind = \"ekf-horizon\" only",
    ),
    real(
        "estimator.alignment_s",
        "s",
        "1",
        Bounds::closed(0.0, crate::runner::estimation::MAX_ALIGNMENT_S),
        "kind = \"ekf\" or \"ekf-horizon\" only (0: no alignment)",
    ),
    key(
        "controller.name",
        "",
        "\"neural-smc-vehicle\"",
        "a name of `neuroquad_sim::controllers::NAMES`",
    ),
    key("controller.precision", "", "\"f64\"", "f64, f32"),
    vehicle(
        "controller.model.mass_kg",
        "kg",
        "the airframe's",
        "not with mass_scale",
    ),
    real(
        "controller.model.mass_scale",
        "1",
        "1",
        Bounds::above(0.0, 100.0),
        "not with mass_kg; the scaled mass in the airframe's range",
    ),
    vehicle_each(
        "controller.model.inertia_kg_m2",
        "kg m^2",
        "the airframe's",
        "not with inertia_scale",
    ),
    real(
        "controller.model.inertia_scale",
        "1",
        "1",
        Bounds::above(0.0, 100.0),
        "not with inertia_kg_m2; the scaled inertia in the airframe's range",
    ),
    vehicle("controller.model.arm_m", "m", "the airframe's", ""),
    vehicle("controller.model.k_s_m", "m", "the airframe's", ""),
    vehicle(
        "controller.model.thrust_max_n",
        "N",
        "the airframe's",
        "above the model's hover thrust",
    ),
    real(
        "controller.model.actuator_time_constant_s",
        "s",
        "actuators.time_constant_s",
        Bounds::closed(0.0, 10.0),
        "",
    ),
    whole(
        "controller.model.delay_steps",
        "control periods",
        "actuators.delay_steps",
        Bounds::closed(0.0, MAX_DELAY_STEPS as f64),
        "",
    ),
    key("controller.indi.*", "", "", "the controller options page"),
    key(
        "controller.neural_smc.*",
        "",
        "",
        "the controller options page",
    ),
    key("controller.se3.*", "", "", "the controller options page"),
    key(
        "controller.se3_tuned.*",
        "",
        "",
        "the controller options page",
    ),
    real(
        "limits.max_tilt_deg",
        "deg",
        "90",
        Bounds::above(0.0, 180.0),
        "",
    ),
    real(
        "limits.max_position_error_m",
        "m",
        "20",
        Bounds::above(0.0, 1e6),
        "",
    ),
    key("output.csv", "", "true", "true, false"),
    key("output.figures", "", "true", "true, false"),
    key("output.svg", "", "false", "true, false"),
];

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(key: &str) -> &'static KeyDoc {
        KEYS.iter().find(|d| d.key == key).unwrap()
    }

    /// A limit the notes state in words is the constant the code checks.
    #[test]
    fn the_notes_state_the_limits_the_code_checks() {
        use crate::scenario::{MAX_DESCRIPTION, MAX_EVENTS, MAX_NAME, MAX_STEPS};
        let cases = [
            ("name", format!("at most {MAX_NAME}")),
            ("description", format!("at most {MAX_DESCRIPTION} bytes")),
            (
                "duration_s",
                format!("at most {:e} control periods", MAX_STEPS as f64),
            ),
            ("events[i].t_s", format!("at most {MAX_EVENTS} events")),
            (
                "wind.gusts[i].start_s",
                format!("at most {} gusts", crate::wind::MAX_GUSTS),
            ),
            (
                "actuators.faults[i].t_s",
                format!("at most {} faults", crate::plant::actuator::MAX_FAULTS),
            ),
            (
                "sensors.position.latency_s",
                format!(
                    "fewer than {} frames",
                    crate::sensors::position::MAX_IN_FLIGHT
                ),
            ),
            (
                "trajectory.join_s",
                format!("at least {}", crate::trajectory::MIN_JOIN_S),
            ),
        ];
        for (key, words) in cases {
            assert!(
                doc(key).note.contains(&words),
                "{key}: {:?} does not say {words:?}",
                doc(key).note
            );
        }
    }

    /// A range is data wherever it is a number's: a `key` row's words never open with one.
    #[test]
    fn number_ranges_are_bounds_not_words() {
        for d in KEYS {
            if d.number == Number::No {
                assert!(
                    !d.note.starts_with(['[', '(']),
                    "{}: a number range in words ({:?}): declare it with `real`, `whole` or `each`",
                    d.key,
                    d.note
                );
            }
        }
    }

    #[test]
    fn the_key_written_finds_its_declaration() {
        assert_eq!(declared("plant.cd").unwrap().key, "plant.cd");
        assert_eq!(
            declared("wind.gusts[12].amplitude_m_s[2]").unwrap().key,
            "wind.gusts[i].amplitude_m_s"
        );
        assert_eq!(
            declared("airframe.inertia_kg_m2[1]").unwrap().key,
            "airframe.inertia_kg_m2"
        );
        // An element of a key that is not an array is not that key.
        assert_eq!(declared("plant.cd[0]"), None);
        assert_eq!(declared("plant.cdx"), None);
    }

    #[test]
    fn the_vehicle_keys_take_the_cores_ranges() {
        let model = ["mass_kg", "inertia_kg_m2", "thrust_max_n", "k_s_m", "arm_m"];
        for r in RANGES {
            let mut keys = vec![format!("airframe.{}", r.key)];
            if model.contains(&r.key) {
                keys.push(format!("controller.model.{}", r.key));
            }
            for key in keys {
                let b = doc(&key).bounds().unwrap();
                assert_eq!(
                    (b.lo, b.lo_closed, b.hi, b.hi_closed),
                    (r.lo, r.lo_included, r.hi, true),
                    "{key}"
                );
            }
        }
    }

    #[test]
    fn a_refusal_names_the_key_written_and_the_range() {
        let e = check("wind", "gusts[3].amplitude_m_s[1]", 101.0).unwrap_err();
        assert_eq!(e.field, "gusts[3].amplitude_m_s[1]");
        assert_eq!(e.reason, "must lie in [-100, 100] (got 101)");
        let e = check("plant", "cd", f64::NAN).unwrap_err();
        assert_eq!(
            (e.field.as_str(), e.reason.as_str()),
            ("cd", "must be a finite number")
        );
        let e = check_whole("plant", "substeps", 0).unwrap_err();
        assert_eq!(
            e.reason,
            format!("must be between 1 and {MAX_SUBSTEPS} (got 0)")
        );
        let e = check("sensors.position", "std_m", -1.0).unwrap_err();
        assert_eq!(e.reason, "must not be negative (got -1)");
        let e = check("sensors.imu", "rate_hz", 0.0).unwrap_err();
        assert_eq!(e.reason, "must be greater than zero (got 0)");
        assert_eq!(check("plant", "cd", 10.0), Ok(10.0));
    }
}
