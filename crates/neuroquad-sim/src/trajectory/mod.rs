//! Reference trajectories: what the vehicle is asked to fly.
//!
//! A [`Reference`] is built once per run from the `[trajectory]` section of a scenario file
//! ([`TrajectoryConfig`]) and sampled at the control period `Ts`: step `k` is time `t = k Ts`.
//! The controller gets the window `k, k+1, k+2` ([`RefWindow`](neuroquad_core::reference::RefWindow)) because the block laws of eqs. (10)
//! and (17) need the reference one and two steps ahead (`docs/src/design/trajectories.md`). Every
//! sample carries position, velocity and acceleration (inertial frame, z up) and an unwrapped yaw
//! with its rate, so a feed-forward controller can use the derivatives.
//!
//! # Paths
//!
//! * `hover`: hold a position.
//! * `circle`: `x = cx + R cos(wt)`, `y = cy + R sin(wt)`, `z = altitude`, `w = 2 pi / period`
//!   (counter-clockwise seen from above, starting at `(cx + R, cy)`). The paper's `circle_wind`
//!   (Section IV, Fig. 9; `docs/src/design/paper.md`) uses R = 1 m, period 40 s, altitude 1 m.
//! * `helix`: the circle plus `z = altitude + climb t`.
//! * `figure8`: the lemniscate of **Gerono**, `x = cx + a sin(wt)`, `y = cy + (a/2) sin(2wt)`,
//!   `z = altitude`. Chosen over Bernoulli's because it is a plain sum of sines: smooth, with
//!   closed-form derivatives and no singular parametrisation at the crossing.
//! * `rossler`: the chaotic reference of the paper's Section IV (Figs. 6-8;
//!   `docs/src/design/trajectories.md`).
//!   The Rossler system `X' = -Y - Z`, `Y' = X + aY`, `Z' = b + Z(X - c)` (a = b = 0.2, c = 5.7)
//!   is discretised by **explicit Euler** with `h = Ts / tau` per control step (tau = 5 s), so the
//!   reference really is a discrete-time recursion, as in the paper. The burn-in starts from the
//!   fixed state `initial_state` (default `(1, 1, 0)`) and runs `burn_in_steps` (default 50 000,
//!   i.e. 200 time units of the dimensionless system at Ts = 0.02 s, tau = 5 s: the transient
//!   has died out and step 0 lies on the attractor). The scaled position is
//!   `p = offset + scale .* X` (default scale `(0.1, 0.1, 0.05)`, offset `(0, 0, 1)` m), so the
//!   path is about +-1 m across, 1-2.2 m high and slower than 0.7 m/s. Position at step k is
//!   exactly the discrete sequence; velocity and acceleration are the continuous-time derivatives
//!   at the sample, `scale .* f(X_k) / tau` and `scale .* J(X_k) f(X_k) / tau^2` (J the
//!   Jacobian of f). With Euler, `(p_{k+1} - p_k) / Ts` equals the velocity exactly.
//!
//! # Yaw
//!
//! * `hold`: a constant `yaw_deg` (default 0).
//! * `ramp`: `psi = start_deg + rate_deg_s t`. The paper's Rossler run ramps at 5 deg/s, which
//!   winds past 360 deg many times over 1600 s: yaw is kept **unwrapped** (it keeps growing), so
//!   the reference never jumps by 2 pi (`docs/src/design/paper.md`, "The control step").
//!
//! # The smooth join
//!
//! The vehicle starts at rest at a given start point (position and yaw), usually not on the path
//! (a circle's reference is moving at t = 0). For the first `join_s` seconds (default 5 s) the
//! reference is blended from the start onto the path with a quintic smoothstep
//! `s(u) = 10u^3 - 15u^4 + 6u^5`, `u = t / join_s`, whose value, slope and curvature vanish at
//! both ends apart from `s(1) = 1`:
//! `p = p0 + s(t) (p_path(t) - p0)`, velocity and acceleration by the product rule, and the same
//! for yaw. So step 0 is exactly the start with zero velocity and acceleration, and from
//! `t = join_s` on the reference is exactly the path. `join_s = 0` disables the join.
//! The start velocity is ignored (the vehicle is at rest). Yaw: the path's yaw is shifted by the
//! multiple of 360 deg that brings its value at t = 0 within 180 deg of the start yaw, so the
//! join never turns the long way round.
//!
//! # TOML
//!
//! The section is `[trajectory]` with the sub-tables `[trajectory.path]` and
//! `[trajectory.yaw]`; `kind` selects the variant. Unknown keys and kinds are errors.
//!
//! ```toml
//! [trajectory]
//! join_s = 5.0                 # optional, default 5 s; 0 = no join
//!
//! [trajectory.path]
//! kind = "hover"
//! position_m = [0.0, 0.0, 1.0]
//!
//! # or
//! [trajectory.path]
//! kind = "circle"
//! radius_m = 1.0
//! period_s = 40.0
//! altitude_m = 1.0
//! center_m = [0.0, 0.0]        # optional, default [0, 0]
//!
//! # or
//! [trajectory.path]
//! kind = "helix"
//! radius_m = 1.0
//! period_s = 40.0
//! altitude_m = 1.0
//! climb_m_s = 0.02
//! center_m = [0.0, 0.0]        # optional
//!
//! # or
//! [trajectory.path]
//! kind = "figure8"
//! half_width_m = 1.0           # a: x spans +-a, y spans +-a/2
//! period_s = 40.0
//! altitude_m = 1.0
//! center_m = [0.0, 0.0]        # optional
//!
//! # or (every key optional; the values shown are the defaults = the paper's)
//! [trajectory.path]
//! kind = "rossler"
//! a = 0.2
//! b = 0.2
//! c = 5.7
//! tau_s = 5.0
//! burn_in_steps = 50000
//! initial_state = [1.0, 1.0, 0.0]
//! scale = [0.1, 0.1, 0.05]
//! offset_m = [0.0, 0.0, 1.0]
//!
//! [trajectory.yaw]             # optional, default kind = "hold", yaw_deg = 0
//! kind = "ramp"
//! rate_deg_s = 5.0
//! start_deg = 0.0              # optional
//! # or: kind = "hold", yaw_deg = 30.0
//! ```
//!
//! Every key's range is its row in [`crate::scenario::KEYS`], which validation checks.
//!
//! Validation errors name the field relative to the `[trajectory]` section (`path.radius_m`,
//! `yaw.rate_deg_s`, `join_s`); the scenario layer prefixes `trajectory.` with
//! [`ConfigError::within`].

