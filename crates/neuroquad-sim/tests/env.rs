//! The learning environments: a batch equals its environments stepped one by one (whatever the
//! thread count, across autoresets), seeds reproduce episodes, the rate-action loop contracts
//! by its designed pole on the truth plant, and reward, termination and truncation follow the
//! task's documented rules; the ideal world's batch gives its recorded bytes (speed work on the
//! plant and the task keeps them). Also: a run kept in memory writes the same folder as `fly`.

use neuroquad_core::rate::RateGains;
use neuroquad_sim::env::{
    ActionMode, Autoreset, Env, EnvError, StepBuffers, TaskConfig, VecEnv, ACTION_SIZE,
};
use neuroquad_sim::eval::recorded::record;
use neuroquad_sim::eval::run::{fly, RunFiles};
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::{Scenario, Simulation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

fn circle() -> Arc<Simulation> {
    let sc = load(&ScenarioSource::Builtin("circle_wind".into()), &[]).unwrap();
    Arc::new(Simulation::new(sc).unwrap())
}

fn hover() -> Arc<Simulation> {
    let sc = Scenario::from_toml(
        r#"
        name = "hover"
        duration_s = 20.0
        [trajectory.path]
        kind = "hover"
        position_m = [0.0, 0.0, 1.0]
        "#,
    )
    .unwrap();
    Arc::new(Simulation::new(sc).unwrap())
}

/// Random actions near hover, from a fixed stream: episodes end by the step limit and, with
/// the wider spread, by crashes.
fn actions(rng: &mut ChaCha8Rng, n: usize, spread: f32) -> Vec<f32> {
    (0..n * ACTION_SIZE)
        .map(|_| rng.random_range(-spread..spread))
        .collect()
}

struct Batch {
    obs: Vec<f32>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    final_obs: Vec<f32>,
    final_mask: Vec<bool>,
}

impl Batch {
    fn new(n: usize, d: usize) -> Self {
        Batch {
            obs: vec![0.0; n * d],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            final_obs: vec![0.0; n * d],
            final_mask: vec![false; n],
        }
    }

    fn buffers(&mut self) -> StepBuffers<'_> {
        StepBuffers {
            obs: &mut self.obs,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            final_obs: &mut self.final_obs,
            final_mask: &mut self.final_mask,
        }
    }
}

fn task(max_steps: usize, action: ActionMode) -> TaskConfig {
    TaskConfig {
        max_steps: Some(max_steps),
        action,
        ..TaskConfig::raw()
    }
}

#[test]
fn a_batch_equals_its_environments_stepped_one_by_one() {
    let sim = circle();
    // More environments than rayon's smallest split (8) on every thread count below.
    let (n, steps) = (19, 70);
    for action in [
        ActionMode::RotorThrusts,
        ActionMode::named("rates").unwrap(),
    ] {
        let cfg = task(25, action);
        let mut single: Vec<Env> = (0..n)
            .map(|_| Env::new(sim.clone(), cfg.clone()).unwrap())
            .collect();
        let d = single[0].observation_size();
        let mut expected_obs = vec![0.0f32; n * d];
        for (i, env) in single.iter_mut().enumerate() {
            env.reset(Some(40 + i as u64), &mut expected_obs[i * d..(i + 1) * d]);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let plan: Vec<Vec<f32>> = (0..steps).map(|_| actions(&mut rng, n, 0.6)).collect();

        // The reference: one by one, NEXT_STEP autoreset done by hand.
        let mut want = Vec::new();
        let mut pending = vec![false; n];
        let mut ended = 0;
        for a in &plan {
            let mut b = Batch::new(n, d);
            for i in 0..n {
                let o = &mut b.obs[i * d..(i + 1) * d];
                if pending[i] {
                    single[i].reset(None, o);
                    pending[i] = false;
                    continue;
                }
                let s = single[i].step(&a[i * 4..(i + 1) * 4], o).unwrap();
                (b.rewards[i], b.terminated[i], b.truncated[i]) =
                    (s.reward, s.terminated, s.truncated);
                pending[i] = s.terminated || s.truncated;
                ended += pending[i] as usize;
            }
            want.push(b);
        }
        assert!(ended >= n * 2, "the plan must cross episode ends ({ended})");

        for threads in [Some(1), Some(2), Some(3), None] {
            let mut v =
                VecEnv::new(sim.clone(), cfg.clone(), n, Autoreset::NextStep, threads).unwrap();
            let mut b = Batch::new(n, d);
            v.reset(Some(40), &mut b.obs).unwrap();
            assert_eq!(b.obs, expected_obs, "reset, {threads:?} threads");
            for (k, (a, w)) in plan.iter().zip(&want).enumerate() {
                v.step(a, b.buffers()).unwrap();
                let bits = |x: &[f32]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&b.obs), bits(&w.obs), "obs at step {k}, {threads:?}");
                assert_eq!(b.rewards, w.rewards, "rewards at step {k}");
                assert_eq!(b.terminated, w.terminated, "terminated at step {k}");
                assert_eq!(b.truncated, w.truncated, "truncated at step {k}");
            }
        }
    }
}

