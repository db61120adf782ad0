//! # neuroquad-sim
//!
//! The world the controller flies in. The controller (in `neuroquad-core`) never sees any of
//! this directly: it gets the estimator's state and a reference window once per control period,
//! and hands back four thrusts.
//!
//! | module | what it models |
//! | --- | --- |
//! | [`plant`] | the truth plant as a list of effects (actuators: delay, limits, motor lag, rotor faults; wind coupling, rotors with blade flapping of Section II-A, drag of eq. 2, user effects, the rigid body of eq. 4); RK4 over the whole plant state |
//! | [`sensors`] | what the vehicle measures: white noise on the state, IMU (noise density, bias random walk), position frames (mocap, GNSS: rate, noise, latency, dropouts), mocap attitude |
//! | [`wind`] | mean wind, Dryden turbulence (MIL-F-8785C), discrete 1-cosine gusts |
//! | [`trajectory`] | hover, circle, helix, figure-eight, the Rossler attractor of Section IV, yaw ramps; the reference window |
//! | [`scenario`] | the TOML scenario schema and its validation; the built-in paper scenarios |
//! | [`controllers`] | the controllers a scenario can name, their `[controller]` tables, built from the run's seed |
//! | [`convert`] | the crossing into the single-precision core and back (`Narrow`, `Widen`), shared by the `f32` controllers and estimators |
//! | [`runner`] | the closed loop: [`Simulation`] (immutable) and [`Episode`] (one run, stepped one period at a time); the estimator stage (truth, noisy, the on-board EKF) |
//! | [`source`] | loading a scenario (built-in name, file or text) with `KEY=VALUE` overrides |
//! | [`overrides`] | setting one scenario key by its dotted path |
//! | [`env`](mod@env) | learning environments: the trajectory-tracking task (observation, action, reward, termination), one vehicle or a parallel batch |
//! | [`tune`] | automatic, seeded tuning of a controller's keys (Nelder-Mead) on a training set never reported on |
//! | [`eval`] | evaluation as a library: metrics and their one table, summary, recorder (streaming CSV), run folders, sweeps, comparisons |
//!
//! [`metrics`] and [`summary`] are [`eval::metrics`] and [`eval::summary`], also reachable at the
//! crate root where they lived before the evaluation library.
//!
//! Fly a built-in scenario step by step:
//!
//! ```
//! use neuroquad_sim::{scenario::builtin, Simulation};
//! use neuroquad_core::Controller;
//!
//! let mut sc = builtin("rossler").unwrap().unwrap();
//! sc.duration_s = 20.0;
//! sc.events.clear(); // the payload steps at 400 s and 1200 s are after the end
//! let sim = Simulation::new(sc).unwrap();
//! let mut ctrl = sim.controller(None).unwrap();
//! let mut ep = sim.episode();
//! while ep.is_running() {
//!     let obs = ep.observation();
//!     let cmd = ctrl.step(&obs.state, &obs.reference, &obs.applied).unwrap();
//!     ep.step_command(&cmd, ctrl.predicted_next()).unwrap();
//! }
//! assert!(ep.outcome().completed);
//! ```
#![warn(missing_docs)]

pub mod controllers;
pub mod convert;
pub mod env;
pub mod error;
pub mod eval;
pub mod name;
pub mod overrides;
pub mod plant;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod source;
pub mod trajectory;
pub mod tune;
pub mod wind;

pub use controllers::ControllerSpec;
pub use eval::{metrics, summary};

pub use error::ConfigError;
pub use runner::{
    Episode, EstimatorKind, Observation, Observer, RunOutcome, Simulation, Status, StepRecord,
    Transition,
};
pub use scenario::Scenario;