use crate::error::ConfigError;
use crate::scenario::keys;
use nalgebra::Vector3;
use neuroquad_core::reference::RefPoint;
use serde::Deserialize;

mod reference;
mod table;
use reference::{analytic, RosslerGen};
pub use reference::{RefCursor, Reference};

/// Which path the reference follows (the `[trajectory.path]` table). Read through a flat table
/// (`table`) rather than serde's internally tagged enums, which lose the path of a field
/// inside them: an error names `trajectory.path.radius_m`, not `trajectory.path`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "table::PathTable")]
pub enum PathConfig {
    /// Hold a fixed position.
    Hover {
        /// Position held, m (x, y, z; z up).
        position_m: [f64; 3],
    },
    /// A horizontal circle at constant speed `2 pi R / T`.
    Circle {
        /// Radius, m.
        radius_m: f64,
        /// Time for one lap, s.
        period_s: f64,
        /// Height, m.
        altitude_m: f64,
        /// Centre (x, y), m; default the origin.
        center_m: [f64; 2],
    },
    /// A circle climbing at a constant rate.
    Helix {
        /// Radius, m.
        radius_m: f64,
        /// Time for one lap, s.
        period_s: f64,
        /// Height at t = 0, m.
        altitude_m: f64,
        /// Climb rate, m/s (negative descends).
        climb_m_s: f64,
        /// Centre (x, y), m; default the origin.
        center_m: [f64; 2],
    },
    /// Lemniscate of Gerono: `x = a sin(wt)`, `y = (a/2) sin(2wt)`.
    Figure8 {
        /// `a`: the x half-span, m (y spans `+-a/2`).
        half_width_m: f64,
        /// Time for one full figure eight, s.
        period_s: f64,
        /// Height, m.
        altitude_m: f64,
        /// Centre (x, y), m; default the origin.
        center_m: [f64; 2],
    },
    /// The paper's chaotic reference: the Rossler system, explicit Euler with `h = Ts / tau`.
    Rossler {
        /// Rossler `a` (default 0.2).
        a: f64,
        /// Rossler `b` (default 0.2).
        b: f64,
        /// Rossler `c` (default 5.7).
        c: f64,
        /// Time scale, s: one unit of the dimensionless system lasts `tau` seconds (default 5).
        tau_s: f64,
        /// Euler steps (of `h = Ts / tau`) run before step 0 so the start is on the attractor
        /// (default 50 000).
        burn_in_steps: usize,
        /// State `(X, Y, Z)` the burn-in starts from (default `(1, 1, 0)`).
        initial_state: [f64; 3],
        /// Metres per unit of `X, Y, Z` (default `(0.1, 0.1, 0.05)`).
        scale: [f64; 3],
        /// Offset added after scaling, m (default `(0, 0, 1)`).
        offset_m: [f64; 3],
    },
}