#[test]
fn same_step_autoreset_returns_the_next_episode_and_keeps_the_final_observation() {
    let sim = circle();
    let cfg = task(10, ActionMode::RotorThrusts);
    let n = 3;
    let mut v = VecEnv::new(sim.clone(), cfg.clone(), n, Autoreset::SameStep, None).unwrap();
    let mut single = Env::new(sim, cfg).unwrap();
    let d = single.observation_size();
    let mut b = Batch::new(n, d);
    v.reset(Some(3), &mut b.obs).unwrap();
    let mut one = vec![0.0f32; d];
    single.reset(Some(3), &mut one);
    let hover = vec![0.0f32; n * 4];
    for k in 0..10 {
        v.step(&hover, b.buffers()).unwrap();
        let s = single.step(&hover[..4], &mut one).unwrap();
        assert_eq!(b.truncated[0], s.truncated, "step {k}");
        assert_eq!(b.rewards[0], s.reward);
        if k < 9 {
            assert_eq!(&b.obs[..d], &one[..]);
            assert!(!b.final_mask.iter().any(|m| *m));
        }
    }
    // Step 10 ended every episode: its final observation is kept, the next one is returned.
    assert!(b.final_mask.iter().all(|m| *m));
    assert_eq!(&b.final_obs[..d], &one[..]);
    single.reset(None, &mut one);
    assert_eq!(&b.obs[..d], &one[..]);
}

#[test]
fn seeds_reproduce_episodes_and_distinct_seeds_differ() {
    let sim = circle();
    let fly = |seed: Option<u64>, env: &mut Env| -> Vec<f32> {
        let mut o = vec![0.0f32; env.observation_size()];
        env.reset(seed, &mut o);
        for _ in 0..100 {
            let s = env.step(&[0.0; 4], &mut o).unwrap();
            assert!(!s.terminated && !s.truncated);
        }
        o
    };
    let mut env = Env::new(sim.clone(), TaskConfig::raw()).unwrap();
    let a = fly(Some(11), &mut env);
    let b = fly(Some(11), &mut env);
    let c = fly(Some(12), &mut env);
    assert_eq!(a, b);
    assert_ne!(a, c, "the turbulence is seeded");
    // The unseeded resets after a seeded one are a fixed stream.
    let after: Vec<Vec<f32>> = (0..2).map(|_| fly(None, &mut env)).collect();
    let again = fly(Some(12), &mut env);
    assert_eq!(again, c);
    assert_eq!(fly(None, &mut env), after[0]);
    assert_ne!(after[0], after[1]);
}

