//! One run of a [`Simulation`], stepped one control period at a time: the API that Python
//! environments, the C ABI, viewers and [`Simulation::run`] itself drive.
//!
//! An [`Episode`] owns everything that changes during a run: the plant state, the wind and the
//! sensor-noise stream (both seeded from the episode's seed), the mass properties and the next
//! mass event, the metrics accumulator, the step index and the thrusts delivered last period.
//! The [`Simulation`] it flies is shared and never changes. Each period:
//!
//! 1. [`Episode::observation`]: what a controller sees at `t_k = k Ts`: the measured state
//!    (the truth plus sensor noise), the reference window `k, k+1, k+2`, and the thrusts the
//!    rotors delivered over the previous period;
//! 2. [`Episode::step`] (or [`Episode::step_command`] with a controller's full [`Command`]):
//!    the request goes through the actuator slot (thrust limits), the step is scored, RK4
//!    integrates the plant over the period in sub-steps (command and wind held over each), the
//!    turbulence advances, the new state is checked (finite, away from the Euler singularity,
//!    inside the scenario's `[limits]`), due mass events fire and the next measurement is taken.
//!    It returns a [`Transition`] describing step `k`.
//!
//! The episode ends [`Status::Completed`] after the scenario's last step, or
//! [`Status::Failed`] when the plant or the limits stop it ([`Episode::error`] says why; a
//! controller that refuses is reported with [`Episode::abort`]). Stepping an ended episode is
//! an [`EpisodeError`]; [`Episode::reset`] starts again.
//!
//! ```
//! use neuroquad_sim::scenario::builtin;
//! use neuroquad_sim::Simulation;
//! use neuroquad_core::Controller;
//!
//! let mut sc = builtin("circle_wind").unwrap().unwrap();
//! sc.duration_s = 12.0;
//! let sim = Simulation::new(sc).unwrap();
//! let mut ctrl = sim.controller(Some("se3")).unwrap();
//! let mut ep = sim.episode();
//! while ep.is_running() {
//!     let obs = ep.observation();
//!     let cmd = ctrl.step(&obs.state, &obs.reference, &obs.applied).unwrap();
//!     let tr = ep.step_command(&cmd, ctrl.predicted_next()).unwrap();
//!     assert!(tr.command.0.iter().all(|t| (0.0..=15.0).contains(t)));
//! }
//! let out = ep.outcome();
//! assert!(out.completed && out.steps == 600);
//! assert!(out.metrics.pos_rmse_m < 0.2);
//! ```

use super::{derive_seed, stream, RunOutcome, Simulation};
use crate::metrics::Metrics;
use crate::plant::{MassProps, PlantInput, PlantState};
use crate::scenario::SensorConfig;
use crate::trajectory::RefCursor;
use crate::wind::Wind;
use nalgebra::Vector3;
use neuroquad_core::controller::Command;
use neuroquad_core::model::Trig;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::borrow::Borrow;
use thiserror::Error;

/// Where an episode is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// More steps to fly.
    Running,
    /// Every step of the scenario was flown (a time limit, not a failure: Gymnasium's
    /// "truncated").
    Completed,
    /// The run was stopped: the plant left its domain, the vehicle was lost, or the controller
    /// refused (Gymnasium's "terminated"). [`Episode::error`] says why.
    Failed,
}

/// What a controller sees at the start of control period `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Step index.
    pub k: usize,
    /// Time `k Ts`, s.
    pub t: f64,
    /// The measured state: the truth plus the scenario's sensor noise.
    pub state: State,
    /// The reference window: samples at `k`, `k+1`, `k+2`.
    pub reference: RefWindow,
    /// The thrusts the rotors delivered over the previous period (the hover thrust at `k = 0`).
    pub applied: Thrusts,
}

