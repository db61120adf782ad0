//! Wind seen by the truth plant: a mean wind, Dryden turbulence and discrete 1-cosine gusts.
//!
//! Everything here is in the **inertial** frame (x, y horizontal, z up); the plant rotates the
//! total into body axes and forms the air-relative velocity used by drag and blade flapping
//! (`docs/src/design/wind.md`, `docs/src/design/plant.md`).
//!
//! # Mean wind
//! A horizontal speed `mean_speed_m_s` blowing **toward** `mean_dir_deg` (degrees from +x toward
//! +y, so 90 deg blows toward +y) plus an optional vertical component (`mean_vertical_m_s`, +z is
//! up).
//!
//! # Turbulence
//! The Dryden model of MIL-F-8785C (section 3.7.2), low-altitude form, with the formulas in feet
//! as the standard gives them:
//!
//! ```text
//! h   = max(altitude, 10 ft)
//! L_w = h,              L_u = L_v = h / (0.177 + 0.000823 h)^1.2
//! s_w = 0.1 W20,        s_u = s_v = s_w / (0.177 + 0.000823 h)^0.4
//! W20 = 15 / 30 / 45 kt for light / moderate / severe
//! H_u(s) = s_u sqrt(2 L_u / (pi V)) / (1 + (L_u/V) s)
//! H_v(s) = s_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v/V) s) / (1 + (L_v/V) s)^2   (w alike)
//! ```
//!
//! and converted to SI on output. The low-altitude form is only defined up to 1000 ft, so higher
//! altitudes are rejected rather than silently extrapolated. The spatial spectra become temporal
//! ones through the airspeed `V = max(|V_air|, V_min)`; `V_min` (default
//! [`DEFAULT_MIN_AIRSPEED_M_S`] = 1 m/s) keeps a hovering vehicle from freezing the filters.
//!
//! **Axes.** The longitudinal component `u` lies along the horizontal mean-wind direction
//! `mean_dir_deg` (along inertial +x for the default direction 0), the lateral component `v` is
//! horizontal and 90 deg to its left (`e_u x e_v = +z`), and `w` is vertical (+z). The direction
//! angle is used even when the mean speed is zero, so a sweep over speed does not flip the axes
//! at zero.
//!
//! **Discretisation.** The filters are discretised exactly, not by forward Euler, so the output
//! standard deviation is the requested sigma whatever the step and however the airspeed changes
//! between steps. The filter states are kept in coordinates whose stationary covariance does
//! not depend on `V` or `L`:
//! - `u`: a unit-variance AR(1), `x+ = a x + sqrt(1 - a^2) n`, `a = exp(-V dt / L_u)`.
//! - `v`, `w`: the repeated-pole pair `x2' = -p x2 + sqrt(2p) n`, `x1' = -p x1 + p x2`
//!   (`p = V / L`), output `((1 - sqrt 3) x1 + sqrt 3 x2) / sqrt 2`, which has exactly the Dryden
//!   shape `(1 + sqrt(3) s/p) / (1 + s/p)^2`, unit variance and the autocorrelation
//!   `(1 - tau V / (2 L)) exp(-tau V / L)`. Its stationary covariance is
//!   `P = [[1/2, 1/2], [1/2, 1]]` for every `p`; the transition matrix is
//!   `exp(A dt) = e^-k [[1, k], [0, 1]]` with `k = V dt / L`, and the discrete noise covariance
//!   `Qd = P - Phi P Phi^T = 2 int_0^k e^-2s [[s^2, s], [s, 1]] ds`, in closed form (a power
//!   series for small `k`, where the closed form cancels), factored by a 2x2 Cholesky.
//!
//! The states start drawn from the stationary distribution, so there is no start-up transient.
//! The Dryden gains `sqrt(2L/(pi V))`, `sqrt(L/(pi V))` only fix the variance for a given white
//! noise density; here the variance is imposed directly, which is what the standard specifies.
//! Coefficients are cached and recomputed only when `dt` or `V` change. Every step draws five
//! standard normals from a `ChaCha8Rng` seeded with the run seed, whatever the sigmas, so a run
//! is reproducible bit for bit and sweeping an intensity does not reshuffle the random stream.
//!
//! # Gusts
//! Discrete gusts use the 1-cosine shape of MIL-F-8785C (section 3.7.3), as a gust that rises
//! and falls back: `v(t) = A/2 (1 - cos(2 pi (t - t0) / d))` for `t0 <= t <= t0 + d`, zero
//! otherwise, with an inertial amplitude vector `A` reached at `t0 + d/2`. Overlapping gusts add.
//!
//! Validation errors name their field relative to the wind section (`mean_speed_m_s`,
//! `turbulence.w20_kt`, `gusts[1].duration_s`); the scenario code prefixes the section with
//! [`ConfigError::within`].