#[test]
fn the_rate_action_contracts_the_rate_error_by_the_designed_pole() {
    let sim = hover();
    let gains = RateGains::DEFAULT;
    let cfg = task(
        100,
        ActionMode::CollectiveRates {
            max_rates: [1.0; 3],
            gains,
            collective_span: None,
        },
    );
    let mut env = Env::new(sim.clone(), cfg).unwrap();
    let mut o = vec![0.0f32; env.observation_size()];
    env.reset(None, &mut o);
    let want = [0.3, -0.2, 0.25];
    let mut err: Vec<[f64; 3]> = Vec::new();
    for _ in 0..6 {
        let b = env.episode().state().body;
        err.push([b.p - want[0], b.q - want[1], b.r - want[2]]);
        env.step(&[0.0, 0.3, -0.2, 0.25], &mut o).unwrap();
    }
    for i in 0..3 {
        let pole = gains.pole(i, sim.params().ts);
        for (k, pair) in err.windows(2).enumerate() {
            let ratio = pair[1][i] / pair[0][i];
            // The truth plant integrates the held moment with RK4 while the rates change: the
            // gyroscopic cancellation is exact only at the sample. Measured: within 1.0e-3.
            assert!(
                (ratio - pole).abs() < 2e-3,
                "axis {i} step {k}: {ratio} vs {pole}"
            );
        }
    }
}

#[test]
fn reward_termination_and_truncation_follow_the_task() {
    let sim = hover();
    // Hover thrust on the reference: nothing to pay but the alive bonus (the vehicle starts at
    // rest on the hover point and the nominal hover thrust balances the true weight).
    let mut env = Env::new(sim.clone(), task(40, ActionMode::RotorThrusts)).unwrap();
    let mut o = vec![0.0f32; env.observation_size()];
    env.reset(None, &mut o);
    let s = env.step(&[0.0; 4], &mut o).unwrap();
    assert!((s.reward - 1.0).abs() < 1e-6, "{}", s.reward);
    assert!(!s.terminated && !s.truncated);
    for k in 1..40 {
        let s = env.step(&[0.0; 4], &mut o).unwrap();
        assert_eq!(s.truncated, k == 39, "step {k}");
    }
    assert!(matches!(
        env.step(&[0.0; 4], &mut o),
        Err(EnvError::NeedsReset(_))
    ));
    // No thrust: the vehicle falls until it is lost (terminated, charged the failure weight).
    let mut env = Env::new(sim.clone(), TaskConfig::raw()).unwrap();
    env.reset(None, &mut o);
    let mut last = None;
    for _ in 0..1000 {
        let s = env.step(&[-1.0; 4], &mut o).unwrap();
        if s.terminated || s.truncated {
            last = Some(s);
            break;
        }
    }
    let s = last.expect("the fall ends the episode");
    assert!(s.terminated && !s.truncated);
    assert!(s.reward < -9.0, "{}", s.reward);
    assert!(env
        .episode()
        .error()
        .unwrap()
        .contains("max_position_error_m"));
    // The observation layout: the tracking error of z is z - z_ref.
    let names = env.task().config().observation_names();
    let iz = names.iter().position(|n| n == "err_z").unwrap();
    let ref_z = sim.reference().point(env.episode().k()).pos.z;
    let z = env.episode().observation().state.z;
    assert!((f64::from(o[iz]) - (z - ref_z)).abs() < 1e-5);
    // A wrong-sized action is refused by name.
    env.reset(None, &mut o);
    let e = env.step(&[0.0; 3], &mut o).unwrap_err();
    assert_eq!(e.to_string(), "action: expected 4 numbers, got 3");
}