fn default_rossler_a() -> f64 {
    0.2
}
fn default_rossler_b() -> f64 {
    0.2
}
fn default_rossler_c() -> f64 {
    5.7
}
fn default_rossler_tau() -> f64 {
    5.0
}
fn default_rossler_burn_in() -> usize {
    50_000
}
fn default_rossler_initial() -> [f64; 3] {
    [1.0, 1.0, 0.0]
}
fn default_rossler_scale() -> [f64; 3] {
    [0.1, 0.1, 0.05]
}
fn default_rossler_offset() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

impl PathConfig {
    /// The paper's Rossler reference with every default (Section IV).
    pub fn paper_rossler() -> Self {
        PathConfig::Rossler {
            a: default_rossler_a(),
            b: default_rossler_b(),
            c: default_rossler_c(),
            tau_s: default_rossler_tau(),
            burn_in_steps: default_rossler_burn_in(),
            initial_state: default_rossler_initial(),
            scale: default_rossler_scale(),
            offset_m: default_rossler_offset(),
        }
    }

    /// The paper's `circle_wind` path: 1 m radius, 40 s period, 1 m altitude, centred at the origin.
    pub fn paper_circle() -> Self {
        PathConfig::Circle {
            radius_m: 1.0,
            period_s: 40.0,
            altitude_m: 1.0,
            center_m: [0.0, 0.0],
        }
    }

    /// The time after which the path repeats its positions, s: a circle's or helix's lap
    /// (the helix climbs, its horizontal path repeats), a figure eight's period. `None` for
    /// paths that do not repeat (hover, Rossler). Per-lap metrics use it.
    pub fn period_s(&self) -> Option<f64> {
        match self {
            PathConfig::Circle { period_s, .. }
            | PathConfig::Helix { period_s, .. }
            | PathConfig::Figure8 { period_s, .. } => Some(*period_s),
            PathConfig::Hover { .. } | PathConfig::Rossler { .. } => None,
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        // Every key against its range in `scenario::KEYS`, named relative to `[trajectory]`.
        let num = |k: &str, v: f64| keys::check("trajectory", k, v);
        let nums = |k: &str, v: &[f64]| keys::check_each("trajectory", k, v);
        match self {
            PathConfig::Hover { position_m } => nums("path.position_m", position_m),
            PathConfig::Circle {
                radius_m,
                period_s,
                altitude_m,
                center_m,
            } => {
                num("path.radius_m", *radius_m)?;
                num("path.period_s", *period_s)?;
                num("path.altitude_m", *altitude_m)?;
                nums("path.center_m", center_m)
            }
            PathConfig::Helix {
                radius_m,
                period_s,
                altitude_m,
                climb_m_s,
                center_m,
            } => {
                num("path.radius_m", *radius_m)?;
                num("path.period_s", *period_s)?;
                num("path.altitude_m", *altitude_m)?;
                num("path.climb_m_s", *climb_m_s)?;
                nums("path.center_m", center_m)
            }
            PathConfig::Figure8 {
                half_width_m,
                period_s,
                altitude_m,
                center_m,
            } => {
                num("path.half_width_m", *half_width_m)?;
                num("path.period_s", *period_s)?;
                num("path.altitude_m", *altitude_m)?;
                nums("path.center_m", center_m)
            }
            PathConfig::Rossler {
                a,
                b,
                c,
                tau_s,
                burn_in_steps,
                initial_state,
                scale,
                offset_m,
            } => {
                num("path.a", *a)?;
                num("path.b", *b)?;
                num("path.c", *c)?;
                num("path.tau_s", *tau_s)?;
                // The burn-in is a loop run before the first step (and by every start_point).
                keys::check_whole("trajectory", "path.burn_in_steps", *burn_in_steps)?;
                nums("path.initial_state", initial_state)?;
                nums("path.scale", scale)?;
                nums("path.offset_m", offset_m)
            }
        }
    }
}

/// Most Euler steps of the Rossler burn-in (200 times the default; about 0.1 s of work).
pub const MAX_BURN_IN_STEPS: usize = 10_000_000;

/// How the yaw reference moves (the `[trajectory.yaw]` table; read like [`PathConfig`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "table::YawTable")]
pub enum YawConfig {
    /// Constant heading.
    Hold {
        /// Heading, deg (default 0).
        yaw_deg: f64,
    },
    /// Constant yaw rate; the reference is unwrapped (grows past 360 deg).
    Ramp {
        /// Yaw rate, deg/s (the paper's Rossler run: 5).
        rate_deg_s: f64,
        /// Heading at t = 0, deg (default 0).
        start_deg: f64,
    },
}

impl Default for YawConfig {
    fn default() -> Self {
        YawConfig::Hold { yaw_deg: 0.0 }
    }
}

impl YawConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        match self {
            YawConfig::Hold { yaw_deg } => {
                keys::check("trajectory", "yaw.yaw_deg", *yaw_deg).map(|_| ())
            }
            YawConfig::Ramp {
                rate_deg_s,
                start_deg,
            } => {
                keys::check("trajectory", "yaw.rate_deg_s", *rate_deg_s)?;
                keys::check("trajectory", "yaw.start_deg", *start_deg).map(|_| ())
            }
        }
    }

    /// Yaw (rad) and yaw rate (rad/s) at time `t`.
    fn at(&self, t: f64) -> (f64, f64) {
        match self {
            YawConfig::Hold { yaw_deg } => (yaw_deg.to_radians(), 0.0),
            YawConfig::Ramp {
                rate_deg_s,
                start_deg,
            } => {
                let rate = rate_deg_s.to_radians();
                (start_deg.to_radians() + rate * t, rate)
            }
        }
    }
}

