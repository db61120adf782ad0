//! STUB (replaced by feat/wind): mean wind only.
#![allow(missing_docs)]
use crate::error::ConfigError;
use nalgebra::Vector3;
use serde::Deserialize;

#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindConfig {
    #[serde(default)]
    pub mean_speed_m_s: f64,
    #[serde(default)]
    pub mean_dir_deg: f64,
    #[serde(default)]
    pub mean_vertical_m_s: f64,
    #[serde(default)]
    pub turbulence: Option<TurbulenceConfig>,
    #[serde(default)]
    pub gusts: Vec<GustConfig>,
}
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceConfig {
    pub intensity: Option<Intensity>,
    pub w20_kt: Option<f64>,
    pub sigma_m_s: Option<[f64; 3]>,
    pub length_m: Option<[f64; 3]>,
    pub altitude_m: Option<f64>,
    pub min_airspeed_m_s: Option<f64>,
}
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Intensity {
    Light,
    Moderate,
    Severe,
}
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustConfig {
    pub start_s: f64,
    pub duration_s: f64,
    pub amplitude_m_s: [f64; 3],
}
impl WindConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        Ok(())
    }
    pub fn is_calm(&self) -> bool {
        self.mean_speed_m_s == 0.0 && self.turbulence.is_none()
    }
}
#[derive(Debug, Clone)]
pub struct Wind {
    mean: Vector3<f64>,
}
impl Wind {
    pub fn new(cfg: &WindConfig, _seed: u64) -> Result<Wind, ConfigError> {
        let d = cfg.mean_dir_deg.to_radians();
        Ok(Wind {
            mean: Vector3::new(
                cfg.mean_speed_m_s * d.cos(),
                cfg.mean_speed_m_s * d.sin(),
                cfg.mean_vertical_m_s,
            ),
        })
    }
    pub fn calm() -> Wind {
        Wind {
            mean: Vector3::zeros(),
        }
    }
    pub fn advance(&mut self, _dt: f64, _airspeed: f64) {}
    pub fn velocity(&self, _t: f64) -> Vector3<f64> {
        self.mean
    }
    pub fn mean(&self) -> Vector3<f64> {
        self.mean
    }
    pub fn turbulence(&self) -> Vector3<f64> {
        Vector3::zeros()
    }
    pub fn sigma(&self) -> [f64; 3] {
        [0.0; 3]
    }
    pub fn length(&self) -> [f64; 3] {
        [0.0; 3]
    }
}
