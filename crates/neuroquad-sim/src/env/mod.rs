//! Learning environments: trajectory tracking as a Gymnasium-style task on the steppable
//! simulation, for one vehicle ([`Env`]) or a batch stepped in parallel ([`batch::VecEnv`]).
//! The Python module's `neuroquad/Track-v0` and its vector environment wrap exactly these, so
//! a Rust program trains or evaluates on the same numbers.
//!
//! - [`task`]: the observation layout, the action mappings (normalised rotor thrusts, or
//!   collective thrust + body rates through the inner rate loop of `neuroquad_core::rate`), the
//!   reward and the termination rules, documented there;
//! - [`Env`]: one episode of a [`Simulation`] driven by actions: `reset(seed)`, `step(action)`;
//! - [`batch`]: N environments stepped together with Gymnasium 1.x autoreset semantics.
//!
//! # Seeds
//!
//! `reset(Some(s))` flies seed `s` (the same wind and sensor noise as `neuroquad run --seed s`)
//! and makes `s` the environment's base seed; each later `reset(None)` flies
//! `derive_seed(base, n)` for its count `n = 1, 2, ...` since that seeding. An environment never
//! seeded starts from the scenario's own seed. A batch seeded with `s` seeds environment `i`
//! with `s + i` (Gymnasium's convention; a seed above `2^64 - N` is refused rather than
//! wrapped, so no two batches' environments share a seed by accident) and its autoresets are
//! `reset(None)`: N single environments seeded `s + i` and reset without a seed after each
//! episode step exactly like the batch.
//!
//! An episode's random start and vehicle ([`task::Randomization`]) are drawn from the seed it
//! flies, on a stream of their own: the same seed, the same start, vehicle, wind and noise.
//!
//! # Sizes
//!
//! Every size that drives an allocation or a loop has a documented maximum, checked before
//! anything is allocated: [`task::MAX_LOOKAHEAD`] points ahead, [`task::MAX_HORIZON_STEPS`]
//! steps of look-ahead, [`batch::MAX_ENVS`] environments, [`batch::MAX_THREADS`] threads; a
//! reference of at most [`MAX_AHEAD_TABLE`] samples (with the look-ahead) is tabled once per
//! environment and shared by the clones of a batch, a longer one walked by a cursor per point.
//!
//! ```
//! use neuroquad_sim::env::{Env, TaskConfig};
//! use neuroquad_sim::source::{load, ScenarioSource};
//! use neuroquad_sim::Simulation;
//! use std::sync::Arc;
//!
//! let sc = load(&ScenarioSource::Builtin("circle_wind".into()), &[])?;
//! let mut env = Env::new(Arc::new(Simulation::new(sc)?), TaskConfig::raw())?;
//! let mut obs = vec![0.0f32; env.observation_size()];
//! env.reset(Some(7), &mut obs);
//! let mut total = 0.0;
//! for _ in 0..50 {
//!     let step = env.step(&[0.0; 4], &mut obs)?; // hover thrust on every rotor
//!     total += step.reward;
//! }
//! assert!(total > 0.0 && obs[8] > 0.9); // still near 1 m up after a second
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod batch;
pub mod task;

pub use batch::{Autoreset, StepBuffers, VecEnv};
pub use batch::{MAX_ENVS, MAX_THREADS};
pub use task::{
    ActionMode, Limits, ObservationMode, Randomization, Reward, Task, TaskConfig, ACTION_SIZE,
    MAX_HORIZON_STEPS, MAX_LOOKAHEAD,
};

use crate::error::ConfigError;
use crate::runner::episode::Period;
use crate::runner::period::LaneJob;
use crate::runner::{derive_seed, stream, Episode, EstimatorKind, Simulation, Status, Transition};
use crate::trajectory::{RefCursor, Reference};
use neuroquad_core::controller::Command;
use neuroquad_core::math::clamp;
use neuroquad_core::model::rotation_body_to_inertial;
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::State;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use thiserror::Error;