#[test]
fn the_reference_ahead_is_the_reference_at_its_offsets() {
    // The Rossler path, whose lazy reference is walked by cursors: across a checkpoint (256
    // steps) and past the end of the run, where the last point is held.
    let sc = load(
        &ScenarioSource::Builtin("rossler".into()),
        &[
            "duration_s=8".into(),
            "settle_s=1".into(),
            "events[0].t_s=6".into(),
            "events[1].t_s=7".into(),
            "limits.max_position_error_m=100".into(),
        ],
    )
    .unwrap();
    let sim = Arc::new(Simulation::new(sc).unwrap());
    let cfg = TaskConfig {
        lookahead: 4,
        lookahead_stride: 7,
        ..TaskConfig::raw()
    };
    let mut env = Env::new(sim.clone(), cfg).unwrap();
    let names = env.task().config().observation_names();
    let first = names.iter().position(|n| n == "ref1_dx").unwrap();
    let mut o = vec![0.0f32; env.observation_size()];
    env.reset(None, &mut o);
    let mut checked = 0;
    loop {
        let k = env.episode().k();
        let pos = env.episode().observation().state.position();
        for i in 1..=4 {
            let want = sim.reference().point(k + 7 * i).pos - pos;
            for j in 0..3 {
                let got = o[first + 3 * (i - 1) + j];
                assert_eq!(got, want[j] as f32, "k {k} point {i} axis {j}");
            }
        }
        checked += 1;
        let s = env.step(&[0.0; 4], &mut o).unwrap();
        if s.terminated || s.truncated {
            assert!(s.truncated, "{:?}", env.episode().error());
            break;
        }
    }
    assert_eq!(checked, 400);
}

