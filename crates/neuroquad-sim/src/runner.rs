//! The closed loop. The runner owns the clock (Drake's rule: nothing else keeps time): each
//! control step it applies due mass events, measures the state (plus sensor noise), asks the
//! controller for thrusts with the reference window `k, k+1, k+2`, limits them to what the rotors
//! can give, holds them over the period while RK4 integrates the truth plant in sub-steps
//! (turbulence held over the period, mean wind and gusts evaluated per sub-step), advances the
//! turbulence, and checks the new state.
//!
//! Logging is an [`Observer`] (argmin's pattern): the runner hands each step's record to it and
//! knows nothing about files. The loop itself does not allocate.

use crate::controllers::{self, BoxedController};
use crate::error::ConfigError;
use crate::metrics::{Metrics, MetricsReport};
use crate::plant::{MassProps, Plant};
use crate::scenario::Scenario;
use crate::trajectory::Reference;
use crate::wind::Wind;
use nalgebra::Vector3;
use neuroquad_core::model::Trig;
use neuroquad_core::params::Params;
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::{State, Thrusts};
use neuroquad_core::Controller;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::time::Instant;

/// Telemetry signals a controller may expose; the runner keeps them in a fixed buffer so the
/// loop does not allocate. Further signals are not recorded.
pub const MAX_TELEMETRY: usize = 256;

/// Everything known about one control step, handed to the observer.
#[derive(Debug, Clone, Copy)]
pub struct StepRecord<'a> {
    /// Step index.
    pub k: usize,
    /// Time `k Ts`, s.
    pub t: f64,
    /// The plant's true state at `t` (before sensor noise).
    pub state: &'a State,
    /// The reference at `k`.
    pub reference: &'a RefPoint,
    /// Thrusts applied over `[t, t + Ts)`, N.
    pub thrusts: &'a Thrusts,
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
    /// The controller's telemetry after this step (names from `Controller::telemetry_names`).
    pub telemetry: &'a [f64],
    /// The identifier's prediction of this state, made at `k - 1` (if it has one).
    pub predicted: Option<&'a State>,
}