/// Why an environment refused a call.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EnvError {
    /// `step` before the first `reset`, or after the episode ended.
    #[error("the episode {0}; call reset before stepping")]
    NeedsReset(&'static str),
    /// A buffer of the wrong length.
    #[error("{what}: expected {expected} numbers, got {got}")]
    Size {
        /// Which buffer.
        what: &'static str,
        /// Its required length.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An action that is NaN or infinite (a finite action outside `[-1, 1]` is clipped).
    #[error("{what}: must be a finite number (got {value})")]
    NotFinite {
        /// The first such number: `action[2]`, or `actions[1, 2]` in a batch (row, column).
        what: String,
        /// The number.
        value: f32,
    },
    /// A seed of a batch whose environments' seeds `seed + i` would pass `2^64 - 1`.
    #[error("seed: environment i flies seed + i, so a batch of {envs} takes a seed of at most {max} (got {seed})")]
    SeedTooLarge {
        /// The seed given.
        seed: u64,
        /// The batch's size.
        envs: usize,
        /// The largest seed it takes.
        max: u64,
    },
}

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The step's reward.
    pub reward: f64,
    /// The true distance from the reference after the step, m (what the reward scores).
    pub position_error_m: f64,
    /// The episode failed (see [`task`]).
    pub terminated: bool,
    /// The episode hit its time limit.
    pub truncated: bool,
}

/// One vehicle on a trajectory-tracking task (see the module documentation).
#[derive(Debug, Clone)]
pub struct Env {
    episode: Episode<Arc<Simulation>>,
    /// The task, which never changes: shared by the clones of a batch (one copy in the
    /// caches for all of them, not one per environment).
    task: Arc<Task>,
    /// The reference points ahead of the episode's step (see [`Ahead`]).
    ahead: Ahead,
    base_seed: u64,
    resets: u64,
    /// The random start and vehicle of the next resets (the task's, until changed).
    randomize: Randomization,
    previous: [f64; ACTION_SIZE],
    steps: usize,
    /// Whether the current episode can be stepped.
    live: bool,
    /// Whether `reset` was ever called.
    started: bool,
    /// The episode's transition, written in place each step (nothing reads it).
    transition: Transition,
    /// The simulation's lost-test tilt shortcut (`Simulation::tilt_shortcut`), computed once:
    /// the batch's lane path ends its periods with it.
    lost_shortcut: f64,
    /// The simulation has no sensors and hands the truth to the controller: the lane path
    /// ends its periods without asking the flight software for the estimate.
    truth_only: bool,
}

impl Env {
    /// The task `cfg` on `sim`. Call [`Env::reset`] before the first step.
    pub fn new(sim: Arc<Simulation>, cfg: TaskConfig) -> Result<Env, ConfigError> {
        let task = Arc::new(Task::new(cfg, *sim.params())?);
        let seed = sim.scenario().seed;
        let lost_shortcut = sim.tilt_shortcut();
        let truth_only = !sim.sensors().any() && sim.estimator_kind() == EstimatorKind::Truth;
        Ok(Env {
            ahead: Ahead::new(sim.reference(), &task),
            episode: Episode::new(sim, seed),
            randomize: task.config().randomize,
            task,
            base_seed: seed,
            resets: 0,
            previous: [0.0; ACTION_SIZE],
            steps: 0,
            live: false,
            started: false,
            transition: Transition::empty(),
            lost_shortcut,
            truth_only,
        })
    }

    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// The episode being flown (its true state, status, error, metrics).
    pub fn episode(&self) -> &Episode<Arc<Simulation>> {
        &self.episode
    }

    /// Length of the observation vector.
    pub fn observation_size(&self) -> usize {
        self.task.config().observation_size()
    }

    /// Steps since the last reset.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// True while the episode can be stepped (reset and not ended).
    pub fn is_live(&self) -> bool {
        self.live
    }

    /// Start a new episode (seeded as the module documentation says) and write its first
    /// observation into `obs`; returns the seed flown.
    ///
    /// # Panics
    /// If `obs` is shorter than [`Env::observation_size`] (use [`Env::try_reset`] to get an
    /// error instead).
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> u64 {
        self.try_reset(seed, obs)
            .expect("the observation buffer has the observation's length")
    }

