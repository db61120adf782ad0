//! The rate observer (vehicle option `rate_observer`, beyond the paper): the body rates the
//! law sees, predicted one period by the identified model of eq. (6) under the believed
//! delivered moments and corrected by a share `L` of the measured rates,
//! `ω̂_k = ω̃_k + L (ω_k − ω̃_k)`, which averages the gyro's white noise that the one-step
//! sliding mode of eqs. (21)-(23) would pass 1:1 into the moments. A model error builds up in
//! it by about `(1 − L) / L` times the error a period; `rate_observer.band` keeps the observed
//! rates within a band of the measured ones on each axis.

use super::{ctl_drift, NeuralSmc};
use crate::real::Real;
use crate::state::State;
use nalgebra::Vector3;

impl NeuralSmc {
    /// Step 1b (vehicle option `rate_observer`, gain `l < 1`): `x` with the observed body
    /// rates.
    ///
    /// With the measured angular disturbance the observer predicts the rates with it instead
    /// of the drift's model of the non-input acceleration, as block B's moments are (`law`):
    /// with the model's, a disturbance moment biases the observed rates by `(1 − L) / L` of
    /// its rate change per step. The delay prediction keeps the model: the filtered
    /// measurement in it feeds its own lag back into the moments (training objective 65 mm
    /// with it there, 26 mm without).
    ///
    /// With `rate_observer_mean_gyro` the correction reads the period's mean gyro
    /// (`mean_gyro`) instead of the latest sample.
    #[inline(never)]
    pub(super) fn observe_rates(
        &self,
        x: &State,
        l: Real,
        warm: bool,
        mean_gyro: Option<Vector3<Real>>,
    ) -> State {
        let measured_rates = match mean_gyro {
            Some(w) if self.config.rate_observer_mean_gyro => w,
            _ => x.rates(),
        };
        let rates = match self.rate_obs {
            Some((prev, u)) => {
                let mut drift = ctl_drift(&self.ident, warm, &prev);
                if let (Some(d), true) = (self.rot_dist, warm) {
                    drift.rates = prev.rates() + d * self.params.ts;
                }
                let pred = drift.with_input(&u);
                let mut r = pred.rates() + (measured_rates - pred.rates()) * l;
                // With the band the measurement bounds what a model error can build up. A
                // prediction that is not finite is not clamped (`clamp` sends NaN to the lower
                // bound): it falls back to the measured rates below.
                if self.config.rate_observer_band && r.iter().all(|v| v.is_finite()) {
                    let b = self.config.rate_observer_band_rad_s;
                    for i in 0..3 {
                        r[i] =
                            crate::math::clamp(r[i], measured_rates[i] - b, measured_rates[i] + b);
                    }
                }
                if r.iter().all(|v| v.is_finite()) {
                    r
                } else {
                    x.rates()
                }
            }
            None => x.rates(),
        };
        let mut seen = *x;
        seen.set_rates(rates);
        seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mixer::mix;
    use crate::neural::NeuralSmcConfig;
    use crate::params::QBALL_X4;
    use crate::state::Thrusts;
    use nalgebra::Vector3;

    #[test]
    fn a_rate_prediction_that_is_not_finite_falls_back_to_the_measured_rates_with_the_band_on() {
        let p = QBALL_X4;
        let config = NeuralSmcConfig::vehicle();
        assert!(config.rate_observer_band, "the preset flies the band");
        let mut c = NeuralSmc::new(p, config);
        let mut prev = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0);
        prev.set_rates(Vector3::new(Real::NAN, 0.0, 0.0));
        let u = Thrusts::uniform(p.hover_thrust_per_rotor());
        c.rate_obs = Some((prev, mix(&p, &u)));
        let mut x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0);
        x.set_rates(Vector3::new(0.3, -0.2, 0.1));
        let seen = c.observe_rates(&x, 0.1, true, None);
        assert_eq!(seen.rates(), x.rates());
    }
}
