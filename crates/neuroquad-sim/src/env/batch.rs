//! N environments stepped together, in parallel (rayon), with contiguous buffers in and out:
//! the vector environment of the Python module, and what a Rust trainer would batch.
//!
//! # Autoreset (Gymnasium 1.x)
//!
//! - [`Autoreset::NextStep`] (Gymnasium's default): the step that ends an episode returns its
//!   final observation, reward and flags; the next call resets that environment
//!   (`reset(None)`), ignores its action and returns the first observation of the new episode
//!   with reward 0 and both flags false.
//! - [`Autoreset::SameStep`]: the step that ends an episode returns the reward and flags of
//!   that step and the first observation of the next episode; the final observation goes to
//!   [`StepBuffers::final_obs`], with [`StepBuffers::final_mask`] set for that environment.
//!
//! Each environment is independent and writes only its own slots, so the results do not depend
//! on the number of threads (a dedicated pool of a given size can be asked for).
//!
//! # The lane path
//!
//! When the lanes cover the simulation's plant ([`crate::plant::Plant::lane_plant`]: the
//! ideal world's effect set) and it simulates no sensors, the batch steps its environments
//! [`LANES`] at a time: each begins its step alone (`Env::step_begin`), their periods are
//! integrated together ([`crate::plant::lanes`]) and each ends its step alone
//! (`Env::step_end`). Every environment's numbers are those of [`Env::step`], bit for bit (see
//! [`crate::plant::lanes`] for why); the choice is made once, when the batch is built.

use crate::env::{
    check_finite, check_size, Begun, Env, EnvError, Randomization, Step, TaskConfig, ACTION_SIZE,
};
use crate::error::ConfigError;
use crate::plant::lanes::{LanePlant, LANES};
use crate::runner::period::{integrate_lanes, LaneJob};
use crate::runner::{Simulation, Transition};
use rayon::prelude::*;
use std::sync::Arc;

/// Most environments in one batch: each holds its episode (about 14 kB, two thirds of it the
/// flight software's sensors and filter, boxed apart from the state a step reads), so the
/// largest batch is about 0.9 GB.
pub const MAX_ENVS: usize = 65_536;

/// Most threads of a batch's own pool (`threads`).
pub const MAX_THREADS: usize = 256;

/// When a finished environment is reset (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Autoreset {
    /// On the call after the one that ended the episode (Gymnasium's `NEXT_STEP`).
    #[default]
    NextStep,
    /// In the call that ended it (Gymnasium's `SAME_STEP`).
    SameStep,
}

impl Autoreset {
    /// The mode called `name` (`next_step` or `same_step`).
    pub fn named(name: &str) -> Result<Autoreset, ConfigError> {
        match name {
            "next_step" => Ok(Autoreset::NextStep),
            "same_step" => Ok(Autoreset::SameStep),
            other => Err(ConfigError::new(
                "autoreset_mode",
                format!("unknown autoreset mode `{other}` (known: next_step, same_step)"),
            )),
        }
    }
}

/// The output buffers of [`VecEnv::step`], each `N` (or `N x observation_size`) long, row-major.
#[derive(Debug)]
pub struct StepBuffers<'a> {
    /// Observations.
    pub obs: &'a mut [f32],
    /// Rewards.
    pub rewards: &'a mut [f64],
    /// Terminated flags.
    pub terminated: &'a mut [bool],
    /// Truncated flags.
    pub truncated: &'a mut [bool],
    /// [`Autoreset::SameStep`] only: the final observation of each episode that ended.
    pub final_obs: &'a mut [f32],
    /// [`Autoreset::SameStep`] only: which rows of `final_obs` are set.
    pub final_mask: &'a mut [bool],
}

/// One environment's slots in the buffers.
struct Slot<'a> {
    obs: &'a mut [f32],
    action: &'a [f32],
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
    final_obs: Option<&'a mut [f32]>,
    final_mask: Option<&'a mut bool>,
}

/// N environments of one simulation and task.
#[derive(Debug)]
pub struct VecEnv {
    envs: Vec<Env>,
    /// NextStep: the environment ended last call and resets on this one.
    pending: Vec<bool>,
    mode: Autoreset,
    pool: Option<rayon::ThreadPool>,
    /// Whether `reset` was ever called (stepping needs it).
    started: bool,
    /// The simulation every environment flies.
    sim: Arc<Simulation>,
    /// The lane path's view of the plant, when it covers the simulation (see the module
    /// documentation).
    lanes: Option<LanePlant>,
}