/// What happened during one control step (step `k`, from `t` to `t + Ts`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// The step just flown.
    pub k: usize,
    /// Its start time `k Ts`, s.
    pub t: f64,
    /// The true plant state at `t` (before the step).
    pub state: PlantState,
    /// The reference at `k`.
    pub reference: RefPoint,
    /// The thrusts the caller asked for, N.
    pub requested: Thrusts,
    /// The command the motors received over the period (after the thrust limits), N.
    pub command: Thrusts,
    /// The thrusts the rotors delivered at `t`, N (equal to `command` without actuator dynamics).
    pub delivered: Thrusts,
    /// Whether the request had to be cut: by the caller's own allocation
    /// ([`Command::saturated`]) or by the limits.
    pub saturated: bool,
    /// True mass during the step, kg.
    pub mass: f64,
    /// Inertial wind at `t`, m/s.
    pub wind_inertial: Vector3<f64>,
    /// The caller's prediction of the state at `t`, made one step earlier (scored as the
    /// identification error).
    pub predicted: Option<State>,
    /// Where the episode is after the step.
    pub status: Status,
}

/// Stepping an episode that has ended.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("the episode has ended ({status:?} after {steps} steps); call reset to fly again")]
pub struct EpisodeError {
    /// How it ended.
    pub status: Status,
    /// Steps flown.
    pub steps: usize,
}

/// One run of a simulation. `S` is how the episode holds its [`Simulation`]: a reference
/// (`Episode<&Simulation>`, from [`Simulation::episode`]) or a shared pointer
/// (`Episode<Arc<Simulation>>`, for bindings that cannot hold a borrow).
#[derive(Debug, Clone)]
pub struct Episode<S: Borrow<Simulation>> {
    sim: S,
    seed: u64,
    k: usize,
    state: PlantState,
    trig: Trig,
    mass: MassProps,
    next_event: usize,
    /// The reference window at step `k` (generated as the episode goes: never stored whole).
    reference: RefCursor,
    wind: Wind,
    noise: ChaCha8Rng,
    metrics: Metrics,
    measured: State,
    applied: Thrusts,
    predicted: Option<State>,
    status: Status,
    error: Option<String>,
}

impl<S: Borrow<Simulation>> Episode<S> {
    /// A fresh episode of `sim` seeded from `seed` (wind and sensor noise; the scenario's own
    /// seed reproduces [`Simulation::run`]).
    pub fn new(sim: S, seed: u64) -> Self {
        let s = sim.borrow();
        let mut wind = s.wind.clone();
        wind.reseed(derive_seed(seed, stream::WIND));
        let mass = s.plant.nominal_mass_props();
        let state = s.plant.initial_state(s.initial);
        let mut ep = Episode {
            seed,
            k: 0,
            trig: Trig::of(&state.body),
            state,
            mass,
            next_event: 0,
            reference: s.reference.cursor(),
            wind,
            noise: ChaCha8Rng::seed_from_u64(derive_seed(seed, stream::SENSORS)),
            metrics: Metrics::new(s.scenario.settle_s, mass.mass).with_laps(s.lap_period()),
            measured: state.body,
            applied: Thrusts::uniform(s.params.hover_thrust_per_rotor()),
            predicted: None,
            status: Status::Running,
            error: None,
            sim,
        };
        ep.prepare();
        ep
    }

    /// Start again from `t = 0`, seeded from `seed`. (A controller keeps its own state: give it
    /// a fresh one, e.g. [`Simulation::controller_seeded`] with the same seed.)
    pub fn reset(&mut self, seed: u64) {
        let s = self.sim.borrow();
        // Reuse the wind's storage: reseeding restores the t = 0 turbulence of that seed.
        self.wind.clone_from(&s.wind);
        self.wind.reseed(derive_seed(seed, stream::WIND));
        self.seed = seed;
        self.k = 0;
        self.state = s.plant.initial_state(s.initial);
        self.trig = Trig::of(&self.state.body);
        self.mass = s.plant.nominal_mass_props();
        self.next_event = 0;
        self.reference = s.reference.cursor();
        self.noise = ChaCha8Rng::seed_from_u64(derive_seed(seed, stream::SENSORS));
        self.metrics = Metrics::new(s.scenario.settle_s, self.mass.mass).with_laps(s.lap_period());
        self.applied = Thrusts::uniform(s.params.hover_thrust_per_rotor());
        self.predicted = None;
        self.status = Status::Running;
        self.error = None;
        self.prepare();
    }