use nalgebra::Vector3;
use serde::Deserialize;

use crate::error::{count, ConfigError};
use crate::scenario::keys;

/// Most discrete gusts in one scenario.
pub const MAX_GUSTS: usize = 1000;

mod dryden;
use dryden::Dryden;

/// One foot in metres (exact).
const FT: f64 = 0.3048;
/// One knot in m/s (exact: 1852 m per hour).
const KT: f64 = 1852.0 / 3600.0;
/// The low-altitude formulas are clamped below this altitude, ft.
const MIN_ALTITUDE_FT: f64 = 10.0;
/// The low-altitude form of MIL-F-8785C is defined up to 1000 ft (`turbulence.altitude_m`'s
/// upper end), m.
pub const MAX_ALTITUDE_M: f64 = 1000.0 * FT;
/// Altitude used when `altitude_m` is not given, m (clamped to 10 ft).
pub const DEFAULT_ALTITUDE_M: f64 = 1.0;
/// Airspeed floor used when `min_airspeed_m_s` is not given, m/s. At hover the true airspeed is
/// near zero and the frozen-turbulence time scale L/V would go to infinity; 1 m/s keeps the
/// correlation time finite (about 23 s for `L_u` at 10 ft) without making hover gusts fast.
pub const DEFAULT_MIN_AIRSPEED_M_S: f64 = 1.0;

/// The wind section of a scenario. All fields are optional; the default is calm air.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindConfig {
    /// Horizontal mean wind speed, m/s (not negative; reverse the direction instead).
    #[serde(default)]
    pub mean_speed_m_s: f64,
    /// Direction the wind blows TOWARD, degrees from +x toward +y (90 blows toward +y).
    #[serde(default)]
    pub mean_dir_deg: f64,
    /// Vertical mean wind, m/s, positive up.
    #[serde(default)]
    pub mean_vertical_m_s: f64,
    /// Dryden turbulence; `None` for none.
    #[serde(default)]
    pub turbulence: Option<TurbulenceConfig>,
    /// Discrete 1-cosine gusts.
    #[serde(default)]
    pub gusts: Vec<GustConfig>,
}

/// Dryden turbulence settings. Give the intensity in exactly one way: `intensity`, or
/// `w20_kt`, or both `sigma_m_s` and `length_m`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceConfig {
    /// Named MIL-F-8785C intensity (W20 = 15 / 30 / 45 kt).
    pub intensity: Option<Intensity>,
    /// Wind speed at 20 ft, knots; the numeric, sweepable form of `intensity`.
    pub w20_kt: Option<f64>,
    /// Standard deviations `[u, v, w]`, m/s, bypassing the MIL-F-8785C formulas
    /// (requires `length_m`).
    pub sigma_m_s: Option<[f64; 3]>,
    /// Scale lengths `[u, v, w]`, m (requires `sigma_m_s`).
    pub length_m: Option<[f64; 3]>,
    /// Altitude used by the low-altitude formulas, m (default 1 m, clamped to 10 ft; at most
    /// 1000 ft). Only meaningful with `intensity` or `w20_kt`.
    pub altitude_m: Option<f64>,
    /// Airspeed floor `V_min` of `V = max(|V_air|, V_min)`, m/s
    /// (default [`DEFAULT_MIN_AIRSPEED_M_S`]).
    pub min_airspeed_m_s: Option<f64>,
}