impl VecEnv {
    /// `n` environments (at most [`MAX_ENVS`]) of the task `cfg` on `sim`, reset with `mode`,
    /// stepped on rayon's global pool or, with `threads`, on a pool of that many threads (at
    /// most [`MAX_THREADS`]). The sizes are checked before anything is allocated.
    pub fn new(
        sim: Arc<Simulation>,
        cfg: TaskConfig,
        n: usize,
        mode: Autoreset,
        threads: Option<usize>,
    ) -> Result<VecEnv, ConfigError> {
        crate::error::count("num_envs", n, 1, MAX_ENVS)?;
        if let Some(t) = threads {
            crate::error::count("threads", t, 1, MAX_THREADS)?;
        }
        let one = Env::new(sim.clone(), cfg)?;
        // The lane path integrates the plant of `period::integrate` without sensors.
        let lanes = sim.plant.lane_plant().filter(|_| !sim.sensors.any());
        let pool = match threads {
            None => None,
            Some(t) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| ConfigError::new("threads", e.to_string()))?,
            ),
        };
        Ok(VecEnv {
            envs: vec![one; n],
            pending: vec![false; n],
            mode,
            pool,
            started: false,
            sim,
            lanes,
        })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Never true (a batch has at least one environment).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Length of one observation.
    pub fn observation_size(&self) -> usize {
        self.envs[0].observation_size()
    }

    /// The autoreset mode.
    pub fn mode(&self) -> Autoreset {
        self.mode
    }

    /// The environments.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// The randomisation of the next resets (the same for every environment).
    pub fn randomization(&self) -> &Randomization {
        self.envs[0].randomization()
    }

    /// Change the randomisation of every environment's later resets.
    pub fn set_randomization(&mut self, r: Randomization) -> Result<(), ConfigError> {
        r.validate()?;
        for e in &mut self.envs {
            e.set_randomization(r)?;
        }
        Ok(())
    }

    /// Reset every environment (`seed`: environment `i` gets `seed + i`; a seed above
    /// [`VecEnv::max_seed`] is refused) and write the first observations into `obs`
    /// (`N x observation_size`).
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        let seeds = self.seeds_from(seed)?;
        self.reset_seeds(&seeds, obs)
    }

    /// The largest base seed this batch takes: `2^64 - N`, so that `seed + i` never wraps.
    pub fn max_seed(&self) -> u64 {
        u64::MAX - (self.len() as u64 - 1)
    }

    /// The seed of each environment for the base `seed` (`seed + i`), refusing one whose
    /// environments' seeds would pass `2^64 - 1` ([`EnvError::SeedTooLarge`]).
    pub fn seeds_from(&self, seed: Option<u64>) -> Result<Vec<Option<u64>>, EnvError> {
        if let Some(s) = seed {
            if s > self.max_seed() {
                return Err(EnvError::SeedTooLarge {
                    seed: s,
                    envs: self.len(),
                    max: self.max_seed(),
                });
            }
        }
        Ok((0..self.len() as u64)
            .map(|i| seed.map(|s| s + i))
            .collect())
    }

    /// Reset environment `i` with `seeds[i]` (`None`: its next unseeded episode) and write the
    /// first observations into `obs`.
    pub fn reset_seeds(&mut self, seeds: &[Option<u64>], obs: &mut [f32]) -> Result<(), EnvError> {
        let d = self.observation_size();
        check_size("seeds", seeds.len(), self.len())?;
        check_size("observation", obs.len(), self.len() * d)?;
        let envs = &mut self.envs;
        let work = move || {
            envs.par_iter_mut()
                .zip(obs.par_chunks_mut(d))
                .zip(seeds.par_iter())
                .for_each(|((env, o), seed)| {
                    env.reset(*seed, o);
                });
        };
        run_in(&self.pool, work);
        self.pending.iter_mut().for_each(|p| *p = false);
        self.started = true;
        Ok(())
    }

    /// Step every environment with its row of `actions` (`N x 4`, every number finite),
    /// autoresetting as the mode says, and write the results into `out`. Refused before the
    /// first [`VecEnv::reset`].
    pub fn step(&mut self, actions: &[f32], out: StepBuffers<'_>) -> Result<(), EnvError> {
        let (n, d) = (self.len(), self.observation_size());
        if !self.started {
            return Err(EnvError::NeedsReset("has not started"));
        }
        check_size("actions", actions.len(), n * ACTION_SIZE)?;
        check_finite("actions", actions, Some(ACTION_SIZE))?;
        check_size("observation", out.obs.len(), n * d)?;
        check_size("rewards", out.rewards.len(), n)?;
        check_size("terminated", out.terminated.len(), n)?;
        check_size("truncated", out.truncated.len(), n)?;
        let same_step = self.mode == Autoreset::SameStep;
        if same_step {
            check_size("final_obs", out.final_obs.len(), n * d)?;
            check_size("final_mask", out.final_mask.len(), n)?;
        }
        let mut finals = out.final_obs.chunks_mut(d.max(1));
        let mut masks = out.final_mask.iter_mut();
        let mut slots: Vec<Slot<'_>> = out
            .obs
            .chunks_mut(d)
            .zip(actions.chunks(ACTION_SIZE))
            .zip(out.rewards.iter_mut())
            .zip(out.terminated.iter_mut().zip(out.truncated.iter_mut()))
            .map(|(((obs, action), reward), (terminated, truncated))| Slot {
                obs,
                action,
                reward,
                terminated,
                truncated,
                final_obs: if same_step { finals.next() } else { None },
                final_mask: if same_step { masks.next() } else { None },
            })
            .collect();
        let (envs, pending, pool) = (&mut self.envs, &mut self.pending, &self.pool);
        let (mode, sim, lanes) = (self.mode, &*self.sim, self.lanes);
        let work = move || match lanes {
            None => envs
                .par_iter_mut()
                .zip(pending.par_iter_mut())
                .zip(slots.par_iter_mut())
                .with_min_len(8)
                .for_each(|((env, pending), slot)| step_one(env, pending, slot, mode)),
            Some(lp) => envs
                .par_chunks_mut(LANES)
                .zip(pending.par_chunks_mut(LANES))
                .zip(slots.par_chunks_mut(LANES))
                .with_min_len(2)
                .for_each_init(
                    || [Transition::empty(); LANES],
                    |scratch, ((envs, pending), slots)| {
                        step_lanes(sim, &lp, envs, pending, slots, mode, scratch)
                    },
                ),
        };
        run_in(pool, work);
        Ok(())
    }
}

