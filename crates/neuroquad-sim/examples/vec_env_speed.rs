//! The vector environment's speed without Python: N vehicles of the `learn` task stepped in
//! one call (`VecEnv::step` into buffers allocated once), on the ideal world (`circle_wind`)
//! and the realistic one (`circle_wind_real`), on rayon's global pool and on one thread. The
//! Rust side of `python/bench/vec_env.py`: the difference between the two is the Python
//! module's own cost.
//!
//! ```text
//! cargo run --release -p neuroquad-sim --example vec_env_speed [-- N STEPS REPEAT [SCENARIO [KEY=VALUE ...]]]
//! ```
//!
//! With `SCENARIO`, only that scenario on one thread, its keys set as `neuroquad run --set`
//! does (e.g. `circle_wind_real plant.rk4_substeps=1`). With `VEC_ENV_DIGEST` set, each run
//! also prints a hash of its last outputs' bits (two builds that step the same numbers print
//! the same).

use neuroquad_sim::env::{Autoreset, StepBuffers, TaskConfig, VecEnv};
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;
use std::sync::Arc;
use std::time::Instant;

fn arg(i: usize, default: usize) -> usize {
    std::env::args()
        .nth(i)
        .map(|a| a.parse().expect("a whole number"))
        .unwrap_or(default)
}

/// Vehicle-steps per second of `steps` calls, the best of `repeat`.
fn measure(
    name: &str,
    sets: &[String],
    n: usize,
    steps: usize,
    repeat: usize,
    threads: Option<usize>,
) -> f64 {
    let scenario = load(&ScenarioSource::from_arg(name), sets).expect("a valid scenario");
    let sim = Arc::new(Simulation::new(scenario).expect("valid scenario"));
    let mut env = VecEnv::new(sim, TaskConfig::default(), n, Autoreset::NextStep, threads)
        .expect("a valid batch");
    let d = env.observation_size();
    let mut obs = vec![0.0f32; n * d];
    let (mut rewards, mut terminated, mut truncated) =
        (vec![0.0; n], vec![false; n], vec![false; n]);
    env.reset(Some(0), &mut obs).expect("a valid seed");
    // Small actions near hover, the same for every call (the rate of a step does not depend
    // on the action's value).
    let actions: Vec<f32> = (0..n * 4)
        .map(|i| 0.05 * ((i * 7919 % 200) as f32 / 100.0 - 1.0))
        .collect();
    let mut best = f64::INFINITY;
    for _ in 0..repeat {
        let t0 = Instant::now();
        for _ in 0..steps {
            env.step(
                &actions,
                StepBuffers {
                    obs: &mut obs,
                    rewards: &mut rewards,
                    terminated: &mut terminated,
                    truncated: &mut truncated,
                    final_obs: &mut [],
                    final_mask: &mut [],
                },
            )
            .expect("a valid step");
        }
        best = best.min(t0.elapsed().as_secs_f64());
    }
    if std::env::var_os("VEC_ENV_DIGEST").is_some() {
        eprintln!(
            "{name} threads {threads:?}: digest of the last outputs {:016x}",
            digest(&obs, &rewards, &terminated, &truncated)
        );
    }
    (n * steps) as f64 / best
}

/// An FNV-1a hash of the outputs' bits: the same numbers give the same digest, so two builds
/// compare by it (`VEC_ENV_DIGEST=1`).
fn digest(obs: &[f32], rewards: &[f64], terminated: &[bool], truncated: &[bool]) -> u64 {
    let bytes = obs
        .iter()
        .flat_map(|v| v.to_bits().to_le_bytes())
        .chain(rewards.iter().flat_map(|v| v.to_bits().to_le_bytes()))
        .chain(terminated.iter().chain(truncated).map(|b| u8::from(*b)));
    bytes.fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn main() {
    let (n, steps, repeat) = (arg(1, 1024), arg(2, 50), arg(3, 3));
    println!(
        "N = {n}, {steps} steps a repetition, best of {repeat}; an environment holds {} bytes inline",
        std::mem::size_of::<neuroquad_sim::env::Env>()
    );
    println!(
        "{:<18}{:<9}{:>16}",
        "scenario", "threads", "vehicle-steps/s"
    );
    let only = std::env::args().nth(4);
    let sets: Vec<String> = std::env::args().skip(5).collect();
    for (name, steps) in [
        ("circle_wind", steps),
        ("circle_wind_real", steps.div_ceil(5)),
    ] {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        for threads in [None, Some(1)].into_iter().skip(only.is_some() as usize) {
            let rate = measure(name, &sets, n, steps, repeat, threads);
            let t = threads.map_or("all".to_string(), |t| t.to_string());
            println!("{name:<18}{t:<9}{rate:>16.0}");
        }
    }
}
