//! One control period of the truth plant: RK4 in equal steps over the period, the motor
//! command held over it and the wind sampled at each step's start (zero-order hold), every
//! step's end checked (finite, away from the Euler singularity) so an error names the instant
//! the state first went bad. Where the sensors sample is the [`Sampling`] the loop is given:
//!
//! | sampling | RK4 steps a period | the sensors |
//! | --- | --- | --- |
//! | [`Unsensed`] | `plant.rk4_substeps` (nothing samples between them) | none |
//! | [`AtEnds`] | `plant.substeps` | at each step's end |
//! | [`Dense`] | `plant.rk4_substeps`, below `plant.substeps` | at each sub-step instant a sensor samples at, inside a step on its dense output ([`crate::plant::dense`]; the accelerometer's force alone, [`crate::plant::Plant::specific_force_at`]) |
//!
//! The loop is written once and monomorphised per sampling, so the paths without sensors or
//! without a dense output compute nothing for one (no slope, no interpolant). Without sensors
//! [`integrate_lanes`] runs it for up to four episodes at once, their rigid bodies in the
//! SIMD lanes of [`crate::plant::lanes`] (the batch of learning environments takes it).
//!
//! The accelerometer's loads at a step's end are those of the next step's first RK4 stage when
//! its wind and delivered thrusts are the same (every step of a period but the first, without
//! gusts): a sampling hands them back ([`FirstStage`]) and that stage is not computed again.

use super::estimation::{Force, OnBoard};
use super::Simulation;
use crate::plant::lanes::{LaneInputs, LanePlant, LaneStates, LaneTrig, LANES};
use crate::plant::{dense, sincos, FirstStage, MassProps, PlantError, PlantInput, PlantState};
use crate::wind::Wind;
use nalgebra::Vector3;
use neuroquad_core::model::Trig;
use neuroquad_core::state::Thrusts;

/// Why a period stopped before its end.
#[derive(Debug)]
pub(crate) enum Stop {
    /// The plant left its domain.
    Plant(PlantError),
    /// The on-board estimator refused an input (its reason).
    Estimator(String),
}

/// One RK4 step just taken, as a [`Sampling`] sees it.
pub(super) struct Step<'a> {
    /// The global index of the sub-step instant the step starts at (`k substeps + i per`).
    pub n0: u64,
    /// Its start time, s.
    pub t0: f64,
    /// Its length, s.
    pub h: f64,
    /// The sub-step instants it spans (`plant.substeps` over the steps a period).
    pub per: usize,
    /// The state at its start ([`Sampling::DENSE`] only; else the end, which nothing reads).
    pub start: &'a PlantState,
    /// The slope at its start, RK4's first stage ([`Sampling::DENSE`] only; else the end).
    pub slope0: &'a PlantState,
    /// The state at its end.
    pub end: &'a PlantState,
    /// The sines and cosines of `end`'s attitude.
    pub trig: &'a Trig,
    /// The command and wind held over it.
    pub input: &'a PlantInput,
}

/// Where the sensors sample during a period's RK4 steps.
pub(super) trait Sampling {
    /// Whether a step's first-stage slope is needed (the dense output's start).
    const DENSE: bool;

    /// The sensors over `step`, in the simulation `s` with
    /// the true mass properties `mass`: the loads kept for the next step's first stage, or the
    /// estimator's refusal.
    fn after_step(
        &mut self,
        s: &Simulation,
        mass: &MassProps,
        step: &Step<'_>,
    ) -> Result<Option<FirstStage>, String>;
}

/// No sensors: nothing samples.
pub(super) struct Unsensed;

impl Sampling for Unsensed {
    const DENSE: bool = false;

    #[inline(always)]
    fn after_step(
        &mut self,
        _: &Simulation,
        _: &MassProps,
        _: &Step<'_>,
    ) -> Result<Option<FirstStage>, String> {
        Ok(None)
    }
}

/// The sensors and the filter at each RK4 step's end (one step a sub-step).
pub(super) struct AtEnds<'a>(pub &'a mut OnBoard);