/// Named turbulence intensity of MIL-F-8785C.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Intensity {
    /// W20 = 15 kt.
    Light,
    /// W20 = 30 kt.
    Moderate,
    /// W20 = 45 kt.
    Severe,
}

impl Intensity {
    /// Wind speed at 20 ft that defines the intensity, knots.
    pub fn w20_kt(self) -> f64 {
        match self {
            Intensity::Light => 15.0,
            Intensity::Moderate => 30.0,
            Intensity::Severe => 45.0,
        }
    }
}

/// One discrete 1-cosine gust: `A/2 (1 - cos(2 pi (t - start_s) / duration_s))` during
/// `[start_s, start_s + duration_s]`, zero otherwise.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustConfig {
    /// Time the gust begins, s (not negative).
    pub start_s: f64,
    /// Time from start to end of the gust, s (positive); the peak is at half of it.
    pub duration_s: f64,
    /// Peak gust velocity, inertial `[x, y, z]`, m/s.
    pub amplitude_m_s: [f64; 3],
}

impl WindConfig {
    /// Check every field; the error names the field relative to the wind section.
    pub fn validate(&self) -> Result<(), ConfigError> {
        // The ranges are `scenario::KEYS`' rows; a gust's start before the end of the run is the
        // scenario's check, which knows the duration.
        let check = |key: &str, v: f64| keys::check("wind", key, v);
        check("mean_speed_m_s", self.mean_speed_m_s)?;
        check("mean_dir_deg", self.mean_dir_deg)?;
        check("mean_vertical_m_s", self.mean_vertical_m_s)?;
        if let Some(t) = &self.turbulence {
            t.resolve()?;
        }
        // Every gust is evaluated at every RK4 sub-step: their number is bounded.
        count("gusts", self.gusts.len(), 0, MAX_GUSTS)?;
        for (i, g) in self.gusts.iter().enumerate() {
            check(&format!("gusts[{i}].start_s"), g.start_s)?;
            check(&format!("gusts[{i}].duration_s"), g.duration_s)?;
            keys::check_each(
                "wind",
                &format!("gusts[{i}].amplitude_m_s"),
                &g.amplitude_m_s,
            )?;
        }
        Ok(())
    }

    /// True when the wind is zero at all times: no mean, no turbulence with a non-zero sigma,
    /// no gust with a non-zero amplitude. An invalid turbulence section counts as not calm.
    pub fn is_calm(&self) -> bool {
        let no_mean = self.mean_speed_m_s == 0.0 && self.mean_vertical_m_s == 0.0;
        let no_turb = match &self.turbulence {
            None => true,
            Some(t) => matches!(t.resolve(), Ok((s, _)) if s.iter().all(|&x| x == 0.0)),
        };
        let no_gust = self
            .gusts
            .iter()
            .all(|g| g.amplitude_m_s.iter().all(|&a| a == 0.0));
        no_mean && no_turb && no_gust
    }
}

impl TurbulenceConfig {
    /// The SI sigmas `[u, v, w]` (m/s) and scale lengths `[u, v, w]` (m) this resolves to.
    /// Also validates every turbulence field (errors are named `turbulence.<field>`).
    pub fn resolve(&self) -> Result<([f64; 3], [f64; 3]), ConfigError> {
        self.min_airspeed()?;
        let explicit = self.sigma_m_s.is_some() || self.length_m.is_some();
        let given: Vec<&str> = [
            (self.intensity.is_some(), "intensity"),
            (self.w20_kt.is_some(), "w20_kt"),
            (
                explicit,
                if self.sigma_m_s.is_some() {
                    "sigma_m_s"
                } else {
                    "length_m"
                },
            ),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, name)| *name)
        .collect();
        if let [first, second, ..] = given.as_slice() {
            return Err(ConfigError::new(
                format!("turbulence.{second}"),
                format!(
                    "conflicts with `{first}`: give exactly one of `intensity`, `w20_kt`, or `sigma_m_s` + `length_m`"
                ),
            ));
        }

