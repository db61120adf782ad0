//! One run of a [`Simulation`], stepped one control period at a time: the API that Python
//! environments, the C ABI, viewers and [`Simulation::run`] itself drive.
//!
//! An [`Episode`] owns everything that changes during a run: the plant state, the wind, the
//! sensors and the estimator (all seeded from the episode's seed), the commands in flight to
//! the motors, the mass properties and the next mass and rotor-fault events, the metrics
//! accumulator, the step index and the command the flight software sent last period. The
//! [`Simulation`] it flies is shared and never changes. Each period:
//!
//! 1. [`Episode::observation`]: what a controller sees at `t_k = k Ts`: the estimator's state
//!    ([`super::estimation`]: the truth, the truth plus white noise, or the EKF's estimate), the
//!    reference window `k, k+1, k+2`, and the command the flight software sent last period;
//!    with [`Episode::measurements`], the raw IMU samples of the period and the latest
//!    position fix (`Controller::step_measured`);
//! 2. [`Episode::step`] (or [`Episode::step_command`] with a controller's full [`Command`]):
//!    the request is clamped to the thrust limit the controllers believe (the flight
//!    software's own limit), enters the transport delay, the command that leaves it is clamped
//!    to the true limits, the step is scored, RK4 integrates the plant over the period in
//!    sub-steps (command and wind held over each, thrusts on the actuators' exact solution),
//!    the sensors sample at their sub-step instants and feed the estimator, the turbulence
//!    advances, the new state is checked (finite, away from the Euler singularity, inside the
//!    scenario's `[limits]`), due mass and fault events fire and the next estimate is taken.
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
//!     let cmd = ctrl
//!         .step_measured(ep.measurements(), &obs.state, &obs.reference, &obs.applied)
//!         .unwrap();
//!     let tr = ep.step_command(&cmd, ctrl.predicted_next()).unwrap();
//!     assert!(tr.command.0.iter().all(|t| (0.0..=15.0).contains(t)));
//! }
//! let out = ep.outcome();
//! assert!(out.completed && out.steps == 600);
//! assert!(out.metrics.pos_rmse_m < 0.2);
//! ```

use super::estimation::{EstimatorKind, OnBoard, OnBoardFilter};
use super::period::{self, AtEnds, Dense, LaneJob, Stop, Unsensed};
use super::{derive_seed, stream, RunOutcome, Simulation};
use crate::metrics::Metrics;
use crate::plant::actuator::limit;
use crate::plant::{InFlight, MassProps, PlantState};
use crate::sensors::{Readings, SensorState};
use crate::trajectory::RefCursor;
use crate::wind::Wind;
use nalgebra::Vector3;
use neuroquad_core::controller::{Command, Measurements};
use neuroquad_core::model::Trig;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};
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
    /// The state the controller receives: the estimator's output (`[estimator] kind`: the
    /// truth, the truth plus white noise, or the EKF's estimate).
    pub state: State,
    /// The reference window: samples at `k`, `k+1`, `k+2`.
    pub reference: RefWindow,
    /// The command the flight software sent last period, after the thrust limit the
    /// controllers believe (at `k = 0`: the hover thrust of the trimmed start). Never the
    /// delivered thrust, which the vehicle cannot measure; the two are equal without actuator
    /// dynamics, delay or faults.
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
    /// What the flight software sent: the request clamped to the limit the controllers believe
    /// (what the next observation's `applied` reports), N.
    pub sent: Thrusts,
    /// The command the motors received over the period (after the transport delay and the
    /// true thrust limits), N.
    pub command: Thrusts,
    /// The thrusts the rotors delivered at `t` (the actuator state), N (equal to `command`
    /// without actuator dynamics or faults).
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

impl Transition {
    /// A transition no step has written yet: the buffer `Episode::step_command_into` fills.
    pub(crate) fn empty() -> Transition {
        let zero = Thrusts([0.0; 4]);
        Transition {
            k: 0,
            t: 0.0,
            state: PlantState::default(),
            reference: RefPoint::default(),
            requested: zero,
            sent: zero,
            command: zero,
            delivered: zero,
            saturated: false,
            mass: 0.0,
            wind_inertial: Vector3::zeros(),
            predicted: None,
            status: Status::Running,
        }
    }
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
    next_fault: usize,
    in_flight: InFlight,
    wind: Wind,
    /// The flight software's sensors and filter, boxed: most of an episode's bytes (the IMU
    /// samples of a period, the sensors' state), which the ideal world barely touches, kept
    /// out of the state every step reads so a batch of episodes stays compact in the caches.
    onboard: Box<OnBoard>,
    metrics: Metrics,
    measured: State,
    applied: Thrusts,
    predicted: Option<State>,
    status: Status,
    error: Option<String>,
}