    /// The simulation this episode flies.
    pub fn simulation(&self) -> &Simulation {
        self.sim.borrow()
    }

    /// The seed of this episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The next step index (steps flown so far).
    pub fn k(&self) -> usize {
        self.k
    }

    /// Time of the next step, `k Ts`, s.
    pub fn t(&self) -> f64 {
        self.k as f64 * self.sim.borrow().params.ts
    }

    /// Where the episode is.
    pub fn status(&self) -> Status {
        self.status
    }

    /// True while there are steps to fly.
    pub fn is_running(&self) -> bool {
        self.status == Status::Running
    }

    /// Why the episode failed, if it did.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// The true plant state now (no sensor noise).
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// The true mass properties now.
    pub fn mass(&self) -> &MassProps {
        &self.mass
    }

    /// The wind field now (its turbulence state is that of the start of the next period).
    pub fn wind(&self) -> &Wind {
        &self.wind
    }

    /// What a controller sees at the start of the next period (after the episode ended: the
    /// final state, with the reference held).
    pub fn observation(&self) -> Observation {
        Observation {
            k: self.k,
            t: self.t(),
            state: self.measured,
            reference: *self.reference.window(),
            applied: self.applied,
        }
    }

    /// Fly one control period with the rotor thrusts `thrusts` (limited to `[0, Tmax]` by the
    /// actuators; a cut counts as saturation). For a controller's [`Command`], use
    /// [`Episode::step_command`], which also scores its own saturation and prediction.
    pub fn step(&mut self, thrusts: &Thrusts) -> Result<Transition, EpisodeError> {
        self.advance(thrusts, false, None)
    }

    /// Fly one control period with a controller's `command`; `predicted_next` is its prediction
    /// of the state at the end of the period (`Controller::predicted_next`), scored at the next
    /// step as the identification error.
    pub fn step_command(
        &mut self,
        command: &Command,
        predicted_next: Option<State>,
    ) -> Result<Transition, EpisodeError> {
        self.advance(&command.thrusts, command.saturated, predicted_next)
    }

    /// End the episode as failed without flying the current step (e.g. the controller refused
    /// to produce a command); `reason` is reported as the run's error.
    pub fn abort(&mut self, reason: impl Into<String>) {
        if self.status == Status::Running {
            self.status = Status::Failed;
            self.error = Some(reason.into());
        }
    }

    /// The metrics and status of the steps flown so far (`wall_s` and `cost` are zero: timing
    /// belongs to [`Simulation::run`]).
    pub fn outcome(&self) -> RunOutcome {
        let s = self.sim.borrow();
        let sim_s = self.k as f64 * s.params.ts;
        RunOutcome {
            metrics: self.metrics.clone().finish(sim_s),
            completed: self.status == Status::Completed,
            error: self.error.clone(),
            steps: self.k,
            sim_s,
            wall_s: 0.0,
            cost: Default::default(),
        }
    }

    /// [`Episode::outcome`], consuming the episode (no copy of the metrics).
    pub fn into_outcome(self) -> RunOutcome {
        let sim_s = self.k as f64 * self.sim.borrow().params.ts;
        RunOutcome {
            metrics: self.metrics.finish(sim_s),
            completed: self.status == Status::Completed,
            error: self.error,
            steps: self.k,
            sim_s,
            wall_s: 0.0,
            cost: Default::default(),
        }
    }

