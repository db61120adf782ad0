//! The `[trajectory.path]` and `[trajectory.yaw]` tables as written: one flat table per kind
//! selector (`kind = "circle"`), every other key optional at this stage. Serde's internally
//! tagged enums buffer the table and lose the path of a field inside it, so a wrong type came
//! out as `trajectory.path`; reading a plain struct keeps it (`trajectory.path.radius_m`), and
//! the conversion to [`PathConfig`] / [`YawConfig`] names a key that is missing or does not
//! belong to the kind in serde's own words (`missing field `x``, `unknown field `x``), which
//! the scenario layer turns into the dotted key.

use super::{
    default_rossler_a, default_rossler_b, default_rossler_burn_in, default_rossler_c,
    default_rossler_initial, default_rossler_offset, default_rossler_scale, default_rossler_tau,
    PathConfig, YawConfig,
};
use serde::Deserialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(super) enum PathKind {
    Hover,
    Circle,
    Helix,
    Figure8,
    Rossler,
}

/// `[trajectory.path]` as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PathTable {
    kind: PathKind,
    position_m: Option<[f64; 3]>,
    radius_m: Option<f64>,
    period_s: Option<f64>,
    altitude_m: Option<f64>,
    center_m: Option<[f64; 2]>,
    climb_m_s: Option<f64>,
    half_width_m: Option<f64>,
    a: Option<f64>,
    b: Option<f64>,
    c: Option<f64>,
    tau_s: Option<f64>,
    burn_in_steps: Option<usize>,
    initial_state: Option<[f64; 3]>,
    scale: Option<[f64; 3]>,
    offset_m: Option<[f64; 3]>,
}

/// Refuse the keys set in `present` that `allowed` does not list, for kind `kind`.
fn only(kind: &str, present: &[(&str, bool)], allowed: &[&str]) -> Result<(), String> {
    for (k, set) in present {
        if *set && !allowed.contains(k) {
            return Err(format!(
                "unknown field `{k}` for kind = \"{kind}\" (its keys: kind, {})",
                allowed.join(", ")
            ));
        }
    }
    Ok(())
}

fn need<T>(kind: &str, key: &str, v: Option<T>) -> Result<T, String> {
    v.ok_or_else(|| format!("missing field `{key}` (required for kind = \"{kind}\")"))
}

impl TryFrom<PathTable> for PathConfig {
    type Error = String;

    fn try_from(t: PathTable) -> Result<PathConfig, String> {
        let present = [
            ("position_m", t.position_m.is_some()),
            ("radius_m", t.radius_m.is_some()),
            ("period_s", t.period_s.is_some()),
            ("altitude_m", t.altitude_m.is_some()),
            ("center_m", t.center_m.is_some()),
            ("climb_m_s", t.climb_m_s.is_some()),
            ("half_width_m", t.half_width_m.is_some()),
            ("a", t.a.is_some()),
            ("b", t.b.is_some()),
            ("c", t.c.is_some()),
            ("tau_s", t.tau_s.is_some()),
            ("burn_in_steps", t.burn_in_steps.is_some()),
            ("initial_state", t.initial_state.is_some()),
            ("scale", t.scale.is_some()),
            ("offset_m", t.offset_m.is_some()),
        ];
        Ok(match t.kind {
            PathKind::Hover => {
                only("hover", &present, &["position_m"])?;
                PathConfig::Hover {
                    position_m: need("hover", "position_m", t.position_m)?,
                }
            }
            PathKind::Circle => {
                let k = "circle";
                only(
                    k,
                    &present,
                    &["radius_m", "period_s", "altitude_m", "center_m"],
                )?;
                PathConfig::Circle {
                    radius_m: need(k, "radius_m", t.radius_m)?,
                    period_s: need(k, "period_s", t.period_s)?,
                    altitude_m: need(k, "altitude_m", t.altitude_m)?,
                    center_m: t.center_m.unwrap_or_default(),
                }
            }
            PathKind::Helix => {
                let k = "helix";
                let keys = [
                    "radius_m",
                    "period_s",
                    "altitude_m",
                    "climb_m_s",
                    "center_m",
                ];
                only(k, &present, &keys)?;
                PathConfig::Helix {
                    radius_m: need(k, "radius_m", t.radius_m)?,
                    period_s: need(k, "period_s", t.period_s)?,
                    altitude_m: need(k, "altitude_m", t.altitude_m)?,
                    climb_m_s: need(k, "climb_m_s", t.climb_m_s)?,
                    center_m: t.center_m.unwrap_or_default(),
                }
            }
            PathKind::Figure8 => {
                let k = "figure8";
                only(
                    k,
                    &present,
                    &["half_width_m", "period_s", "altitude_m", "center_m"],
                )?;
                PathConfig::Figure8 {
                    half_width_m: need(k, "half_width_m", t.half_width_m)?,
                    period_s: need(k, "period_s", t.period_s)?,
                    altitude_m: need(k, "altitude_m", t.altitude_m)?,
                    center_m: t.center_m.unwrap_or_default(),
                }
            }
            PathKind::Rossler => {
                let keys = [
                    "a",
                    "b",
                    "c",
                    "tau_s",
                    "burn_in_steps",
                    "initial_state",
                    "scale",
                    "offset_m",
                ];
                only("rossler", &present, &keys)?;
                PathConfig::Rossler {
                    a: t.a.unwrap_or_else(default_rossler_a),
                    b: t.b.unwrap_or_else(default_rossler_b),
                    c: t.c.unwrap_or_else(default_rossler_c),
                    tau_s: t.tau_s.unwrap_or_else(default_rossler_tau),
                    burn_in_steps: t.burn_in_steps.unwrap_or_else(default_rossler_burn_in),
                    initial_state: t.initial_state.unwrap_or_else(default_rossler_initial),
                    scale: t.scale.unwrap_or_else(default_rossler_scale),
                    offset_m: t.offset_m.unwrap_or_else(default_rossler_offset),
                }
            }
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(super) enum YawKind {
    Hold,
    Ramp,
}

/// `[trajectory.yaw]` as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct YawTable {
    kind: YawKind,
    yaw_deg: Option<f64>,
    rate_deg_s: Option<f64>,
    start_deg: Option<f64>,
}

impl TryFrom<YawTable> for YawConfig {
    type Error = String;

    fn try_from(t: YawTable) -> Result<YawConfig, String> {
        let present = [
            ("yaw_deg", t.yaw_deg.is_some()),
            ("rate_deg_s", t.rate_deg_s.is_some()),
            ("start_deg", t.start_deg.is_some()),
        ];
        Ok(match t.kind {
            YawKind::Hold => {
                only("hold", &present, &["yaw_deg"])?;
                YawConfig::Hold {
                    yaw_deg: t.yaw_deg.unwrap_or(0.0),
                }
            }
            YawKind::Ramp => {
                only("ramp", &present, &["rate_deg_s", "start_deg"])?;
                YawConfig::Ramp {
                    rate_deg_s: need("ramp", "rate_deg_s", t.rate_deg_s)?,
                    start_deg: t.start_deg.unwrap_or(0.0),
                }
            }
        })
    }
}