impl Sampling for AtEnds<'_> {
    const DENSE: bool = false;

    #[inline(always)]
    fn after_step(
        &mut self,
        s: &Simulation,
        mass: &MassProps,
        st: &Step<'_>,
    ) -> Result<Option<FirstStage>, String> {
        let t = st.t0 + st.h;
        let n = st.n0 + 1;
        let mut kept = None;
        if let Some(due) = self.0.due(s, n) {
            let force = Force::AtStepEnd(&mut kept);
            self.0
                .after_substep(s, due, t, st.end, st.trig, st.input, mass, force)?;
        }
        Ok(kept)
    }
}

/// The sensors and the filter at every sub-step instant of RK4 steps spanning several
/// sub-steps each: inside a step on its dense output, at its end on the state itself.
pub(super) struct Dense<'a>(pub &'a mut OnBoard);

impl Sampling for Dense<'_> {
    const DENSE: bool = true;

    #[inline]
    fn after_step(
        &mut self,
        s: &Simulation,
        mass: &MassProps,
        st: &Step<'_>,
    ) -> Result<Option<FirstStage>, String> {
        let plant = &s.plant;
        let per = st.per;
        let t_end = st.t0 + st.h;
        // The loads at the step's end: its IMU sample, the dense output's end slope and the
        // next step's first stage.
        let (f_end, kept) = plant.specific_force_keeping(mass, t_end, st.end, st.trig, st.input);
        let slope1 = plant.slope(mass, t_end, st.end, st.trig, st.input, kept.as_ref());
        let fine = st.h / per as f64;
        // The state at the instants inside the step, one scratch written in place.
        let mut x = PlantState::default();
        for j in 1..per {
            let n = st.n0 + j as u64;
            let Some(due) = self.0.due(s, n) else {
                continue;
            };
            let theta = j as f64 / per as f64;
            dense::hermite_into(&mut x, st.start, st.slope0, st.end, &slope1, theta, st.h);
            x.actuators = plant
                .actuators()
                .state_at(&st.start.actuators, &st.input.command, j);
            let trig = sincos::trig_of(&x.body);
            let at = st.t0 + j as f64 * fine;
            self.0
                .after_substep(s, due, at, &x, &trig, st.input, mass, Force::Inside)?;
        }
        let n = st.n0 + per as u64;
        if let Some(due) = self.0.due(s, n) {
            let force = Force::Known(f_end);
            self.0
                .after_substep(s, due, t_end, st.end, st.trig, st.input, mass, force)?;
        }
        Ok(kept)
    }
}

/// Control period `k` of `s` under the motor `command` in `steps` RK4 steps from `state`
/// (`trig` its attitude's sines and cosines, both advanced to the period's end or to the step
/// that stopped it), the sensors sampled by `sampling`: the inertial wind at the period's
/// start, and why it stopped if it did.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn integrate<P: Sampling>(
    s: &Simulation,
    state: &mut PlantState,
    trig: &mut Trig,
    mass: &MassProps,
    wind: &Wind,
    k: usize,
    command: &Thrusts,
    steps: usize,
    mut sampling: P,
) -> (Vector3<f64>, Result<(), Stop>) {
    let plant = &s.plant;
    let substeps = s.scenario.plant.substeps;
    let per = substeps / steps;
    let h = s.params.ts / steps as f64;
    let t = k as f64 * s.params.ts;
    let mut wind_at_t = Vector3::zeros();
    // The accelerometer's loads at the previous step's end (the next first stage's).
    let mut first = None;
    // A dense output's step start and its slope, written in place each step (nothing reads
    // them without one).
    let (mut start, mut slope) = (PlantState::default(), PlantState::default());
    for i in 0..steps {
        let t0 = t + i as f64 * h;
        let input = PlantInput {
            command: *command,
            wind: plant.air().sample(wind, t0),
        };
        if i == 0 {
            wind_at_t = input.wind;
        }
        if P::DENSE {
            start.copy_from(state);
            plant.rk4_in_place_with_slope(
                mass,
                t0,
                state,
                trig,
                &input,
                h,
                first.as_ref(),
                &mut slope,
            );
        } else {
            plant.rk4_in_place(mass, t0, state, trig, &input, h, first.as_ref());
        }
        if let Err(e) = plant.check(state, t0 + h) {
            return (wind_at_t, Err(Stop::Plant(e)));
        }
        // Computed once per step: the next step's first RK4 stage, the sensors, the turbulence
        // airspeed and the next control step all reuse it.
        *trig = sincos::trig_of(&state.body);
        let (start, slope0) = if P::DENSE {
            (&start, &slope)
        } else {
            (&*state, &*state)
        };
        let step = Step {
            n0: (k * substeps + i * per) as u64,
            t0,
            h,
            per,
            start,
            slope0,
            end: state,
            trig,
            input: &input,
        };
        match sampling.after_step(s, mass, &step) {
            Ok(kept) => first = kept,
            Err(e) => return (wind_at_t, Err(Stop::Estimator(e))),
        }
    }
    (wind_at_t, Ok(()))
}

