//! What the agent's four action numbers mean: normalised rotor thrusts, or a collective thrust
//! and body-rate setpoints flown by the inner rate loop (`neuroquad_core::rate`).

use super::{Task, ACTION_SIZE};
use crate::error::ConfigError;
use crate::runner::Observation;
use neuroquad_core::controller::Command;
use neuroquad_core::math::clamp;
use neuroquad_core::mixer::mix;
use neuroquad_core::rate::{RateGains, RateSetpoint};
use neuroquad_core::state::{State, Thrusts};

/// What the four action numbers mean (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ActionMode {
    /// Normalised rotor thrusts (`"thrusts"`).
    RotorThrusts,
    /// Collective thrust and body rates through the inner rate loop (`"rates"`).
    CollectiveRates {
        /// Rate setpoint at action 1, rad/s, per body axis.
        max_rates: [f64; 3],
        /// The rate loop's gains.
        gains: RateGains,
        /// The collective thrust `m g (1 + span a_0)` (`None`: the piecewise rotor map times
        /// four).
        collective_span: Option<f64>,
    },
}

impl ActionMode {
    /// The names [`ActionMode::named`] accepts.
    pub const NAMES: [&'static str; 2] = ["thrusts", "rates"];

    /// The `learn` preset's collective span ([`ActionMode::CollectiveRates`]).
    pub const LEARN_COLLECTIVE_SPAN: f64 = 0.5;

    /// Default largest rate setpoints: 3 rad/s in roll and pitch, 1.5 rad/s in yaw.
    pub const DEFAULT_MAX_RATES: [f64; 3] = [3.0, 3.0, 1.5];

    /// The mode called `name`, with default settings.
    pub fn named(name: &str) -> Result<ActionMode, ConfigError> {
        match name {
            "thrusts" => Ok(ActionMode::RotorThrusts),
            "rates" => Ok(ActionMode::CollectiveRates {
                max_rates: Self::DEFAULT_MAX_RATES,
                gains: RateGains::DEFAULT,
                collective_span: None,
            }),
            other => Err(ConfigError::new(
                "action",
                format!(
                    "unknown action mode `{other}` (known: {})",
                    Self::NAMES.join(", ")
                ),
            )),
        }
    }

    /// The mode's name.
    pub fn name(&self) -> &'static str {
        match self {
            ActionMode::RotorThrusts => "thrusts",
            ActionMode::CollectiveRates { .. } => "rates",
        }
    }
}

/// `a` in `[-1, 1]` to a thrust: -1 is 0, 0 is `hover`, 1 is `tmax` (NaN reads -1).
fn thrust_of(a: f64, hover: f64, tmax: f64) -> f64 {
    let a = clamp(a, -1.0, 1.0);
    if a < 0.0 {
        hover * (1.0 + a)
    } else {
        hover + a * (tmax - hover)
    }
}

impl Task {
    /// The rotor thrusts requested by rotor-thrust `action`.
    pub fn thrusts(&self, action: &[f64; ACTION_SIZE]) -> Thrusts {
        let p = &self.params;
        let hover = p.hover_thrust_per_rotor();
        Thrusts(action.map(|a| thrust_of(a, hover, p.thrust_max)))
    }

    /// The command `action` asks for, given what the vehicle observes (`None` when the rate
    /// loop refuses a non-finite observed rate).
    pub fn command(&self, action: &[f64; ACTION_SIZE], obs: &Observation) -> Option<Command> {
        self.command_from(action, &obs.state)
    }

    /// [`Task::command`] given only the observed state `observed` (all the command reads).
    #[inline]
    pub(crate) fn command_from(
        &self,
        action: &[f64; ACTION_SIZE],
        observed: &State,
    ) -> Option<Command> {
        let p = &self.params;
        match &self.rate {
            None => {
                let thrusts = self.thrusts(action);
                Some(Command {
                    thrusts,
                    requested: mix(p, &thrusts),
                    saturated: false,
                })
            }
            Some((rate, max_rates, span)) => {
                let hover = p.hover_thrust_per_rotor();
                let thrust = match span {
                    None => 4.0 * thrust_of(action[0], hover, p.thrust_max),
                    Some(s) => clamp(
                        4.0 * hover * (1.0 + s * clamp(action[0], -1.0, 1.0)),
                        0.0,
                        4.0 * p.thrust_max,
                    ),
                };
                let sp = RateSetpoint {
                    thrust,
                    rates: core::array::from_fn(|i| clamp(action[i + 1], -1.0, 1.0) * max_rates[i]),
                };
                rate.command(&sp, observed).ok()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thrust_map_is_zero_hover_and_max_at_its_ends() {
        let (h, m) = (3.5, 15.0);
        assert_eq!(thrust_of(-1.0, h, m), 0.0);
        assert_eq!(thrust_of(0.0, h, m), h);
        assert_eq!(thrust_of(1.0, h, m), m);
        assert_eq!(thrust_of(-0.5, h, m), 1.75);
        assert_eq!(thrust_of(7.0, h, m), m);
        assert_eq!(thrust_of(f64::NAN, h, m), 0.0);
    }
}
