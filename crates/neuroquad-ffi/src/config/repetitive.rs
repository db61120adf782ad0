//! The lap learner's section of `se3_tuned` (`NqSe3TunedDesign::repeat`; the neural family sets
//! its lap learner by name, `nq_neural_smc_set(.., "lap_learner.period_s", ..)`): the
//! core's `RepetitiveConfig` field for field (`neuroquad_core::repetitive`: the error that
//! repeats every lap of a periodic path, learned as a Fourier series and removed from the
//! reference the law tracks).

use crate::nq_core::repetitive::{RepetitiveConfig, MAX_HARMONICS};
use crate::types::{double, real};

/// The most harmonics `NqRepetitiveConfig::harmonics` may ask for (the core's
/// `repetitive::MAX_HARMONICS`).
pub const NQ_REPEAT_MAX_HARMONICS: u32 = 4;
const _: () = assert!(NQ_REPEAT_MAX_HARMONICS as usize == MAX_HARMONICS);

/// The lap learner (`RepetitiveConfig`, `NqSe3TunedDesign::repeat`): the position
/// error that repeats every lap, learned as a Fourier series and removed from the reference
/// the law tracks.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqRepetitiveConfig {
    /// The lap's period, s, in (0, 1e4] (read with `enabled`).
    pub period_s: f64,
    /// Learning time constant in laps, > 0.
    pub laps: f64,
    /// The closed-loop lag the learning gradient assumes, s, finite and >= 0.
    pub lag_s: f64,
    /// Harmonics of the lap frequency learned, 1..=`NQ_REPEAT_MAX_HARMONICS`.
    pub harmonics: u32,
    /// 1: the learner runs; 0: off.
    pub enabled: u8,
}

impl From<RepetitiveConfig> for NqRepetitiveConfig {
    fn from(c: RepetitiveConfig) -> Self {
        let RepetitiveConfig {
            enabled,
            period_s,
            harmonics,
            laps,
            lag_s,
        } = c;
        NqRepetitiveConfig {
            period_s: double(period_s),
            laps: double(laps),
            lag_s: double(lag_s),
            harmonics,
            enabled: enabled as u8,
        }
    }
}

impl From<NqRepetitiveConfig> for RepetitiveConfig {
    fn from(c: NqRepetitiveConfig) -> Self {
        RepetitiveConfig {
            enabled: c.enabled == 1,
            period_s: real(c.period_s),
            harmonics: c.harmonics,
            laps: real(c.laps),
            lag_s: real(c.lag_s),
        }
    }
}
