//! The closed loop must not allocate per step: a counting global allocator (this test binary
//! only) around `System`, and the same scenario flown for 1000 and for 3000 control steps with
//! `NullObserver`. Setup (scenario, reference table, controller box, wind) allocates; the loop
//! may not, so both runs must allocate the same number of times.

use neuroquad_sim::runner::NullObserver;
use neuroquad_sim::scenario::builtin;
use neuroquad_sim::Simulation;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to `System`, only counting.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `Simulation::run` alone (the simulation and controller are built
/// before counting) for `scenario` cut to `steps` control steps, and whether it completed.
fn allocations_in_run(scenario: &str, controller: &str, steps: usize) -> (usize, bool) {
    let mut sc = builtin(scenario).unwrap().unwrap();
    let ts = sc.params().ts;
    sc.duration_s = steps as f64 * ts;
    // Events after the end of a shortened run are refused (they would never fire).
    sc.events.retain(|e| e.t_s < sc.duration_s);
    let sim = Simulation::new(sc).unwrap();
    assert_eq!(sim.steps(), steps);
    let mut ctrl = sim.controller(Some(controller)).unwrap();
    let before = ALLOCS.load(Ordering::Relaxed);
    let outcome = sim.run(ctrl.as_mut(), &mut NullObserver);
    let after = ALLOCS.load(Ordering::Relaxed);
    (after - before, outcome.completed)
}

/// The fewest allocations of two flights of the same run: the counter also sees the test
/// harness's own threads (its output and bookkeeping, at moments that depend on the machine's
/// load), which can only add, never remove.
fn fewest_allocations(scenario: &str, controller: &str, steps: usize) -> (usize, bool) {
    let (a, ok1) = allocations_in_run(scenario, controller, steps);
    let (b, ok2) = allocations_in_run(scenario, controller, steps);
    (a.min(b), ok1 && ok2)
}

#[test]
fn the_closed_loop_does_not_allocate_per_step() {
    // One test function: the counter is global, and tests in one binary run in parallel.
    for scenario in ["circle_wind", "rossler"] {
        for controller in neuroquad_sim::controllers::NAMES {
            // Warm-up: first-use lazy initialisation in std and the dependencies (a handful of
            // allocations the first time a code path runs) is not a per-step cost.
            allocations_in_run(scenario, controller, 1000);
            let (short, ok1) = fewest_allocations(scenario, controller, 1000);
            let (long, ok2) = fewest_allocations(scenario, controller, 3000);
            assert!(ok1 && ok2, "{scenario}/{controller} did not complete");
            assert_eq!(
                short, long,
                "{scenario}/{controller}: {short} allocations in 1000 steps, {long} in 3000"
            );
            // The loop itself allocates nothing: what is left is the run's fixed setup
            // (the metrics' phase list, the wind's gust list).
            assert!(
                short <= 4,
                "{scenario}/{controller}: {short} allocations per run"
            );
        }
    }
    // The real vehicle: sensors, delay line and the horizon EKF's rings (the built-ins' kind)
    // allocate nothing per step either (the filter is copied once per run from the
    // simulation's).
    // The controller that flies them (neural-smc-vehicle: commands in flight, predictor,
    // rate observer) neither.
    for scenario in ["circle_wind_real", "rossler_real"] {
        for controller in ["se3", "neural-smc-vehicle"] {
            allocations_in_run(scenario, controller, 1000);
            let (short, ok1) = fewest_allocations(scenario, controller, 1000);
            let (long, ok2) = fewest_allocations(scenario, controller, 3000);
            assert!(ok1 && ok2, "{scenario}/{controller} did not complete");
            assert_eq!(
                short, long,
                "{scenario}/{controller}: {short} vs {long} allocations"
            );
            assert!(
                short <= 5,
                "{scenario}/{controller}: {short} allocations per run"
            );
        }
    }
}