/// Run `f` on `pool`, or on rayon's global pool.
fn run_in<R: Send>(pool: &Option<rayon::ThreadPool>, f: impl FnOnce() -> R + Send) -> R {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// What a step the environment refused reads as. Sizes were checked and every environment
/// stepped is live (ended ones were reset), so no step is refused; an impossible refusal reads
/// as a terminated episode.
const REFUSED: Step = Step {
    reward: 0.0,
    position_error_m: f64::NAN,
    terminated: true,
    truncated: false,
};

/// One environment's share of [`VecEnv::step`] on the scalar path.
fn step_one(env: &mut Env, pending: &mut bool, s: &mut Slot<'_>, mode: Autoreset) {
    if reset_pending(env, pending, s, mode) {
        return;
    }
    let step = env.step(s.action, s.obs).unwrap_or(REFUSED);
    finish(env, pending, s, mode, step);
}

/// Up to [`LANES`] environments' share of [`VecEnv::step`] on the lane path: each step begun
/// alone, their periods integrated together (`period::integrate_lanes`, the same numbers as
/// each environment's own), each step ended alone.
/// `scratch` holds the lanes' transitions (written, never read: see `Env::step_begin`).
fn step_lanes(
    sim: &Simulation,
    lp: &LanePlant,
    envs: &mut [Env],
    pending: &mut [bool],
    slots: &mut [Slot<'_>],
    mode: Autoreset,
    scratch: &mut [Transition; LANES],
) {
    let mut begun: [Option<Begun>; LANES] = core::array::from_fn(|_| None);
    for (j, ((env, pending), s)) in envs
        .iter_mut()
        .zip(pending.iter_mut())
        .zip(slots.iter_mut())
        .enumerate()
    {
        if reset_pending(env, pending, s, mode) {
            continue;
        }
        match env.step_begin(s.action, &mut scratch[j]) {
            Ok(b) => begun[j] = Some(b),
            Err(_) => finish(env, pending, s, mode, REFUSED),
        }
    }
    {
        let mut each = envs.iter_mut().zip(begun.iter_mut());
        let mut jobs: [Option<LaneJob<'_>>; LANES] = core::array::from_fn(|_| {
            each.next()
                .and_then(|(env, b)| b.as_mut().and_then(|b| env.lane_job(b)))
        });
        integrate_lanes(sim, lp, &mut jobs);
    }
    for (j, ((env, pending), s)) in envs
        .iter_mut()
        .zip(pending.iter_mut())
        .zip(slots.iter_mut())
        .enumerate()
    {
        if let Some(b) = begun[j].take() {
            let step = env.step_end(b, s.obs, &mut scratch[j]);
            finish(env, pending, s, mode, step);
        }
    }
}

/// [`Autoreset::NextStep`]: reset an environment that ended last call (true if it did).
fn reset_pending(env: &mut Env, pending: &mut bool, s: &mut Slot<'_>, mode: Autoreset) -> bool {
    if mode == Autoreset::NextStep && *pending {
        env.reset(None, s.obs);
        *s.reward = 0.0;
        *s.terminated = false;
        *s.truncated = false;
        *pending = false;
        return true;
    }
    false
}

/// Write the result of an environment's `step` into its slots and autoreset as `mode` says.
fn finish(env: &mut Env, pending: &mut bool, s: &mut Slot<'_>, mode: Autoreset, step: Step) {
    *s.reward = step.reward;
    *s.terminated = step.terminated;
    *s.truncated = step.truncated;
    let ended = step.terminated || step.truncated;
    match mode {
        Autoreset::NextStep => *pending = ended,
        Autoreset::SameStep => {
            if let Some(m) = s.final_mask.as_deref_mut() {
                *m = ended;
            }
            if ended {
                if let Some(f) = s.final_obs.as_deref_mut() {
                    f.copy_from_slice(s.obs);
                }
                env.reset(None, s.obs);
            }
        }
    }
}