    /// [`Env::reset`], refusing a wrong-sized buffer.
    pub fn try_reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<u64, EnvError> {
        self.reset_from(seed, None, obs)
    }

    /// The randomisation of the next resets.
    pub fn randomization(&self) -> &Randomization {
        &self.randomize
    }

    /// Change the randomisation of this and later resets (checked as the task's is).
    pub fn set_randomization(&mut self, r: Randomization) -> Result<(), ConfigError> {
        r.validate()?;
        self.randomize = r;
        Ok(())
    }

    /// [`Env::try_reset`], starting from `start` (the true rigid-body state) when given, in
    /// place of the scenario's start moved by the randomisation (the vehicle's mass and
    /// inertia are still drawn).
    pub fn reset_from(
        &mut self,
        seed: Option<u64>,
        start: Option<&State>,
        obs: &mut [f32],
    ) -> Result<u64, EnvError> {
        check_size("observation", obs.len(), self.observation_size())?;
        if let Some(s) = seed {
            self.base_seed = s;
            self.resets = 0;
        }
        let flown = if self.resets == 0 {
            self.base_seed
        } else {
            derive_seed(self.base_seed, self.resets)
        };
        self.resets += 1;
        if start.is_none() && self.randomize.is_none() {
            // Byte for byte the scenario's own start.
            self.episode.reset(flown);
        } else {
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(flown, stream::TASK));
            let u: [f64; task::RANDOM_DRAWS] =
                core::array::from_fn(|_| rng.random_range(-1.0..=1.0));
            let initial = *self.episode.simulation().initial_state();
            let (drawn, mass, inertia) = self.randomize.draw(&initial, &u);
            self.episode
                .reset_from(flown, start.copied().unwrap_or(drawn), mass, inertia);
        }
        if let Ahead::Cursors(cursors) = &mut self.ahead {
            let reference = self.episode.simulation().reference();
            // One walk to the furthest point, copied at each offset: O(horizon), not
            // O(lookahead x horizon).
            let mut c = reference.cursor();
            let mut at = 0;
            cursors.clear();
            for offset in self.task.ahead_offsets() {
                while at < offset {
                    c.advance(reference);
                    at += 1;
                }
                cursors.push(c.clone());
            }
        }
        self.previous = [0.0; ACTION_SIZE];
        self.steps = 0;
        self.live = true;
        self.started = true;
        self.observe(obs);
        Ok(flown)
    }

    /// Write the current observation into `obs` (length [`Env::observation_size`]).
    pub fn observe(&self, obs: &mut [f32]) {
        // Borrowed, not copied: the observation's reference window is three samples.
        let (state, window, _) = self.episode.observed();
        let k = self.episode.k();
        // The observed state is the truth itself on the ideal world: its rotation is the one
        // the integration's sines and cosines give (the same numbers, computed once).
        let truth = &self.episode.state().body;
        let rot = if same_bits(state, truth) {
            self.episode.trig().rotation()
        } else {
            rotation_body_to_inertial(state.phi, state.theta, state.psi)
        };
        let now = window.now();
        match &self.ahead {
            Ahead::Table(t) => {
                let ahead = self.task.ahead_offsets().map(|offset| t[offset + k]);
                self.task
                    .observe_parts(state, now, &rot, ahead, &self.previous, obs);
            }
            Ahead::Cursors(c) => {
                let ahead = c.iter().map(|c| *c.window().now());
                self.task
                    .observe_parts(state, now, &rot, ahead, &self.previous, obs);
            }
        }
    }

    /// Fly one control period with `action` (four numbers, see [`task`]) and write the next
    /// observation into `obs`.
    pub fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        check_size("action", action.len(), ACTION_SIZE)?;
        check_size("observation", obs.len(), self.observation_size())?;
        let (a, k0, cmd) = self.command_for(action)?;
        if let Some(cmd) = cmd {
            // The episode is running (`live`), so stepping cannot fail.
            let _ = self
                .episode
                .step_command_into(&cmd, None, &mut self.transition);
        }
        Ok(self.after_period(&a, k0, obs))
    }

    /// The action checked and as numbers, the episode's step, and the command it asks for
    /// (none when the rate loop refused: the episode is then aborted).
    #[inline(always)]
    fn command_for(
        &mut self,
        action: &[f32],
    ) -> Result<([f64; ACTION_SIZE], usize, Option<Command>), EnvError> {
        check_size("action", action.len(), ACTION_SIZE)?;
        check_finite("action", action, None)?;
        if !self.live {
            return Err(EnvError::NeedsReset(if self.started {
                "has ended"
            } else {
                "has not started"
            }));
        }
        let a: [f64; ACTION_SIZE] = core::array::from_fn(|i| f64::from(action[i]));
        let k0 = self.episode.k();
        let cmd = self.task.command_from(&a, self.episode.observed().0);
        if cmd.is_none() {
            self.episode
                .abort("the rate loop refused a non-finite observed body rate");
        }
        Ok((a, k0, cmd))
    }

    /// [`Env::step`] before the plant's integration, for the batch's lane path: the command
    /// taken and the episode's period begun (none when the rate loop refused). `scratch` takes
    /// the transition's start in place of the environment's own (nothing reads either; the
    /// batch's stays in the caches for every environment), and goes to [`Env::step_end`].
    pub(crate) fn step_begin(
        &mut self,
        action: &[f32],
        scratch: &mut Transition,
    ) -> Result<Begun, EnvError> {
        let (a, k0, cmd) = self.command_for(action)?;
        // The episode is running (`live`), so beginning its period cannot fail.
        let period = cmd.and_then(|cmd| self.episode.begin_command(&cmd, None, scratch).ok());
        Ok(Begun { a, k0, period })
    }

    /// What the batch's lane path integrates of the step `b` (none when no period began).
    pub(crate) fn lane_job<'a>(&'a mut self, b: &'a mut Begun) -> Option<LaneJob<'a>> {
        b.period.as_mut().map(|p| self.episode.lane_job(p))
    }

    /// The part of [`Env::step`] after the plant's integration: the period ended, the step
    /// scored and the next observation written into `obs` (`scratch`: [`Env::step_begin`]'s).
    pub(crate) fn step_end(&mut self, b: Begun, obs: &mut [f32], scratch: &mut Transition) -> Step {
        let Begun { a, k0, period } = b;
        if let Some(p) = period {
            let table = match &self.ahead {
                Ahead::Table(t) => Some(&t[..]),
                Ahead::Cursors(_) => None,
            };
            let shortcut = Some(self.lost_shortcut);
            let truth_only = self.truth_only;
            self.episode
                .end_period_with(&p, scratch, shortcut, table, truth_only);
        }
        self.after_period(&a, k0, obs)
    }

    /// [`Env::step`] after the episode's period (the action `a`, from the episode's step
    /// `k0`): the step scored and the next observation written into `obs`.
    #[inline(always)]
    fn after_period(&mut self, a: &[f64; ACTION_SIZE], k0: usize, obs: &mut [f32]) -> Step {
        self.steps += 1;
        if let (true, Ahead::Cursors(cursors)) = (self.episode.k() > k0, &mut self.ahead) {
            let reference = self.episode.simulation().reference();
            for c in cursors {
                c.advance(reference);
            }
        }
        // The reference due at the episode's step, from its own window (equal to
        // `Reference::point(k)`, without generating the sample again).
        let r = *self.episode.observed().1.now();
        if self.episode.status() == Status::Running {
            if let Some(why) =
                self.task
                    .limits_exceeded(&self.episode.state().body, self.episode.trig(), &r)
            {
                self.episode.abort(why);
            }
        }
        let status = self.episode.status();
        let failed = status == Status::Failed;
        let truncated = !failed
            && (status == Status::Completed
                || self
                    .task
                    .config()
                    .max_steps
                    .is_some_and(|m| self.steps >= m));
        let truth = self.episode.state().body;
        let rot = self.episode.trig().rotation();
        let reward = self
            .task
            .reward_rotated(&truth, &rot, &r, a, &self.previous, failed);
        self.previous = a.map(|v| clamp(v, -1.0, 1.0));
        self.live = !(failed || truncated);
        self.observe(obs);
        Step {
            reward,
            position_error_m: (truth.position() - r.pos).norm(),
            terminated: failed,
            truncated,
        }
    }
}