        if explicit {
            if self.altitude_m.is_some() {
                return Err(ConfigError::new(
                    "turbulence.altitude_m",
                    "only used by the MIL-F-8785C formulas (`intensity` or `w20_kt`); it would be ignored with `sigma_m_s` + `length_m`",
                ));
            }
            let (Some(sigma), Some(length)) = (self.sigma_m_s, self.length_m) else {
                let (missing, other) = if self.sigma_m_s.is_none() {
                    ("sigma_m_s", "length_m")
                } else {
                    ("length_m", "sigma_m_s")
                };
                return Err(ConfigError::new(
                    format!("turbulence.{missing}"),
                    format!("required together with `{other}`"),
                ));
            };
            for i in 0..3 {
                keys::check("wind", &format!("turbulence.sigma_m_s[{i}]"), sigma[i])?;
                keys::check("wind", &format!("turbulence.length_m[{i}]"), length[i])?;
            }
            return Ok((sigma, length));
        }

        let w20_kt = if let Some(i) = self.intensity {
            i.w20_kt()
        } else if let Some(w) = self.w20_kt {
            keys::check("wind", "turbulence.w20_kt", w)?
        } else {
            return Err(ConfigError::new(
                "turbulence",
                "no intensity given: set one of `intensity`, `w20_kt`, or both `sigma_m_s` and `length_m`",
            ));
        };
        // The MIL-F-8785C low-altitude form is defined up to 1000 ft, the key's upper end.
        let alt_m = keys::check(
            "wind",
            "turbulence.altitude_m",
            self.altitude_m.unwrap_or(DEFAULT_ALTITUDE_M),
        )?;
        Ok(mil_f_8785c_low_altitude(w20_kt, alt_m))
    }

    /// The validated airspeed floor, m/s.
    fn min_airspeed(&self) -> Result<f64, ConfigError> {
        keys::check(
            "wind",
            "turbulence.min_airspeed_m_s",
            self.min_airspeed_m_s.unwrap_or(DEFAULT_MIN_AIRSPEED_M_S),
        )
    }
}

/// MIL-F-8785C low-altitude sigmas and scale lengths, SI in and out, computed in feet and knots
/// as the standard defines them.
fn mil_f_8785c_low_altitude(w20_kt: f64, altitude_m: f64) -> ([f64; 3], [f64; 3]) {
    let h = (altitude_m / FT).max(MIN_ALTITUDE_FT);
    let base = 0.177 + 0.000823 * h;
    let l_w_ft = h;
    let l_uv_ft = h / base.powf(1.2);
    let s_w_kt = 0.1 * w20_kt;
    let s_uv_kt = s_w_kt / base.powf(0.4);
    (
        [s_uv_kt * KT, s_uv_kt * KT, s_w_kt * KT],
        [l_uv_ft * FT, l_uv_ft * FT, l_w_ft * FT],
    )
}

/// One gust with its angular rate precomputed.
#[derive(Debug, Clone, PartialEq)]
struct Gust {
    start: f64,
    end: f64,
    omega: f64,
    half_amp: Vector3<f64>,
}

impl Gust {
    fn at(&self, t: f64) -> Vector3<f64> {
        if t >= self.start && t <= self.end {
            self.half_amp * (1.0 - (self.omega * (t - self.start)).cos())
        } else {
            Vector3::zeros()
        }
    }
}

/// The wind of one run: mean + Dryden turbulence + gusts, inertial frame. See the module docs
/// for the model, the axis convention and the discretisation.
#[derive(Debug, Clone)]
pub struct Wind {
    mean: Vector3<f64>,
    /// Horizontal unit vectors of the longitudinal (u) and lateral (v) turbulence axes.
    e_u: Vector3<f64>,
    e_v: Vector3<f64>,
    dryden: Option<Dryden>,
    gusts: Vec<Gust>,
    /// `mean + turbulence()`, the part that holds between the turbulence's steps: every RK4
    /// sub-step samples the wind, and only the gusts change within a period.
    steady: Vector3<f64>,
}

