//! Logging is an [`Observer`] (argmin's pattern): the simulation hands each step's record to
//! it and knows nothing about files. A recorder, a live viewer or a test all implement it.

use crate::plant::PlantState;
use crate::sensors::Readings;
use nalgebra::Vector3;
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::{State, Thrusts};
use neuroquad_core::telemetry::Signal;

/// Everything known about one control step, handed to the observer.
#[derive(Debug, Clone, Copy)]
pub struct StepRecord<'a> {
    /// Step index.
    pub k: usize,
    /// Time `k Ts`, s.
    pub t: f64,
    /// The plant's true state at `t` (before sensor noise).
    pub state: &'a State,
    /// The whole plant state at `t` (rigid body, actuator and effect states).
    pub plant: &'a PlantState,
    /// The reference at `k`.
    pub reference: &'a RefPoint,
    /// What the controller received as the state at `t` (the estimator's output).
    pub estimate: &'a State,
    /// The raw measurements the flight software held at `t`.
    pub readings: &'a Readings,
    /// Thrusts the rotors deliver at `t` (the actuator state; without actuator dynamics, over
    /// `[t, t + Ts)`), N.
    pub thrusts: &'a Thrusts,
    /// What the controller asked for at `k`, N.
    pub requested: &'a Thrusts,
    /// What the motors receive over `[t, t + Ts)`, after the transport delay and the limits, N.
    pub command: &'a Thrusts,
    /// Whether the controller's request had to be cut to fit the limits.
    pub saturated: bool,
    /// True mass at `t`, kg.
    pub mass: f64,
    /// Inertial wind at `t`, m/s.
    pub wind_inertial: Vector3<f64>,
    /// Wind in body axes at `t`, m/s.
    pub wind_body: Vector3<f64>,
    /// `[δu, δv]` flapping disturbance per rotor at `t`.
    pub flap: [[f64; 2]; 4],
    /// The controller's telemetry after this step, in the order of the signals given to
    /// [`Observer::on_start`].
    pub telemetry: &'a [f64],
    /// The identifier's prediction of this state, made at `k - 1` (if it has one).
    pub predicted: Option<&'a State>,
}

/// Receives each step of a run (loggers, live viewers). The default methods do nothing.
pub trait Observer {
    /// Called once before the first step with the descriptors of the controller's telemetry
    /// signals (name, unit, group), in the order of [`StepRecord::telemetry`].
    fn on_start(&mut self, _signals: &[Signal]) {}
    /// Called once per control step, in order.
    fn on_step(&mut self, _record: &StepRecord<'_>) {}
    /// False when the observer ignores every step: the simulation then skips the work that only
    /// feeds the record (the loads for the wind and flapping columns, the telemetry).
    fn wants_steps(&self) -> bool {
        true
    }
}

/// An observer that keeps nothing (benchmarks, sweeps).
pub struct NullObserver;

impl Observer for NullObserver {
    fn wants_steps(&self) -> bool {
        false
    }
}
