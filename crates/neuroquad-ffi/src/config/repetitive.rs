//! The lap learner's section (`repeat` of the `neural_smc` and `se3_tuned` families): the
//! core's `RepetitiveConfig` field for field (`neuroquad_core::repetitive`: the error that
//! repeats every lap of a periodic path, learned as a Fourier series and removed from the
//! reference the law tracks).

use super::{bad, non_negative, positive, Invalid};
use core::ffi::CStr;
use neuroquad_core::repetitive::{RepetitiveConfig, MAX_HARMONICS};

/// The most harmonics `NqRepetitiveConfig::harmonics` may ask for (the core's
/// `repetitive::MAX_HARMONICS`).
pub const NQ_REPEAT_MAX_HARMONICS: u32 = 4;
const _: () = assert!(NQ_REPEAT_MAX_HARMONICS as usize == MAX_HARMONICS);

/// The lap-periodic learner (`RepetitiveConfig`, `NqNeuralSmcConfig::repeat`): the position
/// error that repeats every lap, learned as a Fourier series and removed from the reference
/// the law tracks.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqRepetitiveConfig {
    /// The lap's period, s, finite and >= 0 (0: off).
    pub period_s: f64,
    /// Learning time constant in laps, > 0.
    pub laps: f64,
    /// The closed-loop lag the learning gradient assumes, s, finite and >= 0.
    pub lag_s: f64,
    /// Harmonics of the lap frequency learned, 1..=`NQ_REPEAT_MAX_HARMONICS`.
    pub harmonics: u32,
}

impl From<RepetitiveConfig> for NqRepetitiveConfig {
    fn from(c: RepetitiveConfig) -> Self {
        let RepetitiveConfig {
            period_s,
            harmonics,
            laps,
            lag_s,
        } = c;
        NqRepetitiveConfig {
            period_s,
            laps,
            lag_s,
            harmonics,
        }
    }
}

impl From<NqRepetitiveConfig> for RepetitiveConfig {
    fn from(c: NqRepetitiveConfig) -> Self {
        RepetitiveConfig {
            period_s: c.period_s,
            harmonics: c.harmonics,
            laps: c.laps,
            lag_s: c.lag_s,
        }
    }
}

/// Check a `repeat` section; `names` are its fields' paths (`period_s`, `laps`, `lag_s`,
/// `harmonics`), from `repeat_fields!`.
pub(crate) fn validate(c: &NqRepetitiveConfig, names: &[&'static CStr; 4]) -> Result<(), Invalid> {
    non_negative(c.period_s, names[0])?;
    positive(c.laps, names[1])?;
    non_negative(c.lag_s, names[2])?;
    if !(1..=NQ_REPEAT_MAX_HARMONICS).contains(&c.harmonics) {
        return Err(bad(names[3]));
    }
    Ok(())
}
