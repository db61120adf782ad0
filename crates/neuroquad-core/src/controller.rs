//! The [`Controller`] trait: an explicit discrete-time system `u_k = c(x_k, r_k; internal state)`
//! stepped once per control period by whoever owns the clock (the runner in `neuroquad-sim`, or
//! the flight software's scheduler). A controller never reads a clock and never allocates.
//!
//! Besides the estimated state, each period carries what the flight computer measured
//! ([`Measurements`]: the IMU samples since the last step and the latest position fix);
//! [`Controller::step_measured`] receives them.

use crate::real::{self, Real};

pub use crate::measurements::{
    ImuBias, ImuMeasurement, Measurements, PositionFix, MAX_IMU_SAMPLES,
};
use crate::reference::RefWindow;
use crate::state::{State, Thrusts, Wrench};
use crate::telemetry::Signal;

/// What a controller asks of the rotors for the coming period.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Command {
    /// Rotor thrusts, already inside `[0, Tmax]`.
    pub thrusts: Thrusts,
    /// The wrench the control law asked for before allocation.
    pub requested: Wrench,
    /// True when allocation had to cut the request to fit the thrust limits.
    pub saturated: bool,
}

/// Why a controller refused to produce a command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControlError {
    /// The measured state has a non-finite component (named).
    NonFiniteState(&'static str),
    /// The reference window has a non-finite number.
    NonFiniteReference,
    /// Pitch is too close to +-90 deg: the Euler kinematics (and `B1`) are singular there.
    SingularAttitude {
        /// The offending pitch, rad.
        theta: Real,
    },
    /// A controller implemented outside Rust (a Python callable, a C callback) failed; the
    /// text says how (the front end keeps the foreign error itself and raises it).
    External(&'static str),
}

impl core::fmt::Display for ControlError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ControlError::NonFiniteState(name) => {
                write!(f, "measured state component `{name}` is not finite")
            }
            ControlError::NonFiniteReference => write!(f, "reference window is not finite"),
            ControlError::SingularAttitude { theta } => write!(
                f,
                "pitch {:.2} deg is at the Euler singularity (+-90 deg): B1 is not invertible",
                theta.to_degrees()
            ),
            ControlError::External(what) => write!(f, "{what}"),
        }
    }
}

/// Smallest |cos(theta)| a controller accepts before it reports [`ControlError::SingularAttitude`].
pub const MIN_COS_THETA: Real = 1e-3;

/// Check the inputs every controller must refuse: non-finite state or reference, and the Euler
/// singularity.
pub fn check_inputs(x: &State, r: &RefWindow) -> Result<(), ControlError> {
    if let Some(name) = x.first_non_finite() {
        return Err(ControlError::NonFiniteState(name));
    }
    if !r.is_finite() {
        return Err(ControlError::NonFiniteReference);
    }
    if real::cos(x.theta).abs() < MIN_COS_THETA {
        return Err(ControlError::SingularAttitude { theta: x.theta });
    }
    Ok(())
}