    fn advance(
        &mut self,
        requested: &Thrusts,
        requested_saturated: bool,
        predicted_next: Option<State>,
    ) -> Result<Transition, EpisodeError> {
        if self.status != Status::Running {
            return Err(EpisodeError {
                status: self.status,
                steps: self.k,
            });
        }
        let s = self.sim.borrow();
        let plant = &s.plant;
        let ts = s.params.ts;
        let k = self.k;
        let t = k as f64 * ts;
        let before = self.state;
        let command = plant
            .actuators()
            .command(&mut self.state.actuators, requested);
        let delivered = plant.delivered(&before, &command);
        // Clipping by the plant (a controller that ignored the limits) counts as saturation.
        let saturated = requested_saturated || command != *requested;
        let reference = self.reference.window().points[0];
        let predicted = self.predicted;
        // The metrics score what the rotors deliver (the `T1..T4` of the record).
        self.metrics.record(
            t,
            &before.body,
            &reference,
            &delivered,
            saturated,
            predicted.as_ref(),
        );

        let substeps = s.scenario.plant.substeps;
        let h = ts / substeps as f64;
        let mut wind_at_t = Vector3::zeros();
        let mut failed = None;
        for i in 0..substeps {
            let t_sub = t + i as f64 * h;
            let input = PlantInput {
                command,
                wind: plant.air().sample(&self.wind, t_sub),
            };
            if i == 0 {
                wind_at_t = input.wind;
            }
            self.state = plant.rk4_from(&self.mass, t_sub, &self.state, &self.trig, &input, h);
            // Checked every sub-step, so the error reports where the state first went bad.
            if let Err(e) = plant.check(&self.state, t_sub + h) {
                failed = Some(e);
                break;
            }
            // Computed once per sub-step: the next sub-step's first RK4 stage, the turbulence
            // airspeed below and the next control step all reuse it.
            self.trig = Trig::of(&self.state.body);
        }
        let t_end = t + ts;
        plant
            .air()
            .advance(&mut self.wind, t_end, ts, &self.state.body, &self.trig);
        self.applied = plant.delivered(&self.state, &command);
        self.predicted = predicted_next;
        self.k = k + 1;
        if let Some(e) = failed {
            self.status = Status::Failed;
            self.error = Some(e.to_string());
        } else if let Some(e) = s.lost(&self.state.body, &self.reference.window().points[1], t_end)
        {
            self.status = Status::Failed;
            self.error = Some(e);
        } else if self.k >= s.steps {
            self.status = Status::Completed;
        }
        let mass = self.mass.mass;
        self.reference.advance(&s.reference);
        self.prepare();
        Ok(Transition {
            k,
            t,
            state: before,
            reference,
            requested: *requested,
            command,
            delivered,
            saturated,
            mass,
            wind_inertial: wind_at_t,
            predicted,
            status: self.status,
        })
    }

    /// Apply the mass events due at the next step and take its measurement.
    fn prepare(&mut self) {
        let s = self.sim.borrow();
        let t = self.k as f64 * s.params.ts;
        // Events fire at the first control instant at or after their time; nothing fires after
        // the run (the last instant is scored by no step).
        if self.status == Status::Running {
            let nominal = s.plant.nominal_mass_props();
            while let Some(ev) = s.scenario.events.get(self.next_event) {
                if ev.t_s > t + 1e-9 {
                    break;
                }
                self.mass = MassProps {
                    mass: nominal.mass * ev.mass_scale,
                    inertia: nominal.inertia.map(|i| i * ev.inertia_scale),
                };
                self.metrics.mass_changed(t, self.mass.mass);
                self.next_event += 1;
            }
        }
        let sensors = &s.scenario.sensors;
        self.measured = if sensors.is_noiseless() {
            self.state.body
        } else {
            measure(&self.state.body, sensors, &mut self.noise)
        };
    }
}

/// The state as the sensors report it: the truth plus independent Gaussian noise per component.
fn measure(x: &State, s: &SensorConfig, rng: &mut ChaCha8Rng) -> State {
    let mut n = || -> f64 { StandardNormal.sample(rng) };
    let mut a = x.to_array();
    for (i, v) in a.iter_mut().enumerate() {
        let std = match i {
            0..=2 => s.attitude_std_rad,
            3..=5 => s.rate_std_rad_s,
            6..=8 => s.position_std_m,
            _ => s.velocity_std_m_s,
        };
        *v += std * n();
    }
    State::from_array(a)
}