impl<S: Borrow<Simulation>> Episode<S> {
    /// A fresh episode of `sim` seeded from `seed` (wind, sensors and estimator; the
    /// scenario's own seed reproduces [`Simulation::run`]).
    pub fn new(sim: S, seed: u64) -> Self {
        let s = sim.borrow();
        let mut wind = s.wind.clone();
        wind.reseed(derive_seed(seed, stream::WIND));
        let mass = s.plant.nominal_mass_props();
        let state = s.plant.initial_state(s.initial);
        let hover = trim(s);
        let mut ep = Episode {
            seed,
            k: 0,
            trig: Trig::of(&state.body),
            state,
            mass,
            next_event: 0,
            reference: s.reference.cursor(),
            next_fault: 0,
            in_flight: s.plant.actuators().in_flight(&hover),
            wind,
            onboard: Box::new(OnBoard::new(s, seed)),
            metrics: Metrics::new(s.scenario.settle_s, mass.mass)
                .with_laps(s.lap_period(), s.scenario.duration_s),
            measured: state.body,
            applied: hover,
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
        let (body, mass) = (s.initial, s.plant.nominal_mass_props());
        self.restart(seed, body, mass);
    }

    /// [`Episode::reset`] from a start of the caller's choosing: the rigid-body state `body` in
    /// place of the scenario's start (the actuators trimmed at hover as always) and the true
    /// mass and principal inertia scaled by `mass_scale` and `inertia_scale` (a scenario's mass
    /// event, when one fires, sets them from the nominal values again). The learning task's
    /// randomised starts and vehicles go through here.
    pub fn reset_from(&mut self, seed: u64, body: State, mass_scale: f64, inertia_scale: f64) {
        let nominal = self.sim.borrow().plant.nominal_mass_props();
        let mass = MassProps {
            mass: nominal.mass * mass_scale,
            inertia: nominal.inertia.map(|i| i * inertia_scale),
        };
        self.restart(seed, body, mass);
    }

    fn restart(&mut self, seed: u64, body: State, mass: MassProps) {
        let s = self.sim.borrow();
        // Reuse the wind's storage: reseeding restores the t = 0 turbulence of that seed.
        self.wind.clone_from(&s.wind);
        self.wind.reseed(derive_seed(seed, stream::WIND));
        self.seed = seed;
        self.k = 0;
        self.state = s.plant.initial_state(body);
        self.trig = Trig::of(&self.state.body);
        self.mass = mass;
        self.next_event = 0;
        self.reference = s.reference.cursor();
        self.next_fault = 0;
        let hover = trim(s);
        self.in_flight = s.plant.actuators().in_flight(&hover);
        self.onboard.reset(s, seed);
        self.metrics = Metrics::new(s.scenario.settle_s, self.mass.mass)
            .with_laps(s.lap_period(), s.scenario.duration_s);
        self.applied = hover;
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

    /// The sines and cosines of the true attitude now (those of [`Episode::state`]'s rigid
    /// body, computed once a sub-step by the integration).
    pub fn trig(&self) -> &Trig {
        &self.trig
    }

    /// The true mass properties now.
    pub fn mass(&self) -> &MassProps {
        &self.mass
    }

    /// The wind field now (its turbulence state is that of the start of the next period).
    pub fn wind(&self) -> &Wind {
        &self.wind
    }

    /// The on-board filter now, when the kind is `ekf` or `ekf-horizon` (its estimate,
    /// covariance and biases).
    pub fn estimator(&self) -> Option<&OnBoardFilter> {
        self.onboard.estimator()
    }

    /// The simulated sensors' state now (true biases, frames taken and lost).
    pub fn sensors(&self) -> &SensorState {
        self.onboard.sensors()
    }

    /// The raw measurements the flight software holds at the next step (the observation's
    /// instant; empty without simulated sensors).
    pub fn readings(&self) -> &Readings {
        self.onboard.readings()
    }

    /// What the flight computer measured for the next step: the IMU samples of the period
    /// just flown (gyro, specific force, their instants) and the latest position fix with its
    /// age at the observation's instant. Empty without simulated sensors. Pass it to
    /// `Controller::step_measured`.
    pub fn measurements(&self) -> &Measurements {
        self.onboard.measurements()
    }

    /// The commands on their way to the motors, the next to arrive first.
    pub fn in_flight(&self) -> &InFlight {
        &self.in_flight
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

    /// [`Episode::observation`]'s state, reference window and applied command, borrowed (the
    /// loop of [`Simulation::run`] copies none of them).
    pub(crate) fn observed(&self) -> (&State, &RefWindow, &Thrusts) {
        (&self.measured, self.reference.window(), &self.applied)
    }

    /// Fly one control period with the rotor thrusts `thrusts` (limited to `[0, Tmax]` of the
    /// controllers' model, then delayed and limited by the actuators; a cut counts as
    /// saturation). For a controller's [`Command`], use
    /// [`Episode::step_command`], which also scores its own saturation and prediction.
    pub fn step(&mut self, thrusts: &Thrusts) -> Result<Transition, EpisodeError> {
        let mut tr = Transition::empty();
        self.advance(thrusts, false, None, &mut tr)?;
        Ok(tr)
    }

    /// Fly one control period with a controller's `command`; `predicted_next` is its prediction
    /// of the state at the end of the period (`Controller::predicted_next`), scored at the next
    /// step as the identification error.
    pub fn step_command(
        &mut self,
        command: &Command,
        predicted_next: Option<State>,
    ) -> Result<Transition, EpisodeError> {
        let mut tr = Transition::empty();
        self.advance(&command.thrusts, command.saturated, predicted_next, &mut tr)?;
        Ok(tr)
    }

    /// [`Episode::step_command`] into the caller's `out` (a loop keeps one: a [`Transition`]
    /// returned by value is a copy through memory every period).
    pub(crate) fn step_command_into(
        &mut self,
        command: &Command,
        predicted_next: Option<State>,
        out: &mut Transition,
    ) -> Result<(), EpisodeError> {
        self.advance(&command.thrusts, command.saturated, predicted_next, out)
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

    #[inline(always)]
    fn advance(
        &mut self,
        requested: &Thrusts,
        requested_saturated: bool,
        predicted_next: Option<State>,
        out: &mut Transition,
    ) -> Result<(), EpisodeError> {
        let mut p = self.begin_period(requested, requested_saturated, predicted_next, out)?;
        self.integrate_period(&mut p);
        self.end_period(&p, out);
        Ok(())
    }

    /// The start of a control period (what comes before the integration: limits, delay,
    /// scoring), `out.state` and the commands of `out` written; [`Episode::end_period`] finishes it once the plant is
    /// integrated ([`Episode::integrate_period`], or the batch's lane path through
    /// [`Episode::lane_job`]).
    #[inline(always)]
    pub(crate) fn begin_period(
        &mut self,
        requested: &Thrusts,
        requested_saturated: bool,
        predicted_next: Option<State>,
        out: &mut Transition,
    ) -> Result<Period, EpisodeError> {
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
        // The state at `t`, kept in the transition (written in place).
        out.state.copy_from(&self.state);
        let before = &out.state;
        // The flight software clamps to the limit it believes; the motors to the true one.
        let sent = limit(requested, s.model.params.thrust_max);
        let (command, cut) = plant.actuators().command(&mut self.in_flight, &sent);
        let delivered = plant.delivered(before, &command);
        // Clipping (a controller that ignored the limits, or a true limit below the believed
        // one) counts as saturation.
        let saturated = requested_saturated || sent != *requested || cut;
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
        if s.estimator != EstimatorKind::Truth {
            self.metrics
                .record_estimate(t, &before.body, &self.measured);
        }
        if s.sensors.any() {
            self.onboard.begin_period();
        }
        // What the period's start decides goes to the transition and the episode at once:
        // nothing the integration reads, and no copy through the period.
        out.reference = reference;
        out.requested = *requested;
        out.sent = sent;
        out.command = command;
        out.delivered = delivered;
        out.saturated = saturated;
        out.predicted = predicted;
        self.applied = sent;
        self.predicted = predicted_next;
        Ok(Period {
            k,
            t,
            command,
            integrated: (Vector3::zeros(), Ok(())),
        })
    }

    /// The plant over the period `p` on the scalar path (the sensors sampled as the
    /// simulation's sampling says).
    #[inline(always)]
    pub(crate) fn integrate_period(&mut self, p: &mut Period) {
        let s = self.sim.borrow();
        let substeps = s.scenario.plant.substeps;
        let rk4_steps = s.scenario.plant.rk4_steps();
        let (k, command) = (p.k, &p.command);
        let (state, trig) = (&mut self.state, &mut self.trig);
        let (mass, wind) = (&self.mass, &self.wind);
        p.integrated = if !s.sensors.any() {
            period::integrate(s, state, trig, mass, wind, k, command, rk4_steps, Unsensed)
        } else if rk4_steps < substeps {
            // RK4 over several sub-steps, the sensors on its dense output.
            let dense = Dense(&mut self.onboard);
            period::integrate(s, state, trig, mass, wind, k, command, rk4_steps, dense)
        } else {
            let at_ends = AtEnds(&mut self.onboard);
            period::integrate(s, state, trig, mass, wind, k, command, substeps, at_ends)
        };
    }

    /// What the lane path integrates of the begun period `p`: this episode's state, sines and
    /// cosines, mass, wind and command (an episode without sensors: the lane path is that of
    /// [`Unsensed`]).
    pub(crate) fn lane_job<'a>(&'a mut self, p: &'a mut Period) -> LaneJob<'a> {
        LaneJob {
            state: &mut self.state,
            trig: &mut self.trig,
            mass: &self.mass,
            wind: &self.wind,
            k: p.k,
            command: p.command,
            out: &mut p.integrated,
        }
    }

    /// The end of the period `p` once integrated: the turbulence advanced, the state checked,
    /// the events of the next step applied, the rest of `out` written.
    #[inline(always)]
    pub(crate) fn end_period(&mut self, p: &Period, out: &mut Transition) {
        self.end_period_with(p, out, None, None, false);
    }

    /// [`Episode::end_period`] with what the batch's lane path already knows: the lost
    /// test's tilt shortcut (`Simulation::tilt_shortcut`, through the integrator's sines and
    /// cosines), the reference's samples tabled by index (the learning task's, for the
    /// cursor's next sample instead of generating it again) and, with `truth_only`, that the
    /// simulation has no sensors and hands over the truth (the estimate is the true state,
    /// and the flight software, which then never changes, is not touched). The same numbers
    /// either way.
    #[inline(always)]
    pub(crate) fn end_period_with(
        &mut self,
        p: &Period,
        out: &mut Transition,
        tilt_shortcut: Option<f64>,
        table: Option<&[RefPoint]>,
        truth_only: bool,
    ) {
        let s = self.sim.borrow();
        let plant = &s.plant;
        let ts = s.params.ts;
        let (k, t) = (p.k, p.t);
        let (wind_at_t, stopped) = (p.integrated.0, &p.integrated.1);
        let t_end = t + ts;
        plant
            .air()
            .advance(&mut self.wind, t_end, ts, &self.state.body, &self.trig);
        self.k = k + 1;
        if let Err(stop) = stopped {
            // The sub-step that failed left the sines and cosines of the state before it (the
            // turbulence above advanced on those, as it always has).
            self.trig = Trig::of(&self.state.body);
            self.status = Status::Failed;
            self.error = Some(match stop {
                Stop::Plant(e) => e.to_string(),
                Stop::Estimator(e) => e.clone(),
            });
        } else if let Some(e) = s.lost_with(
            &self.state.body,
            tilt_shortcut.map(|c| (&self.trig, c)),
            &self.reference.window().points[1],
            t_end,
        ) {
            self.status = Status::Failed;
            self.error = Some(e);
        } else if self.k >= s.steps {
            self.status = Status::Completed;
        }
        let mass = self.mass.mass;
        match table {
            Some(t) => self.reference.advance_from(&s.reference, t),
            None => self.reference.advance(&s.reference),
        }
        self.prepare_with(truth_only);
        out.k = k;
        out.t = t;
        out.mass = mass;
        out.wind_inertial = wind_at_t;
        out.status = self.status;
    }

    /// [`Episode::begin_period`] for a controller's `command` (see [`Episode::step_command`]).
    pub(crate) fn begin_command(
        &mut self,
        command: &Command,
        predicted_next: Option<State>,
        out: &mut Transition,
    ) -> Result<Period, EpisodeError> {
        self.begin_period(&command.thrusts, command.saturated, predicted_next, out)
    }

    /// Apply the mass and fault events due at the next step and take its estimate.
    fn prepare(&mut self) {
        self.prepare_with(false);
    }

    /// [`Episode::prepare`]; with `truth_only` (no sensors, the truth handed over: see
    /// [`Episode::end_period_with`]) the estimate is the true state without asking the flight
    /// software, whose state then stays as its reset left it.
    #[inline(always)]
    fn prepare_with(&mut self, truth_only: bool) {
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
            s.plant
                .actuators()
                .apply_faults(&mut self.state.actuators, &mut self.next_fault, t);
        }
        self.measured = if truth_only {
            self.state.body
        } else {
            self.onboard.estimate(s, t, &self.state.body)
        };
    }
}

/// A control period between [`Episode::begin_period`] and [`Episode::end_period`].
#[derive(Debug)]
pub(crate) struct Period {
    k: usize,
    t: f64,
    command: Thrusts,
    /// The integration's result: the inertial wind at the period's start, and why it stopped
    /// if it did.
    integrated: (Vector3<f64>, Result<(), Stop>),
}

/// The thrust the run starts trimmed at: the true hover thrust, on every motor and in the
/// transport delay (what was sent before `t = 0`).
fn trim(s: &Simulation) -> Thrusts {
    Thrusts::uniform(s.params.hover_thrust_per_rotor())
}
