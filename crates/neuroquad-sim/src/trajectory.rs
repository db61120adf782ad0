//! STUB (replaced by feat/traj): hover and circle only.
#![allow(missing_docs)]
use crate::error::ConfigError;
use nalgebra::Vector3;
use neuroquad_core::reference::{RefPoint, RefWindow};
use serde::Deserialize;

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PathConfig {
    Hover {
        position_m: [f64; 3],
    },
    Circle {
        radius_m: f64,
        period_s: f64,
        altitude_m: f64,
    },
    Rossler {},
}
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum YawConfig {
    #[default]
    Hold0,
    Ramp {
        rate_deg_s: f64,
    },
}
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryConfig {
    pub path: PathConfig,
    #[serde(default)]
    pub yaw: YawConfig,
    #[serde(default)]
    pub join_s: f64,
}
impl TrajectoryConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        Ok(())
    }
    pub fn start_point(&self, ts: f64) -> RefPoint {
        self.at(0.0 * ts)
    }
    fn at(&self, t: f64) -> RefPoint {
        let yaw = match self.yaw {
            YawConfig::Ramp { rate_deg_s } => rate_deg_s.to_radians() * t,
            _ => 0.0,
        };
        match self.path {
            PathConfig::Hover { position_m } => RefPoint::hold(Vector3::from(position_m), yaw),
            PathConfig::Circle {
                radius_m,
                period_s,
                altitude_m,
            } => {
                let w = 2.0 * std::f64::consts::PI / period_s;
                RefPoint {
                    pos: Vector3::new(
                        radius_m * (w * t).cos(),
                        radius_m * (w * t).sin(),
                        altitude_m,
                    ),
                    vel: Vector3::new(
                        -radius_m * w * (w * t).sin(),
                        radius_m * w * (w * t).cos(),
                        0.0,
                    ),
                    acc: Vector3::new(
                        -radius_m * w * w * (w * t).cos(),
                        -radius_m * w * w * (w * t).sin(),
                        0.0,
                    ),
                    yaw,
                    yaw_rate: 0.0,
                }
            }
            PathConfig::Rossler {} => RefPoint::hold(Vector3::new(0.0, 0.0, 1.0), yaw),
        }
    }
}
#[derive(Debug, Clone)]
pub struct Reference {
    table: Vec<RefPoint>,
}
impl Reference {
    pub fn new(
        cfg: &TrajectoryConfig,
        ts: f64,
        steps: usize,
        _start: &RefPoint,
    ) -> Result<Reference, ConfigError> {
        Ok(Reference {
            table: (0..steps + 3).map(|k| cfg.at(k as f64 * ts)).collect(),
        })
    }
    pub fn point(&self, k: usize) -> RefPoint {
        self.table[k.min(self.table.len() - 1)]
    }
    pub fn window(&self, k: usize) -> RefWindow {
        RefWindow {
            points: [self.point(k), self.point(k + 1), self.point(k + 2)],
        }
    }
    pub fn len(&self) -> usize {
        self.table.len()
    }
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }
    pub fn peak_speed(&self) -> f64 {
        0.0
    }
    pub fn peak_accel(&self) -> f64 {
        0.0
    }
    pub fn peak_vertical_accel(&self) -> f64 {
        0.0
    }
}