/// Receives each step of a run (loggers, live viewers). The default methods do nothing.
pub trait Observer {
    /// Called once before the first step with the controller's telemetry names.
    fn on_start(&mut self, _telemetry_names: &[&'static str]) {}
    /// Called once per control step, in order.
    fn on_step(&mut self, _record: &StepRecord<'_>) {}
    /// False when the observer ignores every step: the runner then skips the work that only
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

/// Where the time of a run went, s (wall clock).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct CostSplit {
    /// Integrating the truth plant (and advancing the wind).
    pub plant_s: f64,
    /// Inside `Controller::step` (identifier + control law + mixer).
    pub controller_s: f64,
    /// Everything else: reference, metrics, observer.
    pub other_s: f64,
}

/// How a run ended.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The metrics over the steps that were flown.
    pub metrics: MetricsReport,
    /// True when every step was flown.
    pub completed: bool,
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
    /// Control steps flown.
    pub steps: usize,
    /// Simulated time flown, s.
    pub sim_s: f64,
    /// Wall-clock time of the loop, s.
    pub wall_s: f64,
    /// Where the wall time went.
    pub cost: CostSplit,
}

/// Split a run's seed into independent streams (wind, sensors, controller initial values), so
/// turning one source on or off does not change the others' numbers. SplitMix64.
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Seed streams.
pub mod stream {
    /// Turbulence.
    pub const WIND: u64 = 1;
    /// Sensor noise.
    pub const SENSORS: u64 = 2;
    /// Controller initial values (RHONN weights).
    pub const CONTROLLER: u64 = 3;
}

/// A validated scenario made ready to fly: plant, reference table, initial state.
#[derive(Debug, Clone)]
pub struct Simulation {
    scenario: Scenario,
    params: Params,
    plant: Plant,
    reference: Reference,
    initial: State,
    /// The wind at t = 0, seeded from the run's seed; each run flies a fresh copy.
    wind: Wind,
    steps: usize,
}

impl Simulation {
    /// Validate the scenario and build the reference for the whole run.
    pub fn new(scenario: Scenario) -> Result<Self, ConfigError> {
        scenario.validate()?;
        let params = scenario.params();
        let steps = scenario.steps();
        let ts = params.ts;
        let start = scenario.trajectory.start_point(ts);
        let off = Vector3::from(scenario.initial.offset_m);
        let start = RefPoint::hold(
            start.pos + off,
            start.yaw + scenario.initial.yaw_offset_deg.to_radians(),
        );
        let reference = Reference::new(&scenario.trajectory, ts, steps, &start)
            .map_err(|e| e.within("trajectory"))?;
        let wind = Wind::new(&scenario.wind, derive_seed(scenario.seed, stream::WIND))
            .map_err(|e| e.within("wind"))?;
        let plant = Plant::new(params, scenario.plant.clone());
        Ok(Simulation {
            initial: State::at_rest(start.pos, start.yaw),
            wind,
            params,
            plant,
            reference,
            steps,
            scenario,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The nominal parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The truth plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The reference table.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// Number of control steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The controller this scenario names (or `override_name`), seeded from the run's seed.
    pub fn controller(&self, override_name: Option<&str>) -> Result<BoxedController, ConfigError> {
        let name = override_name
            .or(self.scenario.controller.name.as_deref())
            .unwrap_or(controllers::DEFAULT);
        controllers::build(
            name,
            self.params,
            derive_seed(self.scenario.seed, stream::CONTROLLER),
        )
    }

    /// Fly the whole scenario with `controller`, reporting each step to `observer`.
    pub fn run(&self, controller: &mut dyn Controller, observer: &mut dyn Observer) -> RunOutcome {
        let wall = Instant::now();
        let ts = self.params.ts;
        let substeps = self.scenario.plant.substeps;
        let h = ts / substeps as f64;
        let seed = self.scenario.seed;
        let mut wind = self.wind.clone();
        let mut noise_rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, stream::SENSORS));
        let sensors = &self.scenario.sensors;
        let noisy = !sensors.is_noiseless();

        let nominal = self.plant.nominal_mass_props();
        let mut mp = nominal;
        let mut metrics = Metrics::new(self.scenario.settle_s, mp.mass);
        let mut next_event = 0;

        let names = controller.telemetry_names();
        let mut telemetry = [0.0f64; MAX_TELEMETRY];
        let n_tel = names.len().min(MAX_TELEMETRY);
        // The observer sees exactly the signals that are recorded, so names and values line up.
        observer.on_start(&names[..n_tel]);

        let recording = observer.wants_steps();
        let mut x = self.initial;
        let mut trig = Trig::of(&x);
        let mut applied = Thrusts::uniform(self.params.hover_thrust_per_rotor());
        let mut predicted: Option<State> = None;
        let mut cost = CostSplit::default();
        let mut error = None;
        let mut flown = 0;

        for k in 0..self.steps {
            let t = k as f64 * ts;
            let t0 = Instant::now();
            while let Some(ev) = self.scenario.events.get(next_event) {
                // Events fire at the first control instant at or after their time.
                if ev.t_s > t + 1e-9 {
                    break;
                }
                mp = MassProps {
                    mass: nominal.mass * ev.mass_scale,
                    inertia: nominal.inertia.map(|i| i * ev.inertia_scale),
                };
                metrics.mass_changed(t, mp.mass);
                next_event += 1;
            }
            let measured = if noisy {
                measure(&x, sensors, &mut noise_rng)
            } else {
                x
            };
            let window = self.reference.window(k);
            let t1 = Instant::now();
            let cmd = controller.step(&measured, &window, &applied);
            let t2 = Instant::now();
            cost.controller_s += (t2 - t1).as_secs_f64();
            let cmd = match cmd {
                Ok(c) => c,
                Err(e) => {
                    error = Some(format!("controller refused at t = {t:.3} s: {e}"));
                    break;
                }
            };
            let thrusts = self.plant.limit_thrusts(&cmd.thrusts);
            // Clipping by the plant (a controller that ignored the limits) counts as saturation.
            let saturated = cmd.saturated || thrusts != cmd.thrusts;
            let reference = window.points[0];
            metrics.record(t, &x, &reference, &thrusts, saturated, predicted.as_ref());
            if recording {
                let wind_i = wind.velocity(t);
                let loads = self.plant.loads(&x, &thrusts, &wind_i);
                controller.telemetry(&mut telemetry[..n_tel]);
                observer.on_step(&StepRecord {
                    k,
                    t,
                    state: &x,
                    reference: &reference,
                    thrusts: &thrusts,
                    saturated,
                    mass: mp.mass,
                    wind_inertial: wind_i,
                    wind_body: loads.wind_body,
                    flap: loads.flap,
                    telemetry: &telemetry[..n_tel],
                    predicted: predicted.as_ref(),
                });
            }
            predicted = controller.predicted_next();
            let t3 = Instant::now();
            cost.other_s += (t1 - t0).as_secs_f64() + (t3 - t2).as_secs_f64();

            let mut failed = None;
            for s in 0..substeps {
                let ts_sub = t + s as f64 * h;
                let w = wind.velocity(ts_sub);
                x = self.plant.rk4_from(&mp, &x, &trig, &thrusts, &w, h);
                // Checked every sub-step, so the error reports where the state first went bad.
                if let Err(e) = self.plant.check(&x, ts_sub + h) {
                    failed = Some(e);
                    break;
                }
                // Computed once per sub-step: the next sub-step's first RK4 stage, the
                // turbulence airspeed below and the next control step all reuse it.
                trig = Trig::of(&x);
            }
            // Turbulence is sampled once per control period and held over its sub-steps (mean
            // and gusts are still evaluated at each sub-step's time). Its bandwidth, V/L, is
            // below 1 rad/s even for the short vertical scale at 10 ft, fifty times under the
            // 50 Hz sample rate, and the exact discretisation keeps the variance right at any
            // step; re-deriving the Dryden coefficients every sub-step cost a fifth of the loop.
            let t_end = t + ts;
            let v_inertial = trig.rotation() * x.velocity_body();
            wind.advance(ts, (wind.velocity(t_end) - v_inertial).norm());
            cost.plant_s += t3.elapsed().as_secs_f64();
            applied = thrusts;
            flown = k + 1;
            if let Some(e) = failed {
                error = Some(e.to_string());
                break;
            }
            if let Some(e) = self.lost(&x, &self.reference.point(k + 1), t + ts) {
                error = Some(e);
                break;
            }
        }
        let sim_s = flown as f64 * ts;
        RunOutcome {
            metrics: metrics.finish(sim_s),
            completed: error.is_none() && flown == self.steps,
            error,
            steps: flown,
            sim_s,
            wall_s: wall.elapsed().as_secs_f64(),
            cost,
        }
    }
}

impl Simulation {
    /// Whether the vehicle is lost (flipped or flown away) per the scenario's `[limits]`.
    fn lost(&self, x: &State, r: &RefPoint, t: f64) -> Option<String> {
        let lim = &self.scenario.limits;
        let tilt = (x.phi.cos() * x.theta.cos())
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        if tilt > lim.max_tilt_deg {
            return Some(format!(
                "vehicle lost at t = {t:.3} s: tilt {tilt:.1} deg exceeds limits.max_tilt_deg = {}",
                lim.max_tilt_deg
            ));
        }
        let e = (x.position() - r.pos).norm();
        if e > lim.max_position_error_m {
            return Some(format!(
                "vehicle lost at t = {t:.3} s: {e:.2} m from the reference exceeds limits.max_position_error_m = {}",
                lim.max_position_error_m
            ));
        }
        None
    }
}

/// The state as the sensors report it: the truth plus independent Gaussian noise per component.
fn measure(x: &State, s: &crate::scenario::SensorConfig, rng: &mut ChaCha8Rng) -> State {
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
