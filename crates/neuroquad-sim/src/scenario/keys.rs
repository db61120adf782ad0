//! The scenario schema as the reference shows it: every key's unit, default and range, declared
//! once ([`KEYS`]). The book's scenario-keys page is generated from it, and tests tie it to the
//! parser both ways and fly every default and range end through validation.

/// One key of the scenario schema as the reference shows it: its dotted path (`[i]`: an
/// array's element), unit (`1`: dimensionless; empty: not a number), default (`required`: no
/// default) and range (a number range first, `[lo, hi]` with `(`/`)` for an open end, then any
/// condition that involves other keys; or the values a name or a flag takes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeyDoc {
    /// Dotted path.
    pub key: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Default, as written in a scenario file where it is a value.
    pub default: &'static str,
    /// Range.
    pub range: &'static str,
}

const fn key(
    key: &'static str,
    unit: &'static str,
    default: &'static str,
    range: &'static str,
) -> KeyDoc {
    KeyDoc {
        key,
        unit,
        default,
        range,
    }
}

/// Every key of the scenario schema with its unit, default and range: the one list the book's
/// scenario-keys page is generated from. A test walks the parser and fails on a key it accepts
/// that this does not list (and the other way round), and flies each default and each end of
/// each number range through the parser (`tests/scenario_keys.rs`), so the list says what
/// validation does. The controllers' own tables (`controller.<family>.*`) are declared with
/// their controllers (`neuroquad_core::options`).
pub const KEYS: &[KeyDoc] = &[
    key(
        "name",
        "",
        "required",
        "safe characters: letters, digits, `_`, `-`, `.`; not starting with `.` or `-`; at most 64",
    ),
    key("description", "", "\"\"", "at most 1000 bytes"),
    key("duration_s", "s", "required", "(0, 1e7 Ts]"),
    key("settle_s", "s", "10", "[0, duration_s)"),
    key("seed", "1", "0", "[0, 2^64), an integer"),
    key(
        "airframe.inertia_kg_m2",
        "kg m^2",
        "[0.03, 0.03, 0.04]",
        "[1e-7, 1000] each",
    ),
    key(
        "airframe.mass_kg",
        "kg",
        "1.4",
        "[0.001, 10000]; hover below the thrust limit",
    ),
    key(
        "airframe.thrust_max_n",
        "N",
        "15",
        "(0, 1e6]; above the hover thrust per rotor",
    ),
    key("airframe.k_s_m", "m", "0.1", "(0, 10]"),
    key("airframe.arm_m", "m", "0.2", "(0, 100]"),
    key("airframe.rotor_height_m", "m", "0.02", "[0, 10]"),
    key(
        "airframe.gravity_m_s2",
        "m/s^2",
        "10",
        "(0, 100]; hover below the thrust limit",
    ),
    key(
        "airframe.ts_s",
        "s",
        "0.02",
        "[1e-4, 1]; the controllers' filters below its Nyquist frequency",
    ),
    key("airframe.layout", "", "\"+\"", "\"+\", \"x\""),
    key("plant.substeps", "1", "5", "[1, 1000], an integer"),
    key("plant.drag", "", "true", "true, false"),
    key("plant.cd", "N s^2/m^2", "0.05", "[0, 10]"),
    key("plant.flapping", "", "false", "true, false"),
    key("plant.flap_angle_deg", "deg", "5", "[0, 90)"),
    key("plant.flap_saturation_m_s", "m/s", "5", "(0, 1000]"),
    key("plant.inertia_scale", "1", "1", "(0, 100]"),
    key("actuators.time_constant_s", "s", "0", "[0, 10]"),
    key(
        "actuators.time_constant_down_s",
        "s",
        "time_constant_s",
        "[0, 10]",
    ),
    key(
        "actuators.rate_limit_n_s",
        "N/s",
        "none (unlimited)",
        "(0, 1e6]",
    ),
    key(
        "actuators.delay_steps",
        "control periods",
        "0",
        "[0, 32], an integer",
    ),
    key("actuators.faults[i].rotor", "1", "required", "1, 2, 3 or 4"),
    key(
        "actuators.faults[i].t_s",
        "s",
        "required",
        "[0, duration_s), in time order; at most 64 faults",
    ),
    key("actuators.faults[i].efficiency", "1", "required", "[0, 1]"),
    key("wind.mean_speed_m_s", "m/s", "0", "[0, 100]"),
    key("wind.mean_dir_deg", "deg", "0", "[-3600, 3600]"),
    key("wind.mean_vertical_m_s", "m/s", "0", "[-50, 50]"),
    key(
        "wind.turbulence.intensity",
        "",
        "none",
        "light, moderate, severe; one of intensity, w20_kt, sigma_m_s + length_m",
    ),
    key("wind.turbulence.w20_kt", "kt", "none", "[0, 200]"),
    key(
        "wind.turbulence.sigma_m_s",
        "m/s",
        "none",
        "[0, 50] each; with length_m",
    ),
    key(
        "wind.turbulence.length_m",
        "m",
        "none",
        "(0, 1e5] each; with sigma_m_s",
    ),
    key("wind.turbulence.altitude_m", "m", "1", "[0, 304.8]"),
    key("wind.turbulence.min_airspeed_m_s", "m/s", "1", "(0, 100]"),
    key(
        "wind.gusts[i].start_s",
        "s",
        "required",
        "[0, duration_s); at most 1000 gusts",
    ),
    key("wind.gusts[i].duration_s", "s", "required", "(0, 1e5]"),
    key(
        "wind.gusts[i].amplitude_m_s",
        "m/s",
        "required",
        "[-100, 100] each",
    ),
    key(
        "events[i].t_s",
        "s",
        "required",
        "[0, duration_s), in time order; at most 10000 events",
    ),
    key(
        "events[i].mass_scale",
        "1",
        "required",
        "(0, 100]; hover below the thrust limit",
    ),
    key("events[i].inertia_scale", "1", "1", "(0, 100]"),
    key(
        "trajectory.path.kind",
        "",
        "required",
        "hover, circle, helix, figure8, rossler",
    ),
    key(
        "trajectory.path.position_m",
        "m",
        "required (hover)",
        "[-1e4, 1e4] each",
    ),
    key(
        "trajectory.path.radius_m",
        "m",
        "required (circle, helix)",
        "(0, 1e4]",
    ),
    key(
        "trajectory.path.half_width_m",
        "m",
        "required (figure8)",
        "(0, 1e4]",
    ),
    key(
        "trajectory.path.period_s",
        "s",
        "required (circle, helix, figure8)",
        "(0, 1e7]",
    ),
    key(
        "trajectory.path.altitude_m",
        "m",
        "required (circle, helix, figure8)",
        "[-1e4, 1e4]",
    ),
    key(
        "trajectory.path.climb_m_s",
        "m/s",
        "required (helix)",
        "[-100, 100]",
    ),
    key(
        "trajectory.path.center_m",
        "m",
        "[0, 0]",
        "[-1e4, 1e4] each",
    ),
    key("trajectory.path.a", "1", "0.2", "[-100, 100]"),
    key("trajectory.path.b", "1", "0.2", "[-100, 100]"),
    key("trajectory.path.c", "1", "5.7", "[-100, 100]"),
    key("trajectory.path.tau_s", "s", "5", "(0, 1e6]"),
    key(
        "trajectory.path.burn_in_steps",
        "1",
        "50000",
        "[0, 1e7], an integer",
    ),
    key(
        "trajectory.path.initial_state",
        "1",
        "[1, 1, 0]",
        "[-1000, 1000] each",
    ),
    key(
        "trajectory.path.scale",
        "m",
        "[0.1, 0.1, 0.05]",
        "[-1000, 1000] each",
    ),
    key(
        "trajectory.path.offset_m",
        "m",
        "[0, 0, 1]",
        "[-1e4, 1e4] each",
    ),
    key("trajectory.yaw.kind", "", "\"hold\"", "hold, ramp"),
    key("trajectory.yaw.yaw_deg", "deg", "0", "[-3600, 3600]"),
    key(
        "trajectory.yaw.rate_deg_s",
        "deg/s",
        "required (ramp)",
        "[-3600, 3600]",
    ),
    key("trajectory.yaw.start_deg", "deg", "0", "[-3600, 3600]"),
    key("trajectory.join_s", "s", "5", "[0, 1e4]"),
    key("initial.offset_m", "m", "[0, 0, 0]", "[-1000, 1000] each"),
    key("initial.yaw_offset_deg", "deg", "0", "[-3600, 3600]"),
    key("sensors.attitude_std_rad", "rad", "0", "[0, 1]"),
    key("sensors.rate_std_rad_s", "rad/s", "0", "[0, 10]"),
    key("sensors.position_std_m", "m", "0", "[0, 10]"),
    key("sensors.velocity_std_m_s", "m/s", "0", "[0, 10]"),
    key("sensors.noise_scale", "1", "1", "[0, 100]"),
    key(
        "sensors.imu.rate_hz",
        "Hz",
        "one sample per RK4 sub-step",
        "(0, inf); a whole number of sub-steps per sample and samples per control period",
    ),
    key(
        "sensors.imu.gyro_noise_deg_s_rthz",
        "deg/s/sqrt(Hz)",
        "0.014",
        "[0, inf)",
    ),
    key(
        "sensors.imu.accel_noise_ug_rthz",
        "ug/sqrt(Hz)",
        "190",
        "[0, inf)",
    ),
    key(
        "sensors.imu.gyro_bias_walk_rad_s2_rthz",
        "rad/s^2/sqrt(Hz)",
        "1.9393e-5",
        "[0, inf)",
    ),
    key(
        "sensors.imu.accel_bias_walk_m_s3_rthz",
        "m/s^3/sqrt(Hz)",
        "0.003",
        "[0, inf)",
    ),
    key("sensors.imu.gyro_bias_deg_s", "deg/s", "1", "[0, inf)"),
    key("sensors.imu.accel_bias_mg", "mg", "20", "[0, inf)"),
    key(
        "sensors.position.rate_hz",
        "Hz",
        "100",
        "(0, inf); a whole number of sub-steps per frame",
    ),
    key("sensors.position.std_m", "m", "0.001", "[0, inf)"),
    key(
        "sensors.position.latency_s",
        "s",
        "0.01",
        "[0, inf); fewer than 64 frames in flight",
    ),
    key("sensors.position.dropout", "1", "0", "[0, 1)"),
    key("sensors.attitude.source", "", "\"imu\"", "imu, mocap"),
    key("sensors.attitude.std_deg", "deg", "0.5", "[0, inf)"),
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
    key(
        "estimator.fusion_rate_hz",
        "Hz",
        "100",
        "(0, the IMU's rate]; kind = \"ekf-horizon\" only",
    ),
    key(
        "controller.name",
        "",
        "\"neural-smc-vehicle\"",
        "a name of `neuroquad_sim::controllers::NAMES`",
    ),
    key("controller.precision", "", "\"f64\"", "f64, f32"),
    key(
        "controller.model.mass_kg",
        "kg",
        "the airframe's",
        "(0, 1e4]; not with mass_scale",
    ),
    key(
        "controller.model.mass_scale",
        "1",
        "1",
        "(0, 100]; not with mass_kg",
    ),
    key(
        "controller.model.inertia_kg_m2",
        "kg m^2",
        "the airframe's",
        "(0, 1e4] each; not with inertia_scale",
    ),
    key(
        "controller.model.inertia_scale",
        "1",
        "1",
        "(0, 100]; not with inertia_kg_m2",
    ),
    key("controller.model.arm_m", "m", "the airframe's", "(0, 100]"),
    key("controller.model.k_s_m", "m", "the airframe's", "(0, 100]"),
    key(
        "controller.model.thrust_max_n",
        "N",
        "the airframe's",
        "(0, 1e5]; above the model's hover thrust",
    ),
    key(
        "controller.model.actuator_time_constant_s",
        "s",
        "actuators.time_constant_s",
        "[0, 10]",
    ),
    key(
        "controller.model.delay_steps",
        "control periods",
        "actuators.delay_steps",
        "[0, 32], an integer",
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
    key("limits.max_tilt_deg", "deg", "90", "(0, 180]"),
    key("limits.max_position_error_m", "m", "20", "(0, 1e6]"),
    key("output.csv", "", "true", "true, false"),
    key("output.figures", "", "true", "true, false"),
    key("output.svg", "", "false", "true, false"),
];
