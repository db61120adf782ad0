//! # neuroquad-core
//!
//! What flies on the vehicle. Everything here is `#![no_std]`, uses no heap, and never panics on
//! finite input: it is the part of neuroquad meant to be compiled for a flight controller.
//!
//! The paper is "Quadrotor novel model for trajectory tracking using neural sliding modes in
//! discrete-time". Module map (equation numbers are the paper's):
//!
//! | module | what it is |
//! | --- | --- |
//! | [`real`] | the core's float `Real` (`f64`, or `f32` under the feature `f32`), its constants and the functions the core calls |
//! | [`params`] | Table II (Qball-X4) as a typed, validated parameter set, and the rotor layout (`+`, `X`) |
//! | [`airframe`] | a controller brought to an airframe: moment budget, tilt limit and per-step gains derived from the vehicle and its period |
//! | [`state`] | the state `x1..x12` of eq. (4), rotor thrusts and the input vector of eq. (5) |
//! | [`model`] | the nominal model of eq. (4) (typos corrected) and its explicit-Euler step |
//! | [`mixer`] | eq. (5) and its inverse for each layout, with allocation under thrust saturation |
//! | [`mod@reference`] | the reference window (k, k+1, k+2) handed to every controller |
//! | [`controller`] | the [`controller::Controller`] trait every controller implements |
//! | [`rhonn`] | the RHONN identifier of eq. (6) with Table I's fixed weights, both structures |
//! | [`ekf`] | decoupled EKF training of the RHONN's nine adapted weights |
//! | [`estimator`] | the on-board state estimator: error-state EKF on IMU + delayed position/attitude fixes |
//! | [`block`] | the block-control transformation, eqs. (7)-(20), and the angular references |
//! | [`smc`] | the saturated discrete-time sliding mode, eqs. (21)-(23) |
//! | [`neural`] | the controllers `neural-smc` (Fig. 4) and its ablation `nominal-smc` |
//! | [`se3`] | the baseline: a geometric SE(3) tracking controller (Lee, Leok, McClamroch) |
//! | [`se3_tuned`] | `se3-tuned`: SE(3) with jerk/snap feed-forward, anti-windup integral, delay predictor and lag inversion, tuned gains |
//! | [`rate`] | the inner body-rate loop: collective thrust + body rates to rotor thrusts (rows 4-6 of eq. 4, eq. 5) |
//! | [`telemetry`] | typed telemetry: signal descriptors (name, unit, group) and their values, one table per controller |
#![no_std]
// Denied, not forbidden: the one exception is the f32 build's square root on an ARM FPU
// (`real::single::vsqrt`, one instruction).
#![deny(unsafe_code)]
#![warn(missing_docs)]
// The single-precision build (`neuroquad-core-f32`, `real::Real = f32`) compiles the f64
// source: its literals keep their f64 digits (rounded to f32 by the compiler) and its casts to
// `Real` that are casts to f64 here are no-ops there.
#![cfg_attr(
    feature = "f32",
    allow(clippy::excessive_precision, clippy::unnecessary_cast)
)]

pub mod airframe;
pub mod block;
pub mod controller;
pub mod ekf;
pub mod estimator;
pub mod incremental;
pub mod indi;
pub mod math;
pub mod measurements;
pub mod mixer;
pub mod model;
pub mod neural;
pub mod options;
pub mod params;
pub mod rate;
pub mod real;
pub mod reference;
pub mod repetitive;
pub mod rhonn;
pub mod se3;
pub mod se3_tuned;
pub mod sincos;
pub mod smc;
pub mod state;
pub mod telemetry;

pub use controller::{Command, ControlError, Controller};
pub use measurements::Measurements;
pub use neural::{NeuralSmc, NeuralSmcConfig, NominalSmc};
pub use params::{ParamError, Params};
pub use reference::{RefPoint, RefWindow};
pub use state::{State, Thrusts, Wrench};
pub use telemetry::{Signal, SignalGroup};