/// A discrete-time controller, stepped once per control period `Ts`.
///
/// `signals` / `telemetry` expose internal signals (identifier estimates, weights, sliding
/// variables, ...) as a fixed, typed list (see [`crate::telemetry`]), so a logger can write them
/// without knowing the controller and without a heap.
///
/// The owner of the clock calls [`Controller::step_measured`] once per period with the
/// period's [`Measurements`] (the runner of `neuroquad-sim` always does; empty without
/// simulated sensors). Its provided body calls [`Controller::step`] and ignores them, so a
/// controller that only overrides `step` flies bit for bit as if the measurements did not
/// exist. A controller that uses them (INDI: the measured specific force and angular
/// acceleration) overrides `step_measured`, and its `step` is the same law with an empty
/// [`Measurements`].
///
/// A controller of your own needs only [`Controller::name`] and [`Controller::step`]; here a
/// hover law that holds the collective at `m g` and mixes no moments:
///
/// ```
/// use neuroquad_core::controller::{check_inputs, Command, ControlError, Controller};
/// use neuroquad_core::mixer::allocate;
/// use neuroquad_core::{Params, RefPoint, RefWindow, State, Thrusts, Wrench};
///
/// struct Hover(Params);
///
/// impl Controller for Hover {
///     fn name(&self) -> &'static str {
///         "hover"
///     }
///     fn step(&mut self, x: &State, r: &RefWindow, _applied: &Thrusts) -> Result<Command, ControlError> {
///         check_inputs(x, r)?;
///         let requested = Wrench { thrust: self.0.mass * self.0.gravity, ..Wrench::default() };
///         let alloc = allocate(&self.0, &requested);
///         Ok(Command { thrusts: alloc.thrusts, requested, saturated: alloc.saturated })
///     }
/// }
///
/// let p = Params::default();
/// let mut c = Hover(p);
/// let r = RefWindow::constant(RefPoint::default());
/// let cmd = c.step(&State::default(), &r, &Thrusts::default()).unwrap();
/// assert!(cmd.thrusts.0.iter().all(|t| (t - p.hover_thrust_per_rotor()).abs() < 1e-12));
/// assert!(c.signals().is_empty());
/// ```
pub trait Controller {
    /// Short name used on the command line and in outputs (`se3`, `neural-smc`, ...).
    fn name(&self) -> &'static str;

    /// Compute the thrusts for the period starting now from the measured state and the
    /// reference window. `applied` is, for every controller, the command sent over the
    /// previous period: the thrusts this controller returned at the last step, clamped to
    /// `[0, thrust_max]` of the parameters it believes (before the first step, the hover thrust
    /// `m g / 4` each). It is what the flight software knows without measuring the motors, and
    /// what the simulator's runner passes. The learning controllers train on it (the lag and
    /// delay between it and the delivered thrust are part of what `neural-smc` learns;
    /// `neural-smc-vehicle` models them from its actuator belief); `se3` and `se3-tuned` do
    /// not read it.
    fn step(
        &mut self,
        x: &State,
        reference: &RefWindow,
        applied: &Thrusts,
    ) -> Result<Command, ControlError>;

    /// [`Controller::step`] with the period's raw measurements `m` (IMU samples since the last
    /// step, the latest position fix with its age). The provided body ignores `m`.
    fn step_measured(
        &mut self,
        m: &Measurements,
        x: &State,
        reference: &RefWindow,
        applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        let _ = m;
        self.step(x, reference, applied)
    }

    /// The telemetry signals, in the order [`Controller::telemetry`] writes them (a static
    /// table: the same for every step).
    fn signals(&self) -> &'static [Signal] {
        &[]
    }

    /// Write the current telemetry values into `out` (length `signals().len()`).
    fn telemetry(&self, _out: &mut [Real]) {}

    /// For controllers with an identifier: its one-step prediction of the state at `k+1`, made
    /// during the last [`Controller::step`] with the inputs it commanded. The runner compares it
    /// with the true next state to report the identification error (`ident_rmse`).
    fn predicted_next(&self) -> Option<State> {
        None
    }

    /// Report every tunable parameter (gains, limits, learning rates) as `(name, value)` pairs,
    /// so a run's `summary.json` records exactly what flew.
    fn visit_params(&self, _visit: &mut dyn FnMut(&str, Real)) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::RefPoint;

    #[test]
    fn inputs_that_must_be_refused_are() {
        let r = RefWindow::constant(RefPoint::default());
        let mut x = State::default();
        assert!(check_inputs(&x, &r).is_ok());
        x.q = Real::NAN;
        assert_eq!(check_inputs(&x, &r), Err(ControlError::NonFiniteState("q")));
        let x = State {
            theta: real::consts::FRAC_PI_2,
            ..State::default()
        };
        assert!(matches!(
            check_inputs(&x, &r),
            Err(ControlError::SingularAttitude { .. })
        ));
        let mut bad = r;
        bad.points[2].yaw = Real::INFINITY;
        assert_eq!(
            check_inputs(&State::default(), &bad),
            Err(ControlError::NonFiniteReference)
        );
    }
}