/// Shortest join other than none, s: below it the join's curvature (`1 / join_s^2`) is not a
/// finite number.
pub const MIN_JOIN_S: f64 = 1e-3;

fn default_join_s() -> f64 {
    5.0
}

/// The `[trajectory]` section of a scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryConfig {
    /// The path (`[trajectory.path]`, `kind = "hover" | "circle" | "helix" | "figure8" | "rossler"`).
    pub path: PathConfig,
    /// The yaw reference (`[trajectory.yaw]`); default: hold 0 deg.
    #[serde(default)]
    pub yaw: YawConfig,
    /// Duration of the smooth join from the start point onto the path, s (default 5; 0 = none).
    #[serde(default = "default_join_s")]
    pub join_s: f64,
}

impl TrajectoryConfig {
    /// The paper's `rossler` reference: Rossler path, 5 deg/s yaw ramp, default join.
    pub fn paper_rossler() -> Self {
        TrajectoryConfig {
            path: PathConfig::paper_rossler(),
            yaw: YawConfig::Ramp {
                rate_deg_s: 5.0,
                start_deg: 0.0,
            },
            join_s: default_join_s(),
        }
    }

    /// The paper's `circle_wind` reference: 1 m circle, 40 s lap, 1 m up, yaw held at 0, default join.
    pub fn paper_circle() -> Self {
        TrajectoryConfig {
            path: PathConfig::paper_circle(),
            yaw: YawConfig::default(),
            join_s: default_join_s(),
        }
    }

    /// Check every field; errors name the field relative to `[trajectory]` (e.g. `path.radius_m`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.path.validate()?;
        self.yaw.validate()?;
        keys::check("trajectory", "join_s", self.join_s)?;
        if self.join_s > 0.0 && self.join_s < MIN_JOIN_S {
            // The join's curvature scales as 1 / join_s^2, which overflows long before zero.
            return Err(ConfigError::new(
                "join_s",
                format!(
                    "must be 0 (no join) or at least {MIN_JOIN_S} s (got {})",
                    self.join_s
                ),
            ));
        }
        Ok(())
    }

    /// Position (and yaw) of the path at t = 0, before any join: where a vehicle starts by
    /// default. Velocity and acceleration are zero (the vehicle is at rest). `ts` matters only for
    /// the Rossler path, whose burn-in runs in Euler steps of `ts / tau`. Never panics; an invalid
    /// configuration may give non-finite numbers (call [`TrajectoryConfig::validate`] first).
    pub fn start_point(&self, ts: f64) -> RefPoint {
        let pos = match &self.path {
            PathConfig::Rossler { .. } => {
                let r = RosslerGen::new(&self.path, ts);
                r.map(|g| g.position())
                    .unwrap_or_else(|| Vector3::repeat(f64::NAN))
            }
            p => analytic(p, 0.0).0,
        };
        RefPoint::hold(pos, self.yaw.at(0.0).0)
    }
}