/// A step between [`Env::step_begin`] and [`Env::step_end`]: the action as numbers, the
/// episode's step before it and the period begun.
#[derive(Debug)]
pub(crate) struct Begun {
    a: [f64; ACTION_SIZE],
    k0: usize,
    period: Option<Period>,
}

/// Most reference samples an environment keeps in its table of the points ahead (about 11 MB,
/// shared by the environments of a batch); a longer reference is walked by one cursor per
/// point instead.
pub const MAX_AHEAD_TABLE: usize = 1 << 17;

/// The task's reference points ahead of the episode's step `k` (at [`Task::ahead_offsets`]).
#[derive(Debug, Clone)]
enum Ahead {
    /// Every sample the points ahead can reach (`k + offset` for every step of the episode),
    /// generated once by one walk of the reference and shared by the clones of the
    /// environment: a step reads them instead of generating them.
    Table(Arc<[RefPoint]>),
    /// One cursor per point, each at its offset past the episode's step (the lazy reference
    /// walks in O(1) per step; `Reference::point` may re-step the Rossler path).
    Cursors(Vec<RefCursor>),
}

impl Ahead {
    /// The table when it holds at most [`MAX_AHEAD_TABLE`] samples, else the cursors (walked at
    /// each reset). The table's sample `i` is the reference as a cursor walked `i` steps from
    /// the start gives it: the same numbers as the cursors.
    fn new(reference: &Reference, task: &Task) -> Ahead {
        let furthest = task.ahead_offsets().last().unwrap_or(0);
        // The episode's step reaches the reference's length at most (`len` is steps + 3).
        let size = reference.len().saturating_add(furthest);
        if furthest == 0 || size > MAX_AHEAD_TABLE {
            return Ahead::Cursors(Vec::new());
        }
        let mut c = reference.cursor();
        let mut table = Vec::with_capacity(size);
        for _ in 0..size {
            table.push(*c.window().now());
            c.advance(reference);
        }
        Ahead::Table(table.into())
    }
}

