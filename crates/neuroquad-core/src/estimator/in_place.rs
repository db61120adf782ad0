//! Building the filter in the caller's memory. [`Estimator::new`] returns the whole filter
//! (about `N × 2.1 kB`) by value, which an optimised build copies through the stack about four
//! times (156 kB of stack for `N = 16` on x86-64): fine on a host, not on a flight controller,
//! where the C ABI keeps the filter in static or caller-provided memory.
//! [`Estimator::new_in`] writes it into a `MaybeUninit` slot instead: first a constant filter
//! of all zeros ([`Estimator::BLANK`], which the compiler writes as a memset of the slot, with
//! no copy on the stack), then the configuration and the reset, in place.

use super::{Estimator, EstimatorConfig, EstimatorError, Init};
use core::mem::MaybeUninit;

impl<const N: usize> Estimator<N> {
    /// [`Estimator::new`] built directly in `slot` (static or caller-provided memory).
    /// Everything is checked before `slot` is written; on an error `slot` is left as it was.
    pub fn new_in<'a>(
        slot: &'a mut MaybeUninit<Self>,
        cfg: EstimatorConfig,
        init: &Init,
    ) -> Result<&'a mut Self, EstimatorError> {
        cfg.validate()?;
        init.std.validate()?;
        init.check_finite()?;
        // All zeros: the write is a memset of `slot`, no filter built on the stack.
        let e = slot.write(Estimator::BLANK);
        e.cfg = cfg;
        // Cannot fail after the checks above: the initial covariance is diagonal with finite,
        // positive variances (`InitialStd::validate` checks the squares too).
        e.reset(init)?;
        Ok(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Real;
    use crate::state::State;
    use nalgebra::Vector3;

    #[test]
    fn built_in_place_is_built_by_value() {
        let cfg = EstimatorConfig::default();
        let init = Init::new(State::at_rest(Vector3::new(1.0, 2.0, 3.0), 7.0));
        let by_value = Estimator::<8>::new(cfg, &init).unwrap();
        let mut slot = MaybeUninit::uninit();
        let in_place = Estimator::<8>::new_in(&mut slot, cfg, &init).unwrap();
        assert_eq!(in_place.state(), by_value.state());
        assert_eq!(in_place.covariance(), by_value.covariance());
        assert_eq!(in_place.config(), by_value.config());
        assert_eq!((in_place.time(), in_place.max_latency()), (0.0, 0.0));
        // The same refusals as `new`.
        let mut bad = init;
        bad.state.v = Real::NAN;
        let mut slot = MaybeUninit::uninit();
        let e = Estimator::<8>::new_in(&mut slot, cfg, &bad).err();
        assert_eq!(e, Estimator::<8>::new(cfg, &bad).err());
        assert_eq!(e, Some(EstimatorError::NonFinite("v")));
        let zero_noise = EstimatorConfig {
            gyro_noise_density: 0.0,
            ..cfg
        };
        let e = Estimator::<8>::new_in(&mut slot, zero_noise, &init).err();
        assert_eq!(e, Estimator::<8>::new(zero_noise, &init).err());
        assert!(e.is_some());
    }
}