#[test]
fn a_recorded_run_writes_the_folder_fly_writes() {
    let sc = load(
        &ScenarioSource::Builtin("circle_wind".into()),
        &["duration_s=15".into()],
    )
    .unwrap();
    let root = std::env::temp_dir().join(format!("neuroquad-recorded-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    for c in ["neural-smc", "se3"] {
        let flown = fly(sc.clone(), Some(c), &root.join("fly"), RunFiles::default()).unwrap();
        let flown_summary = flown.commit().unwrap();
        let sim = Simulation::new(sc.clone()).unwrap();
        let mut ctrl = sim.controller(Some(c)).unwrap();
        let run = record(&sim, ctrl.as_mut());
        run.write(&root.join("mem"), RunFiles::default()).unwrap();
        let read = |d: &str, f: &str| std::fs::read(root.join(d).join(f)).unwrap();
        assert_eq!(
            read("fly", "timeseries.csv"),
            read("mem", "timeseries.csv"),
            "{c}"
        );
        // Same summary but for the wall-clock fields.
        let mut a = flown_summary;
        let mut b = run.summary.clone();
        for s in [&mut a, &mut b] {
            s.wall_s = 0.0;
            s.steps_per_s = 0.0;
            s.cost_s = Default::default();
        }
        assert_eq!(a, b, "{c}");
        assert_eq!(run.table.rows(), 750);
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn sizes_past_their_maxima_are_refused_before_anything_is_allocated() {
    use neuroquad_sim::env::{MAX_ENVS, MAX_THREADS};
    let sim = circle();
    let field = |n: usize, threads: Option<usize>, cfg: TaskConfig| {
        VecEnv::new(sim.clone(), cfg, n, Autoreset::NextStep, threads)
            .map(|_| ())
            .map_err(|e| e.field)
    };
    let d = TaskConfig::raw;
    // 10^9 environments of 10.7 kB would ask for 10.7 TB; 10^4 threads would take minutes.
    assert_eq!(field(1_000_000_000, None, d()).unwrap_err(), "num_envs");
    assert_eq!(field(MAX_ENVS + 1, None, d()).unwrap_err(), "num_envs");
    assert_eq!(field(0, None, d()).unwrap_err(), "num_envs");
    assert_eq!(field(2, Some(10_000), d()).unwrap_err(), "threads");
    assert_eq!(field(2, Some(MAX_THREADS + 1), d()).unwrap_err(), "threads");
    assert_eq!(field(2, Some(2), d()), Ok(()));
    let look = |lookahead, lookahead_stride| TaskConfig {
        lookahead,
        lookahead_stride,
        ..TaskConfig::raw()
    };
    let env = |cfg| Env::new(sim.clone(), cfg).map(|_| ()).map_err(|e| e.field);
    assert_eq!(env(look(1_000_000_000, 10)).unwrap_err(), "lookahead");
    assert_eq!(
        env(look(3, 1_000_000_000_000)).unwrap_err(),
        "lookahead_stride"
    );
}

#[test]
fn the_furthest_look_ahead_resets_in_one_walk_of_the_reference() {
    use neuroquad_sim::env::{MAX_HORIZON_STEPS, MAX_LOOKAHEAD};
    // The largest look-ahead allowed: a reset is one walk of MAX_HORIZON_STEPS steps (a walk per
    // point would be 50 times that), and every point is where one cursor walked to.
    let cfg = TaskConfig {
        lookahead: MAX_LOOKAHEAD,
        lookahead_stride: MAX_HORIZON_STEPS / MAX_LOOKAHEAD,
        ..TaskConfig::raw()
    };
    let sim = circle();
    let mut env = Env::new(sim.clone(), cfg.clone()).unwrap();
    let mut o = vec![0.0f32; env.observation_size()];
    env.reset(Some(1), &mut o);
    // Point i minus point 1 (the vehicle's position cancels), against the reference itself;
    // the observation is f32 of metres-sized numbers.
    let reference = sim.reference();
    let s = cfg.lookahead_stride;
    let first = reference.point(s).pos;
    for i in [2usize, 50, MAX_LOOKAHEAD] {
        let want = reference.point(i * s).pos - first;
        let j = 19 + 3 * (i - 1);
        for axis in 0..3 {
            let got = f64::from(o[j + axis]) - f64::from(o[19 + axis]);
            assert!(
                (got - want[axis]).abs() < 1e-5,
                "point {i} axis {axis}: {got} vs {}",
                want[axis]
            );
        }
    }
}

#[test]
fn non_finite_actions_and_steps_before_reset_are_refused() {
    let sim = circle();
    let mut env = Env::new(sim.clone(), TaskConfig::raw()).unwrap();
    let mut o = vec![0.0f32; env.observation_size()];
    env.reset(Some(3), &mut o);
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let e = env.step(&[0.0, 0.0, bad, 0.0], &mut o).unwrap_err();
        assert!(
            matches!(&e, EnvError::NotFinite { what, .. } if what == "action[2]"),
            "{e:?}"
        );
    }
    // The refused steps flew nothing.
    assert_eq!(env.steps(), 0);
    assert!(env.step(&[0.0; 4], &mut o).is_ok());

    let n = 3;
    let mut v = VecEnv::new(sim.clone(), TaskConfig::raw(), n, Autoreset::NextStep, None).unwrap();
    let mut b = Batch::new(n, v.observation_size());
    assert!(matches!(
        v.step(&[0.0; 12], b.buffers()),
        Err(EnvError::NeedsReset(_))
    ));
    v.reset(Some(1), &mut b.obs).unwrap();
    let mut a = [0.0f32; 12];
    a[7] = f32::NAN;
    let e = v.step(&a, b.buffers()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "actions[1, 3]: must be a finite number (got NaN)"
    );
    assert!(v.step(&[0.0; 12], b.buffers()).is_ok());
}

#[test]
fn a_batch_refuses_a_seed_whose_environments_seeds_would_wrap() {
    let n = 3;
    let mut v = VecEnv::new(circle(), TaskConfig::raw(), n, Autoreset::NextStep, None).unwrap();
    let mut obs = vec![0.0f32; n * v.observation_size()];
    assert_eq!(v.max_seed(), u64::MAX - 2);
    let e = v.reset(Some(u64::MAX - 1), &mut obs).unwrap_err();
    assert!(matches!(e, EnvError::SeedTooLarge { .. }), "{e:?}");
    assert!(e.to_string().starts_with("seed:"), "{e}");
    v.reset(Some(u64::MAX - 2), &mut obs).unwrap();
    let seeds: Vec<u64> = v.envs().iter().map(|e| e.episode().seed()).collect();
    assert_eq!(seeds, [u64::MAX - 2, u64::MAX - 1, u64::MAX]);
}

/// The `learn` preset: every observation entry in [-1, 1] whatever the actions, the same seed
/// the same bytes (random start included), a start inside the stated ranges, distinct seeds
/// distinct starts.
#[test]
fn the_learn_task_observes_in_its_box_and_its_random_starts_follow_the_seed() {
    let sim = circle();
    let cfg = TaskConfig::default();
    assert_eq!(cfg.observation_size(), 23 + 3 * 3);
    assert_eq!(cfg.observation_names().len(), cfg.observation_size());
    let mut env = Env::new(sim.clone(), cfg.clone()).unwrap();
    let d = env.observation_size();
    let fly = |env: &mut Env, seed: u64| -> (Vec<u32>, neuroquad_core::state::State) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut o = vec![0.0f32; d];
        env.reset(Some(seed), &mut o);
        let start = env.episode().state().body;
        let mut bits = Vec::new();
        for _ in 0..200 {
            assert!(o.iter().all(|v| (-1.0..=1.0).contains(v)), "{o:?}");
            bits.extend(o.iter().map(|v| v.to_bits()));
            let s = env.step(&actions(&mut rng, 1, 1.0), &mut o).unwrap();
            if s.terminated || s.truncated {
                env.reset(None, &mut o);
            }
        }
        (bits, start)
    };
    let (a, sa) = fly(&mut env, 5);
    let (b, sb) = fly(&mut env, 5);
    let (c, sc) = fly(&mut env, 6);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    assert_ne!(a, c);
    let x0 = *sim.initial_state();
    for s in [sa, sc] {
        let r = &cfg.randomize;
        assert!((s.x - x0.x).abs() <= r.position_m && (s.z - x0.z).abs() <= r.position_m);
        assert!(s.phi.abs() <= r.attitude_deg.to_radians() && s.u.abs() <= r.velocity_m_s);
        assert!(s != x0);
    }
    // With no randomisation the start is the scenario's, byte for byte.
    env.set_randomization(neuroquad_sim::env::Randomization::NONE)
        .unwrap();
    let mut o = vec![0.0f32; d];
    env.reset(Some(5), &mut o);
    assert_eq!(env.episode().state().body, x0);
}

/// The task's limits end the episode on the true state at 1 m, and a step survived inside them
/// is worth more than ending: every reward of a live step is positive.
#[test]
fn the_learn_task_terminates_at_its_limits_and_pays_for_every_step_survived() {
    let sim = circle();
    let mut env = Env::new(sim.clone(), TaskConfig::default()).unwrap();
    let d = env.observation_size();
    let mut o = vec![0.0f32; d];
    let mut x = *sim.initial_state();
    x.x += 0.95;
    x.u = 1.0; // drifting out
    env.reset_from(Some(1), Some(&x), &mut o).unwrap();
    let mut rewards = Vec::new();
    let end = loop {
        let s = env.step(&[0.0; 4], &mut o).unwrap();
        rewards.push(s.reward);
        if s.terminated || s.truncated {
            break s;
        }
    };
    assert!(end.terminated && !end.truncated);
    assert!(
        end.position_error_m > 1.0 && end.position_error_m < 1.1,
        "{end:?}"
    );
    let why = env.episode().error().unwrap();
    assert!(why.contains("limits.max_position_error_m"), "{why}");
    let (last, live) = rewards.split_last().unwrap();
    assert!(
        !live.is_empty() && live.iter().all(|r| *r > 0.0),
        "{live:?}"
    );
    assert!(*last < 0.0);
    // Off: the scenario's own 20 m limit only.
    let cfg = TaskConfig {
        limits: None,
        ..TaskConfig::default()
    };
    let mut env = Env::new(sim, cfg).unwrap();
    env.reset_from(Some(1), Some(&x), &mut o).unwrap();
    for _ in 0..10 {
        assert!(!env.step(&[0.0; 4], &mut o).unwrap().terminated);
    }
}

/// A learn-task batch gives the same bytes on one, two and three threads (same-step autoreset:
/// the final observations and their mask too).
#[test]
fn a_learn_batch_is_the_same_on_any_thread_count() {
    let sim = circle();
    let n = 21;
    let run = |threads| {
        let mut v = VecEnv::new(
            sim.clone(),
            TaskConfig::default(),
            n,
            Autoreset::SameStep,
            Some(threads),
        )
        .unwrap();
        let d = v.observation_size();
        let mut b = Batch::new(n, d);
        v.reset(Some(9), &mut b.obs).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut out = Vec::new();
        for _ in 0..120 {
            v.step(&actions(&mut rng, n, 1.0), b.buffers()).unwrap();
            out.extend(b.obs.iter().map(|x| x.to_bits()));
            out.extend(b.rewards.iter().map(|x| x.to_bits() as u32));
            out.extend(b.final_obs.iter().map(|x| x.to_bits()));
            out.extend(b.final_mask.iter().map(|&m| m as u32));
        }
        out
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

/// Parameter randomisation: the true mass and inertia of each episode are drawn within their
/// spreads from the episode's seed (the same seed the same vehicle), and the vehicle flies
/// them (the heavier one sinks faster at the same collective).
#[test]
fn the_randomised_vehicle_follows_the_seed_and_flies_its_mass() {
    let sim = circle();
    let cfg = TaskConfig {
        randomize: neuroquad_sim::env::Randomization {
            mass: 0.3,
            inertia: 0.2,
            ..neuroquad_sim::env::Randomization::NONE
        },
        ..TaskConfig::default()
    };
    let mut env = Env::new(sim.clone(), cfg).unwrap();
    let mut o = vec![0.0f32; env.observation_size()];
    let nominal = sim.plant().nominal_mass_props();
    let mut seen = Vec::new();
    for seed in 0..8 {
        env.reset(Some(seed), &mut o);
        let m = *env.episode().mass();
        let (sm, si) = (m.mass / nominal.mass, m.inertia[0] / nominal.inertia[0]);
        assert!(
            (0.7..=1.3).contains(&sm) && (0.8..=1.2).contains(&si),
            "{sm} {si}"
        );
        assert_eq!(m.inertia[1] / nominal.inertia[1], si);
        // The start is the scenario's: only the vehicle is drawn.
        assert_eq!(env.episode().state().body, *sim.initial_state());
        for _ in 0..25 {
            env.step(&[0.0; 4], &mut o).unwrap();
        }
        seen.push((sm, env.episode().state().body.z));
        env.reset(Some(seed), &mut o);
        assert_eq!(
            env.episode().mass().mass,
            m.mass,
            "the same seed, the same vehicle"
        );
    }
    let heaviest = seen
        .iter()
        .cloned()
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    let lightest = seen
        .iter()
        .cloned()
        .fold((9.0, 0.0), |a, b| if b.0 < a.0 { b } else { a });
    assert!(heaviest.0 > lightest.0 + 0.1);
    assert!(heaviest.1 < lightest.1, "{heaviest:?} {lightest:?}");
}

/// The step scores against the episode's own reference window (no re-generation): it equals
/// `Reference::point(k)` bit for bit at every step, the Rossler path's too, and past the end.
#[test]
fn the_episodes_reference_window_is_the_reference_at_every_step() {
    for name in ["circle_wind", "rossler"] {
        let mut sc = load(&ScenarioSource::Builtin(name.into()), &[]).unwrap();
        sc.duration_s = 700.0 * sc.airframe.ts_s;
        sc.events.clear();
        let sim = Simulation::new(sc).unwrap();
        let mut ctrl = sim.controller(Some("se3")).unwrap();
        let mut ep = sim.episode();
        loop {
            let o = ep.observation();
            assert_eq!(
                *o.reference.now(),
                sim.reference().point(ep.k()),
                "{name} k={}",
                ep.k()
            );
            if !ep.is_running() {
                break;
            }
            let cmd = ctrl.step(&o.state, &o.reference, &o.applied).unwrap();
            ep.step_command(&cmd, None).unwrap();
        }
        assert_eq!(ep.k(), 700);
    }
}

/// FNV-1a of the batch's observations, rewards and flags, every step.
fn batch_hash(cfg: TaskConfig, steps: usize) -> u64 {
    let n = 32;
    let mut env = VecEnv::new(circle(), cfg, n, Autoreset::SameStep, Some(1)).unwrap();
    let d = env.observation_size();
    let mut obs = vec![0.0f32; n * d];
    let (mut rw, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let (mut fo, mut fm) = (vec![0.0f32; n * d], vec![false; n]);
    env.reset(Some(3), &mut obs).unwrap();
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |b: &[u8]| {
        for x in b {
            h ^= u64::from(*x);
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    let mut ended = 0;
    for s in 0..steps {
        // Wide actions: some vehicles crash and autoreset within the run.
        let a: Vec<f32> = (0..n * 4)
            .map(|i| 0.6 * ((((i + 13 * s) * 7919) % 200) as f32 / 100.0 - 1.0))
            .collect();
        let out = StepBuffers {
            obs: &mut obs,
            rewards: &mut rw,
            terminated: &mut te,
            truncated: &mut tr,
            final_obs: &mut fo,
            final_mask: &mut fm,
        };
        env.step(&a, out).unwrap();
        obs.iter().for_each(|v| eat(&v.to_bits().to_le_bytes()));
        rw.iter().for_each(|v| eat(&v.to_bits().to_le_bytes()));
        te.iter()
            .chain(&tr)
            .chain(&fm)
            .for_each(|v| eat(&[u8::from(*v)]));
        ended += te.iter().filter(|t| **t).count();
    }
    assert!(
        ended > 0,
        "no episode ended: the autoreset path is not exercised"
    );
    h
}

#[test]
fn the_ideal_worlds_batch_gives_its_recorded_bytes() {
    // Recorded when the plant, the wind and the task were last changed on purpose; a change
    // that means to keep the numbers (speed work) must keep these.
    assert_eq!(batch_hash(TaskConfig::default(), 400), 0xeaf958d54725564f);
    assert_eq!(batch_hash(TaskConfig::raw(), 400), 0x5cbd8507cbd33691);
}

#[test]
fn the_points_ahead_are_the_same_from_the_table_and_from_cursors() {
    // A reference within MAX_AHEAD_TABLE samples is tabled, a longer one walked by cursors:
    // the first steps of both (the same path, only the run's length differs) observe the
    // same numbers, on the analytic circle and on the recursive Rossler path.
    use neuroquad_sim::env::MAX_AHEAD_TABLE;
    for name in ["circle_wind", "rossler"] {
        let env = |steps: usize| {
            let mut sc = load(&ScenarioSource::Builtin(name.into()), &[]).unwrap();
            sc.duration_s = steps as f64 * 0.02;
            sc.events.clear();
            let sim = Arc::new(Simulation::new(sc).unwrap());
            Env::new(sim, TaskConfig::default()).unwrap()
        };
        let (mut tabled, mut walked) = (env(1000), env(MAX_AHEAD_TABLE + 10));
        let d = tabled.observation_size();
        let (mut a, mut b) = (vec![0.0f32; d], vec![0.0f32; d]);
        tabled.reset(Some(5), &mut a);
        walked.reset(Some(5), &mut b);
        assert_eq!(a, b, "{name}: reset");
        for k in 0..300 {
            let action = [0.1 * (k % 7) as f32 - 0.3, 0.05, -0.05, 0.0];
            let (sa, sb) = (
                tabled.step(&action, &mut a).unwrap(),
                walked.step(&action, &mut b).unwrap(),
            );
            let same = a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same && sa == sb, "{name}: step {k}");
            if sa.terminated || sa.truncated {
                tabled.reset(None, &mut a);
                walked.reset(None, &mut b);
            }
        }
    }
}