impl Wind {
    /// Build the wind of a run from its (validated here) configuration and the run seed.
    pub fn new(cfg: &WindConfig, seed: u64) -> Result<Wind, ConfigError> {
        cfg.validate()?;
        let (s, c) = cfg.mean_dir_deg.to_radians().sin_cos();
        let e_u = Vector3::new(c, s, 0.0);
        let e_v = Vector3::new(-s, c, 0.0);
        let mean = e_u * cfg.mean_speed_m_s + Vector3::z() * cfg.mean_vertical_m_s;
        let dryden = match &cfg.turbulence {
            None => None,
            Some(t) => {
                let (sigma, length) = t.resolve()?;
                Some(Dryden::new(sigma, length, t.min_airspeed()?, seed))
            }
        };
        let gusts = cfg
            .gusts
            .iter()
            .map(|g| Gust {
                start: g.start_s,
                end: g.start_s + g.duration_s,
                omega: 2.0 * std::f64::consts::PI / g.duration_s,
                half_amp: Vector3::from(g.amplitude_m_s) * 0.5,
            })
            .collect();
        let mut wind = Wind {
            mean,
            e_u,
            e_v,
            dryden,
            gusts,
            steady: mean,
        };
        wind.settle();
        Ok(wind)
    }

    /// Recompute the steady part after the turbulence moved.
    fn settle(&mut self) {
        self.steady = self.mean + self.turbulence();
    }

    /// Restart the turbulence from the stationary draw of `seed`, as [`Wind::new`] with that
    /// seed would (mean wind and gusts are deterministic and stay as they are).
    pub fn reseed(&mut self, seed: u64) {
        if let Some(d) = &mut self.dryden {
            *d = Dryden::new(d.sigma, d.length, d.v_min, seed);
        }
        self.settle();
    }

    /// No wind at all.
    pub fn calm() -> Wind {
        Wind {
            mean: Vector3::zeros(),
            e_u: Vector3::x(),
            e_v: Vector3::y(),
            dryden: None,
            gusts: Vec::new(),
            steady: Vector3::zeros(),
        }
    }

    /// Advance the turbulence filters by `dt` seconds at the given airspeed (m/s; its sign is
    /// ignored and it is floored at the configured minimum). Does not allocate; the
    /// discretisation is recomputed only when `dt` or the floored airspeed change. A step that
    /// is not a finite positive number leaves the state unchanged.
    pub fn advance(&mut self, dt: f64, airspeed: f64) {
        if let Some(d) = &mut self.dryden {
            d.advance(dt, airspeed);
            self.settle();
        }
    }

    /// Whether [`Wind::velocity`] is the same at every instant until the turbulence next
    /// advances (no gusts): a period's sub-steps may then sample it once.
    pub(crate) fn is_held(&self) -> bool {
        self.gusts.is_empty()
    }

    /// Inertial wind at time `t` (s): mean + current turbulence + gusts(t), m/s.
    pub fn velocity(&self, t: f64) -> Vector3<f64> {
        let mut v = self.steady;
        for g in &self.gusts {
            v += g.at(t);
        }
        v
    }

    /// The mean wind, inertial, m/s.
    pub fn mean(&self) -> Vector3<f64> {
        self.mean
    }

    /// The current turbulence part, inertial, m/s (zero without turbulence).
    pub fn turbulence(&self) -> Vector3<f64> {
        match &self.dryden {
            None => Vector3::zeros(),
            Some(d) => {
                let [u, v, w] = d.components();
                self.e_u * u + self.e_v * v + Vector3::z() * w
            }
        }
    }

    /// Turbulence standard deviations `[u, v, w]`, m/s (zero without turbulence).
    pub fn sigma(&self) -> [f64; 3] {
        self.dryden.as_ref().map_or([0.0; 3], |d| d.sigma)
    }

    /// Turbulence scale lengths `[u, v, w]`, m (zero without turbulence).
    pub fn length(&self) -> [f64; 3] {
        self.dryden.as_ref().map_or([0.0; 3], |d| d.length)
    }
}