/// One episode's share of [`integrate_lanes`] (`Episode::lane_job`): what [`integrate`] reads
/// and writes of it without sensors, and where its result goes.
pub(crate) struct LaneJob<'a> {
    pub(crate) state: &'a mut PlantState,
    pub(crate) trig: &'a mut Trig,
    pub(crate) mass: &'a MassProps,
    pub(crate) wind: &'a Wind,
    /// The period's step index.
    pub(crate) k: usize,
    /// The motor command held over the period.
    pub(crate) command: Thrusts,
    /// [`integrate`]'s result: the inertial wind at the period's start, and why it stopped.
    pub(crate) out: &'a mut (Vector3<f64>, Result<(), Stop>),
}

/// [`integrate`] without sensors ([`Unsensed`]) of up to [`LANES`] episodes of `s` at once,
/// their rigid bodies in the lanes of `lp` ([`crate::plant::lanes`]): each job's state, sines
/// and cosines and result are [`integrate`]'s, bit for bit. The wind is sampled per episode,
/// as [`integrate`] does (once a period when no job's wind has gusts: it holds); each step's end is checked for all lanes at once
/// ([`LaneStates::all_pass_check`]) and per episode only when one may fail, and the states and
/// sines and cosines are written back once, at the period's end. An episode whose step fails
/// keeps that step's state and the sines and cosines of the one before, and its lane runs on
/// unread.
/// Lanes without a job carry a copy of the first job's.
pub(crate) fn integrate_lanes(
    s: &Simulation,
    lp: &LanePlant,
    jobs: &mut [Option<LaneJob<'_>>; LANES],
) {
    let Some(first) = jobs.iter().position(Option::is_some) else {
        return;
    };
    let plant = &s.plant;
    let ts = s.params.ts;
    let steps = s.scenario.plant.rk4_steps();
    let h = ts / steps as f64;
    let src: [usize; LANES] = core::array::from_fn(|i| if jobs[i].is_some() { i } else { first });
    let mut live: [bool; LANES] = core::array::from_fn(|i| jobs[i].is_some());
    let (mut x, mut trig, mut u) = {
        let js: [&LaneJob<'_>; LANES] =
            core::array::from_fn(|i| jobs[src[i]].as_ref().expect("a lane's source holds a job"));
        let x = LaneStates::gather(js.map(|j| &j.state.body));
        let trig = LaneTrig::gather(js.map(|j| &*j.trig));
        let mut u = LaneInputs::default();
        for (i, j) in js.iter().enumerate() {
            u.set(i, j.mass, &[0.0; 3], &j.command);
        }
        (x, trig, u)
    };
    // Without gusts every job's wind holds over the period: sampled at its start only (the
    // same numbers as sampling each step).
    let held = jobs.iter().flatten().all(|j| j.wind.is_held());
    for step in 0..steps {
        for i in 0..LANES {
            if step > 0 && held {
                break;
            }
            let Some(j) = jobs[src[i]].as_mut() else {
                continue;
            };
            let t0 = j.k as f64 * ts + step as f64 * h;
            let w = plant.air().sample(j.wind, t0);
            if step == 0 && src[i] == i {
                j.out.0 = w;
            }
            for c in 0..3 {
                u.wind[c][i] = w[c];
            }
        }
        let before = trig;
        let passed;
        (trig, passed) = lp.rk4_checked(&mut x, &trig, &u, h);
        // Every lane passes the check (the usual case): each live job takes the last step's
        // state and sines and cosines once, after the loop.
        if passed {
            continue;
        }
        for i in 0..LANES {
            let Some(j) = jobs[i].as_mut().filter(|_| live[i]) else {
                continue;
            };
            let t0 = j.k as f64 * ts + step as f64 * h;
            j.state.body = x.lane(i);
            j.state.actuators.thrust = j.command.0;
            if let Err(e) = plant.check(j.state, t0 + h) {
                // The failed step's state, the sines and cosines of the one before.
                *j.trig = before.lane(i);
                *j.out = (j.out.0, Err(Stop::Plant(e)));
                live[i] = false;
            }
        }
        if !live.contains(&true) {
            break;
        }
    }
    for i in 0..LANES {
        if let Some(j) = jobs[i].as_mut().filter(|_| live[i]) {
            j.state.body = x.lane(i);
            j.state.actuators.thrust = j.command.0;
            *j.trig = trig.lane(i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::builtin;
    use neuroquad_core::state::State;

    fn bits(x: &State) -> [u64; 12] {
        x.to_array().map(f64::to_bits)
    }

    fn trig_bits(t: &Trig) -> [u64; 6] {
        [t.sf, t.cf, t.st, t.ct, t.sp, t.cp].map(f64::to_bits)
    }

    /// Lanes that fly, lanes whose step fails at a sub-step inside the period (pitch through
    /// the singularity, a non-finite rate) and an empty lane: every job's state, sines and
    /// cosines, wind and stop are those of the scalar loop.
    #[test]
    fn lanes_equal_the_scalar_loop_through_failures_and_holes() {
        let sim = Simulation::new(builtin("circle_wind").unwrap().unwrap()).unwrap();
        let lp = sim.plant.lane_plant().unwrap();
        let steps = sim.scenario.plant.rk4_steps();
        let start = *sim.initial_state();
        let fast_pitch = State {
            theta: 1.5,
            q: 10.0,
            ..start
        };
        let bad_rate = State {
            p: f64::NAN,
            ..start
        };
        let drifting = State {
            phi: 0.3,
            psi: 2.0,
            u: 3.0,
            r: 1.0,
            ..start
        };
        let wind = sim.wind.clone();
        let mass = sim.plant.nominal_mass_props();
        let command = Thrusts([3.0, 4.0, 5.0, 6.0]);
        for (case, bodies) in [
            [Some(start), Some(fast_pitch), None, Some(drifting)],
            [None, Some(bad_rate), Some(drifting), Some(fast_pitch)],
            [Some(fast_pitch), None, None, None],
        ]
        .into_iter()
        .enumerate()
        {
            for k in [0, 7] {
                let mut states: [PlantState; LANES] =
                    core::array::from_fn(|i| sim.plant.initial_state(bodies[i].unwrap_or(start)));
                let mut trigs: [Trig; LANES] = core::array::from_fn(|i| Trig::of(&states[i].body));
                let mut outs: [(Vector3<f64>, Result<(), Stop>); LANES] =
                    core::array::from_fn(|_| (Vector3::zeros(), Ok(())));
                let want: Vec<_> = (0..LANES)
                    .map(|i| {
                        let (mut s, mut t) = (states[i], trigs[i]);
                        let out = integrate(
                            &sim, &mut s, &mut t, &mass, &wind, k, &command, steps, Unsensed,
                        );
                        (s, t, out.0, format!("{:?}", out.1))
                    })
                    .collect();
                {
                    let mut each = states.iter_mut().zip(trigs.iter_mut()).zip(outs.iter_mut());
                    let mut jobs: [Option<LaneJob<'_>>; LANES] = core::array::from_fn(|i| {
                        let ((state, trig), out) = each.next().unwrap();
                        bodies[i].map(|_| LaneJob {
                            state,
                            trig,
                            mass: &mass,
                            wind: &wind,
                            k,
                            command,
                            out,
                        })
                    });
                    integrate_lanes(&sim, &lp, &mut jobs);
                }
                for i in (0..LANES).filter(|i| bodies[*i].is_some()) {
                    let (s, t, w, stop) = &want[i];
                    let at = format!("case {case}, k {k}, lane {i}");
                    assert_eq!(bits(&states[i].body), bits(&s.body), "{at}");
                    assert_eq!(states[i].actuators, s.actuators, "{at}");
                    assert_eq!(trig_bits(&trigs[i]), trig_bits(t), "{at}");
                    assert_eq!(outs[i].0, *w, "{at}");
                    assert_eq!(format!("{:?}", outs[i].1), *stop, "{at}");
                }
                let stopped = want.iter().filter(|w| w.3 != "Ok(())").count();
                assert!(stopped >= 1, "case {case}: no lane failed");
            }
        }
    }
}
