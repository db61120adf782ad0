//! Cancelling a long call (what the Python module does on Ctrl-C): a raised flag stops a run at
//! its next poll and a sweep before its next run; nothing unfinished is kept (a sweep's journal
//! holds only finished rows, so `--resume` after a cancel gives the rows of a sweep never
//! cancelled), and a flag never raised changes no number.

use neuroquad_sim::eval::recorded::{record, record_cancellable};
use neuroquad_sim::eval::sweep::{fly, Plan, SweepSpec};
use neuroquad_sim::eval::EvalError;
use neuroquad_sim::runner::{
    cancel::POLL_STEPS, Cancel, Cancelled, NullObserver, Observer, StepRecord,
};
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;
use std::sync::atomic::{AtomicUsize, Ordering};

fn circle() -> Simulation {
    let sc = load(&ScenarioSource::Builtin("circle_wind".into()), &[]).unwrap();
    Simulation::new(sc).unwrap()
}

/// Raises `cancel` at step `at`, counting the steps it saw.
struct RaiseAt<'a> {
    cancel: &'a Cancel,
    at: usize,
    seen: usize,
}

impl Observer for RaiseAt<'_> {
    fn on_step(&mut self, r: &StepRecord<'_>) {
        self.seen += 1;
        if r.k == self.at {
            self.cancel.cancel();
        }
    }
}

#[test]
fn a_raised_flag_stops_a_run_at_its_next_poll() {
    let sim = circle();
    let cancel = Cancel::new();
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    let mut obs = RaiseAt {
        cancel: &cancel,
        at: 100,
        seen: 0,
    };
    let r = sim.run_cancellable(ctrl.as_mut(), &mut obs, &cancel);
    assert_eq!(r.err(), Some(Cancelled));
    // Raised at step 100: the poll at the next multiple of POLL_STEPS stops the loop.
    assert_eq!(obs.seen, (100 / POLL_STEPS + 1) * POLL_STEPS);
    // Raised before the run: nothing flies.
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    assert!(sim
        .run_cancellable(ctrl.as_mut(), &mut NullObserver, &cancel)
        .is_err());
}

#[test]
fn a_flag_never_raised_flies_the_same_numbers() {
    let sim = circle();
    let cancel = Cancel::new();
    let mut a = sim.controller(Some("neural-smc")).unwrap();
    let mut b = sim.controller(Some("neural-smc")).unwrap();
    let plain = record(&sim, a.as_mut());
    let polled = record_cancellable(&sim, b.as_mut(), &cancel).unwrap();
    assert_eq!(plain.table.rows(), polled.table.rows());
    for i in 0..plain.table.rows() {
        let bits = |r: &[f64]| r.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(plain.table.row(i)),
            bits(polled.table.row(i)),
            "row {i}"
        );
    }
}

#[test]
fn a_cancelled_sweep_journals_only_finished_rows_and_resumes_to_the_same_rows() {
    let dir = std::env::temp_dir().join(format!("neuroquad-cancel-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let spec = SweepSpec {
        scenario: Some("circle_wind".into()),
        runs: Some(12),
        controllers: vec!["se3".into()],
        set: vec!["duration_s=12".into()],
        ..SweepSpec::default()
    };
    let want = Plan::new(&spec)
        .unwrap()
        .run(&(0..12).collect::<Vec<_>>(), &|| {});

    let out = dir.join("s");
    let mut plan = Plan::new(&spec).unwrap();
    let cancel = Cancel::new();
    plan.cancel_on(cancel.clone());
    let finished = AtomicUsize::new(0);
    // Raised from the worker threads once four rows are journalled: the runs in flight then
    // stop at their next poll and are not journalled.
    let err = fly(&plan, &out, None, false, &|| {
        if finished.fetch_add(1, Ordering::SeqCst) + 1 == 4 {
            cancel.cancel();
        }
    })
    .unwrap_err();
    assert!(matches!(err, EvalError::Cancelled), "{err}");
    assert!(!out.exists(), "a cancelled sweep writes no folder");
    let done = finished.load(Ordering::SeqCst);
    assert!((4..12).contains(&done), "{done} rows finished");

    let resumed = fly(&Plan::new(&spec).unwrap(), &out, None, true, &|| {}).unwrap();
    assert_eq!(
        resumed.resumed, done,
        "the journal holds exactly the finished rows"
    );
    assert_eq!(resumed.rows, want);
    let _ = std::fs::remove_dir_all(&dir);
}