/// Whether `a` and `b` hold the same numbers bit for bit (a NaN equals itself, `-0` is not `0`).
fn same_bits(a: &State, b: &State) -> bool {
    a.to_array()
        .iter()
        .zip(b.to_array().iter())
        .all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Refuse a NaN or infinite number in `values` ([`EnvError::NotFinite`]), named `what[i]`,
/// or `what[row, column]` for rows of `width` numbers.
pub(crate) fn check_finite(
    what: &str,
    values: &[f32],
    width: Option<usize>,
) -> Result<(), EnvError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(EnvError::NotFinite {
            what: match width {
                Some(w) => format!("{what}[{}, {}]", i / w, i % w),
                None => format!("{what}[{i}]"),
            },
            value: values[i],
        }),
    }
}

/// A caller's buffer `what` of length `got` where `expected` is needed: [`EnvError::Size`].
pub(crate) fn check_size(what: &'static str, got: usize, expected: usize) -> Result<(), EnvError> {
    if got == expected {
        Ok(())
    } else {
        Err(EnvError::Size {
            what,
            expected,
            got,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a batch's step touches of an environment is a few kB, contiguous: the flight
    /// software's sensors and filter (about 9.6 kB, the IMU samples of a period and the
    /// sensors' state) are boxed, out of it.
    #[test]
    fn an_environment_keeps_its_flight_software_out_of_line() {
        use core::mem::size_of;
        let env = size_of::<Env>();
        let onboard = size_of::<crate::runner::estimation::OnBoard>();
        eprintln!("Env {env} bytes, its boxed OnBoard {onboard} bytes");
        assert!(onboard > 8 * 1024, "{onboard}");
        assert!(env < 4 * 1024, "{env}");
    }
}
