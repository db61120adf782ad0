//! The controller ABI called as C calls it: good input flies, bad input comes back as the
//! documented status (never a panic, an abort or a half-changed controller).

use core::ffi::{c_void, CStr};
use core::ptr::{null, null_mut};
use neuroquad_core::controller::Controller;
use neuroquad_core::neural::NeuralSmc;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::se3_tuned::{ActuatorBelief, Se3Tuned, Se3TunedDesign};
use neuroquad_core::state::{State, Thrusts};
use neuroquad_ffi::config::{NqControllerConfig, NqNeuralSmcConfig};
use neuroquad_ffi::controller::*;
use neuroquad_ffi::kind::NqControllerKind;
use neuroquad_ffi::status::nq_status_str;
use neuroquad_ffi::telemetry::NqSignal;
use neuroquad_ffi::types::*;
use neuroquad_ffi::NqStatus;

/// Context memory with room to misalign it on purpose.
#[repr(C, align(16))]
struct Mem([u8; NQ_CONTROLLER_CONTEXT_MAX + 16]);

impl Mem {
    fn new() -> Box<Mem> {
        Box::new(Mem([0xa5; NQ_CONTROLLER_CONTEXT_MAX + 16]))
    }
    fn ptr(&mut self) -> *mut c_void {
        self.0.as_mut_ptr().cast()
    }
    fn ctx(&mut self) -> *mut NqController {
        self.ptr().cast()
    }
}

fn params() -> NqParams {
    let mut p = NqParams::from(neuroquad_core::Params::default());
    assert_eq!(unsafe { nq_params_default(&mut p) }, NqStatus::Ok);
    p
}

fn config(kind: NqControllerKind) -> NqControllerConfig {
    let mut c = NqControllerConfig::core_defaults();
    assert_eq!(
        unsafe { nq_controller_config_default(kind as u32, &mut c) },
        NqStatus::Ok
    );
    c
}

fn init(mem: &mut Mem, kind: NqControllerKind) -> *mut NqController {
    let (p, c) = (params(), config(kind));
    let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), kind as u32, &p, &c) };
    assert_eq!(s, NqStatus::Ok);
    mem.ctx()
}

fn hover() -> (NqState, NqRefWindow, NqThrusts) {
    let x = State::at_rest(nalgebra::Vector3::new(0.0, 0.0, 1.0), 0.0);
    let r = RefWindow::constant(RefPoint::hold(nalgebra::Vector3::new(0.0, 0.0, 1.0), 0.0));
    (x.into(), r.into(), Thrusts::uniform(3.5).into())
}

unsafe fn step(
    ctx: *mut NqController,
    x: &NqState,
    r: &NqRefWindow,
    a: &NqThrusts,
) -> (NqStatus, NqCommand) {
    let mut out = NqCommand::default();
    let s = nq_controller_step(ctx, x, r, a, &mut out);
    (s, out)
}

#[test]
fn sizes_fit_the_published_bounds() {
    assert!(nq_controller_size() <= NQ_CONTROLLER_CONTEXT_MAX);
    assert!(nq_controller_align() <= NQ_CONTROLLER_CONTEXT_ALIGN);
    assert_eq!(nq_controller_kind_count(), 6);
    for k in 0..nq_controller_kind_count() {
        assert!(!nq_controller_kind_name(k).is_null());
    }
    assert!(nq_controller_kind_name(nq_controller_kind_count()).is_null());
}

#[test]
fn a_good_step_matches_the_core_controller_bit_for_bit() {
    let mut mem = Mem::new();
    let ctx = init(&mut mem, NqControllerKind::NeuralSmc);
    let mut rust = NeuralSmc::from_params(neuroquad_core::Params::default());
    let (x, r, a) = hover();
    for k in 0..20 {
        // A moving reference, so the numbers are not trivial.
        let mut rw: RefWindow = r.into();
        for (i, p) in rw.points.iter_mut().enumerate() {
            p.pos.x = 0.01 * (k + i) as f64;
        }
        let (s, out) = unsafe { step(ctx, &x, &rw.into(), &a) };
        assert_eq!(s, NqStatus::Ok);
        let want = rust.step(&x.into(), &rw, &a.into()).unwrap();
        assert_eq!(
            out.thrusts.thrust.map(f64::to_bits),
            want.thrusts.0.map(f64::to_bits)
        );
        assert_eq!(out.saturated != 0, want.saturated);
        // The allocated wrench is eq. (5) applied to the thrusts.
        let w = neuroquad_core::mixer::mix(&neuroquad_core::Params::default(), &want.thrusts);
        assert_eq!(out.allocated.thrust.to_bits(), w.thrust.to_bits());
        assert_eq!(out.allocated.roll.to_bits(), w.roll.to_bits());
    }
}

#[test]
fn an_se3_tuned_step_matches_the_core_controller_bit_for_bit() {
    // A lag of 0.05 s and two periods of delay believed, on a circle at 1 rad/s from a state
    // off the reference and moving: the predictor, the lag inversion, the jerk and snap
    // feed-forward, the integrator and the limits all act on every step.
    let belief = ActuatorBelief {
        time_constant_s: 0.05,
        delay_steps: 2,
    };
    let kind = NqControllerKind::Se3Tuned;
    let mut c = config(kind);
    c.se3_tuned.belief = belief.into();
    let p = params();
    let mut mem = Mem::new();
    let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), kind as u32, &p, &c) };
    assert_eq!(s, NqStatus::Ok);
    let ctx = mem.ctx();
    let core_params = neuroquad_core::Params::default();
    let mut rust = Se3Tuned::new(core_params, Se3TunedDesign::DEFAULT, belief);
    let n = rust.signals().len();
    let (mut tel_c, mut tel_rust) = (vec![0.0; n], vec![0.0; n]);
    let (x0, _, a) = hover();
    let ts = core_params.ts;
    let circle = |t: f64| {
        let (s, c) = t.sin_cos();
        RefPoint {
            pos: nalgebra::Vector3::new(c, s, 1.0),
            vel: nalgebra::Vector3::new(-s, c, 0.0),
            acc: nalgebra::Vector3::new(-c, -s, 0.0),
            yaw: 0.1 * t,
            yaw_rate: 0.1,
        }
    };
    let mut integrator_moved = false;
    for k in 0..50 {
        let t = k as f64 * ts;
        let rw = RefWindow {
            points: [circle(t), circle(t + ts), circle(t + 2.0 * ts)],
        };
        let mut x = x0;
        x.x = 0.8 + 0.002 * k as f64;
        x.y = 0.1;
        x.u = 0.3;
        x.phi = 0.05;
        x.q = -0.2;
        let (s, out) = unsafe { step(ctx, &x, &rw.into(), &a) };
        assert_eq!(s, NqStatus::Ok);
        let want = rust.step(&x.into(), &rw, &a.into()).unwrap();
        assert_eq!(
            out.thrusts.thrust.map(f64::to_bits),
            want.thrusts.0.map(f64::to_bits),
            "k = {k}"
        );
        assert_eq!(out, NqCommand::new(&core_params, &want), "k = {k}");
        rust.telemetry(&mut tel_rust);
        let s = unsafe { nq_controller_telemetry(ctx, tel_c.as_mut_ptr(), n) };
        assert_eq!(s, NqStatus::Ok);
        assert_eq!(
            tel_c.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            tel_rust.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "k = {k}"
        );
        integrator_moved |= rust.integral().norm() > 0.0;
    }
    assert!(integrator_moved, "the integrator must take part");
}

#[test]
fn non_finite_inputs_are_refused_and_change_nothing() {
    let mut mem = Mem::new();
    let ctx = init(&mut mem, NqControllerKind::NeuralSmc);
    let (x, r, a) = hover();
    let mut reference = Mem::new();
    let twin = init(&mut reference, NqControllerKind::NeuralSmc);

    let mut bad_x = x;
    bad_x.q = f64::NAN;
    let mut bad_r = r;
    bad_r.points[2].yaw = f64::INFINITY;
    let mut bad_a = a;
    bad_a.thrust[3] = f64::NEG_INFINITY;
    let sentinel = NqCommand {
        saturated: 7,
        ..NqCommand::default()
    };
    for (xs, rs, as_, want) in [
        (&bad_x, &r, &a, NqStatus::NonFiniteState),
        (&x, &bad_r, &a, NqStatus::NonFiniteReference),
        (&x, &r, &bad_a, NqStatus::NonFiniteInput),
    ] {
        let mut out = sentinel;
        assert_eq!(
            unsafe { nq_controller_step(ctx, xs, rs, as_, &mut out) },
            want
        );
        assert_eq!(out, sentinel, "a refused step writes nothing");
    }
    // The refusals left the controller as it was: it now steps exactly like its twin.
    for _ in 0..5 {
        let (s1, o1) = unsafe { step(ctx, &x, &r, &a) };
        let (s2, o2) = unsafe { step(twin, &x, &r, &a) };
        assert_eq!((s1, s2), (NqStatus::Ok, NqStatus::Ok));
        assert_eq!(o1, o2);
    }
}

#[test]
fn the_singular_attitude_is_the_controllers_own_refusal() {
    let mut mem = Mem::new();
    for kind in [
        NqControllerKind::NeuralSmc,
        NqControllerKind::Se3,
        NqControllerKind::Se3Tuned,
    ] {
        let ctx = init(&mut mem, kind);
        let (mut x, r, a) = hover();
        x.theta = core::f64::consts::FRAC_PI_2;
        assert_eq!(
            unsafe { step(ctx, &x, &r, &a) }.0,
            NqStatus::SingularAttitude
        );
        x.theta = 1.2;
        assert_eq!(unsafe { step(ctx, &x, &r, &a) }.0, NqStatus::Ok);
    }
}

#[test]
fn memory_that_is_null_short_or_misaligned_is_refused_untouched() {
    let (p, c) = (params(), config(NqControllerKind::NeuralSmc));
    let k = NqControllerKind::NeuralSmc as u32;
    let n = nq_controller_size();
    let mut mem = Mem::new();
    unsafe {
        assert_eq!(
            nq_controller_init(null_mut(), n, k, &p, &c),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_controller_init(mem.ptr(), n - 1, k, &p, &c),
            NqStatus::BufferTooSmall
        );
        assert_eq!(
            nq_controller_init(mem.ptr(), 0, k, &p, &c),
            NqStatus::BufferTooSmall
        );
        let odd = mem.ptr().cast::<u8>().add(4).cast::<c_void>();
        assert_eq!(nq_controller_init(odd, n, k, &p, &c), NqStatus::Misaligned);
    }
    assert!(
        mem.0.iter().all(|b| *b == 0xa5),
        "refused memory is not written"
    );
}

#[test]
fn unknown_kinds_and_null_arguments_are_refused() {
    let (p, c) = (params(), config(NqControllerKind::NeuralSmc));
    let mut mem = Mem::new();
    let n = nq_controller_size();
    unsafe {
        assert_eq!(
            nq_controller_init(mem.ptr(), n, nq_controller_kind_count(), &p, &c),
            NqStatus::UnknownKind
        );
        assert_eq!(
            nq_controller_init(mem.ptr(), n, u32::MAX, &p, &c),
            NqStatus::UnknownKind
        );
        assert_eq!(
            nq_controller_init(mem.ptr(), n, 0, null(), &c),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_controller_init(mem.ptr(), n, 0, &p, null()),
            NqStatus::NullPointer
        );
        let mut out = NqControllerConfig::core_defaults();
        assert_eq!(
            nq_controller_config_default(99, &mut out),
            NqStatus::UnknownKind
        );
        assert_eq!(
            nq_controller_config_default(0, null_mut()),
            NqStatus::NullPointer
        );
        let mut kind = 0;
        assert_eq!(
            nq_controller_kind_from_name(c"se3".as_ptr(), &mut kind),
            NqStatus::Ok
        );
        assert_eq!(kind, NqControllerKind::Se3 as u32);
        assert_eq!(
            nq_controller_kind_from_name(c"pid".as_ptr(), &mut kind),
            NqStatus::UnknownKind
        );
        assert_eq!(
            nq_controller_kind_from_name(null(), &mut kind),
            NqStatus::NullPointer
        );
    }
    let ctx = init(&mut mem, NqControllerKind::NeuralSmc);
    let (x, r, a) = hover();
    let mut out = NqCommand::default();
    unsafe {
        assert_eq!(
            nq_controller_step(null_mut(), &x, &r, &a, &mut out),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_controller_step(ctx, null(), &r, &a, &mut out),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_controller_step(ctx, &x, null(), &a, &mut out),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_controller_step(ctx, &x, &r, null(), &mut out),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_controller_step(ctx, &x, &r, &a, null_mut()),
            NqStatus::NullPointer
        );
        assert_eq!(nq_controller_reset(null_mut()), NqStatus::NullPointer);
        assert_eq!(
            nq_controller_telemetry(ctx, null_mut(), 64),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_controller_signal(ctx, 0, null_mut()),
            NqStatus::NullPointer
        );
        assert_eq!(nq_controller_signal_count(null_mut()), 0);
    }
}

#[test]
fn memory_that_holds_no_context_is_not_stepped() {
    let (x, r, a) = hover();
    let mut mem = Mem::new();
    // Never initialised (0xa5 bytes), then zeroed: both refused.
    assert_eq!(
        unsafe { step(mem.ctx(), &x, &r, &a) }.0,
        NqStatus::NotInitialised
    );
    mem.0.fill(0);
    assert_eq!(
        unsafe { step(mem.ctx(), &x, &r, &a) }.0,
        NqStatus::NotInitialised
    );
    // A misaligned context pointer.
    let odd = unsafe { mem.ptr().cast::<u8>().add(1) }.cast::<NqController>();
    assert_eq!(unsafe { step(odd, &x, &r, &a) }.0, NqStatus::Misaligned);
    // A failed init over a live context invalidates it: no stale controller can fly.
    let ctx = init(&mut mem, NqControllerKind::NeuralSmc);
    assert_eq!(unsafe { step(ctx, &x, &r, &a) }.0, NqStatus::Ok);
    let mut c = config(NqControllerKind::NeuralSmc);
    c.neural_smc.values[NqNeuralSmcConfig::slot("k1[1]").unwrap()] = 1.0;
    let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), 0, &params(), &c) };
    assert_eq!(s, NqStatus::InvalidConfig);
    assert_eq!(unsafe { step(ctx, &x, &r, &a) }.0, NqStatus::NotInitialised);
}

fn field(f: *const core::ffi::c_char) -> &'static str {
    assert!(!f.is_null());
    unsafe { CStr::from_ptr(f) }.to_str().unwrap()
}

#[test]
fn invalid_configuration_and_parameters_name_the_c_field() {
    let kind = NqControllerKind::NeuralSmc as u32;
    let p = params();
    let mut f = null();
    type Spoil = fn(&mut NqControllerConfig);
    let slot = |key: &str| NqNeuralSmcConfig::slot(key).unwrap();
    let cases: [(&[(&str, f64)], &str); 9] = [
        (&[("k1[2]", 0.0)], "config.neural_smc.k1[2]"),
        (&[("k3", f64::NAN)], "config.neural_smc.k3"),
        (
            &[("rate_training.p0", 1e9)],
            "config.neural_smc.rate_training.p0",
        ),
        (&[("structure", 2.0)], "config.neural_smc.structure"),
        (&[("learning", 2.0)], "config.neural_smc.learning"),
        (&[("tau_max_nm", -1.0)], "config.neural_smc.tau_max_nm"),
        (
            &[
                ("lap_learner.enabled", 1.0),
                ("lap_learner.period_s", 3.6),
                ("lap_learner.harmonics", 5.0),
            ],
            "config.neural_smc.lap_learner.harmonics",
        ),
        (
            &[
                ("lap_learner.enabled", 1.0),
                ("lap_learner.period_s", f64::NAN),
            ],
            "config.neural_smc.lap_learner.period_s",
        ),
        (
            &[("lap_learner.enabled", 1.0)],
            "config.neural_smc.lap_learner.period_s",
        ),
    ];
    for (spoil, name) in cases {
        let mut c = config(NqControllerKind::NeuralSmc);
        for (key, v) in spoil {
            c.neural_smc.values[slot(key)] = *v;
        }
        let s = unsafe { nq_controller_config_validate(kind, &p, &c, &mut f) };
        assert_eq!(s, NqStatus::InvalidConfig, "{name}");
        assert_eq!(field(f), name);
    }
    let mut c = config(NqControllerKind::NeuralSmc);
    c.neural_smc.initial_weights[4] = f64::INFINITY;
    let s = unsafe { nq_controller_config_validate(kind, &p, &c, &mut f) };
    assert_eq!(
        (s, field(f)),
        (NqStatus::InvalidConfig, "config.neural_smc.initial_weights")
    );
    // Off is `enabled = 0`: the tilt shaping off is allowed, as in the simulator's table.
    let mut c = config(NqControllerKind::NeuralSmc);
    assert!(c.neural_smc.set("tilt_shaping.enabled", 0.0));
    assert_eq!(
        unsafe { nq_controller_config_validate(kind, &p, &c, &mut f) },
        NqStatus::Ok
    );
    assert!(f.is_null());
    // The kind reads only its own section.
    let mut c = config(NqControllerKind::Se3);
    for i in 0..3 {
        c.neural_smc.values[slot(&format!("k1[{i}]"))] = f64::NAN;
    }
    assert_eq!(
        unsafe { nq_controller_config_validate(3, &p, &c, &mut f) },
        NqStatus::Ok
    );
    c.se3.design.min_lift_fraction = 1.0;
    assert_eq!(
        unsafe { nq_controller_config_validate(3, &p, &c, &mut f) },
        NqStatus::InvalidConfig
    );
    assert_eq!(field(f), "config.se3.design.min_lift_fraction");
    c.se3.explicit_gains = 3;
    assert_eq!(
        unsafe { nq_controller_config_validate(3, &p, &c, &mut f) },
        NqStatus::InvalidConfig
    );
    assert_eq!(field(f), "config.se3.explicit_gains");

    // se3-tuned: its design and its belief about the actuators, each named.
    let tuned = NqControllerKind::Se3Tuned as u32;
    let cases: [(Spoil, &str); 10] = [
        (
            |c| c.se3_tuned.design.poles.att_wn = 0.0,
            "config.se3_tuned.design.poles.att_wn",
        ),
        (
            |c| c.se3_tuned.design.poles.max_tilt = 2.0,
            "config.se3_tuned.design.poles.max_tilt",
        ),
        (
            |c| c.se3_tuned.design.yaw_wn = f64::INFINITY,
            "config.se3_tuned.design.yaw_wn",
        ),
        (
            |c| c.se3_tuned.design.position_error_limit = f64::NAN,
            "config.se3_tuned.design.position_error_limit",
        ),
        (
            |c| c.se3_tuned.design.lag_inversion = 1.5,
            "config.se3_tuned.design.lag_inversion",
        ),
        (
            |c| c.se3_tuned.design.delay_predictor = 2,
            "config.se3_tuned.design.delay_predictor",
        ),
        (
            |c| c.se3_tuned.design.predictor_integral = 2,
            "config.se3_tuned.design.predictor_integral",
        ),
        (
            |c| {
                c.se3_tuned.design.repeat.enabled = 1;
                c.se3_tuned.design.repeat.period_s = 3.6;
                c.se3_tuned.design.repeat.laps = 0.0;
            },
            "config.se3_tuned.design.repeat.laps",
        ),
        (
            |c| c.se3_tuned.belief.time_constant_s = -0.01,
            "config.se3_tuned.belief.time_constant_s",
        ),
        (
            |c| c.se3_tuned.belief.delay_steps = neuroquad_ffi::config::NQ_MAX_DELAY_STEPS + 1,
            "config.se3_tuned.belief.delay_steps",
        ),
    ];
    for (spoil, name) in cases {
        let mut c = config(NqControllerKind::Se3Tuned);
        spoil(&mut c);
        let s = unsafe { nq_controller_config_validate(tuned, &p, &c, &mut f) };
        assert_eq!((s, field(f)), (NqStatus::InvalidConfig, name));
        let mut mem = Mem::new();
        let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), tuned, &p, &c) };
        assert_eq!(s, NqStatus::InvalidConfig, "{name}");
    }
    // +infinity switches its limits and the back-calculation off, as in the simulator's table;
    // the longest delay the predictor covers is accepted.
    let mut c = config(NqControllerKind::Se3Tuned);
    c.se3_tuned.design.position_error_limit = f64::INFINITY;
    c.se3_tuned.design.attitude_rate_limit = f64::INFINITY;
    c.se3_tuned.design.antiwindup_tracking_s = f64::INFINITY;
    c.se3_tuned.belief.delay_steps = neuroquad_ffi::config::NQ_MAX_DELAY_STEPS;
    assert_eq!(
        unsafe { nq_controller_config_validate(tuned, &p, &c, &mut f) },
        NqStatus::Ok
    );

    let mut bad = p;
    bad.mass = f64::NAN;
    assert_eq!(
        unsafe { nq_params_validate(&bad, &mut f) },
        NqStatus::InvalidParams
    );
    assert_eq!(field(f), "params.mass");
    bad = p;
    bad.thrust_max = 1.0; // below hover
    assert_eq!(
        unsafe { nq_params_validate(&bad, &mut f) },
        NqStatus::InvalidParams
    );
    assert_eq!(field(f), "params.thrust_max");
    // The ranges of the scenario's `[airframe]` keys (declared once, in the core): a period
    // outside the CLI's [1e-4, 1] s, a vanishing mass, an absurd inertia are refused by name.
    for (ts, mass, inertia, name) in [
        (5e-324, p.mass, p.inertia[0], "params.ts"),
        (f64::MAX, p.mass, p.inertia[0], "params.ts"),
        (2.0, p.mass, p.inertia[0], "params.ts"),
        (p.ts, 5e-324, p.inertia[0], "params.mass"),
        (p.ts, p.mass, f64::MAX, "params.inertia[0]"),
    ] {
        bad = p;
        (bad.ts, bad.mass, bad.inertia[0]) = (ts, mass, inertia);
        assert_eq!(
            unsafe { nq_params_validate(&bad, &mut f) },
            NqStatus::InvalidParams,
            "{name}"
        );
        assert_eq!(field(f), name);
    }
    bad = p;
    bad.ts = 1e-4;
    assert_eq!(unsafe { nq_params_validate(&bad, &mut f) }, NqStatus::Ok);
    bad = p;
    bad.ts = 0.0;
    let c = config(NqControllerKind::NeuralSmc);
    let mut mem = Mem::new();
    let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), kind, &bad, &c) };
    assert_eq!(s, NqStatus::InvalidParams);
}

#[test]
fn telemetry_is_the_core_table_through_c_strings() {
    let mut mem = Mem::new();
    for (kind, core_signals) in [
        (
            NqControllerKind::NeuralSmc,
            &neuroquad_core::neural::SIGNALS[..],
        ),
        (NqControllerKind::Se3, &neuroquad_core::se3::SIGNALS[..]),
        (
            NqControllerKind::Se3Tuned,
            &neuroquad_core::se3_tuned::SIGNALS[..],
        ),
    ] {
        let ctx = init(&mut mem, kind);
        let n = unsafe { nq_controller_signal_count(ctx) } as usize;
        assert_eq!(n, core_signals.len());
        for (i, want) in core_signals.iter().enumerate() {
            let mut d = NqSignal {
                name: null(),
                unit: null(),
                group: null(),
                group_id: 0,
                estimates: 0,
            };
            assert_eq!(
                unsafe { nq_controller_signal(ctx, i as u32, &mut d) },
                NqStatus::Ok
            );
            assert_eq!(field(d.name), want.name);
            assert_eq!(field(d.unit), want.unit);
            assert_eq!(field(d.group), want.group.name());
            assert_eq!(d.estimates, want.estimates.map_or(-1, |e| e as i32));
        }
        let mut d = core::mem::MaybeUninit::<NqSignal>::uninit();
        assert_eq!(
            unsafe { nq_controller_signal(ctx, n as u32, d.as_mut_ptr()) },
            NqStatus::OutOfRange
        );

        let (x, r, a) = hover();
        assert_eq!(unsafe { step(ctx, &x, &r, &a) }.0, NqStatus::Ok);
        let mut short = vec![-1.0; n - 1];
        let s = unsafe { nq_controller_telemetry(ctx, short.as_mut_ptr(), short.len()) };
        assert_eq!(s, NqStatus::BufferTooSmall);
        assert!(
            short.iter().all(|v| *v == -1.0),
            "nothing written on refusal"
        );
        // Any alignment: a double array starting at an odd byte.
        let mut bytes = vec![0u8; 8 * n + 1];
        let values = unsafe { bytes.as_mut_ptr().add(1) }.cast::<f64>();
        assert_eq!(
            unsafe { nq_controller_telemetry(ctx, values, n) },
            NqStatus::Ok
        );
    }
}

#[test]
fn reset_returns_to_the_state_after_init() {
    let mut mem = Mem::new();
    let ctx = init(&mut mem, NqControllerKind::NeuralSmc);
    let (x, r, a) = hover();
    let first: Vec<NqCommand> = (0..10)
        .map(|_| unsafe { step(ctx, &x, &r, &a) }.1)
        .collect();
    let mut pred = NqState::default();
    assert_eq!(
        unsafe { nq_controller_predicted_next(ctx, &mut pred) },
        NqStatus::Ok
    );
    assert_eq!(unsafe { nq_controller_reset(ctx) }, NqStatus::Ok);
    assert_eq!(
        unsafe { nq_controller_predicted_next(ctx, &mut pred) },
        NqStatus::NoPrediction
    );
    let again: Vec<NqCommand> = (0..10)
        .map(|_| unsafe { step(ctx, &x, &r, &a) }.1)
        .collect();
    assert_eq!(first, again);
    // se3-tuned's integrator and commands in flight start again too (a believed delay of two
    // periods, so the ring of commands is used).
    let kind = NqControllerKind::Se3Tuned;
    let mut c = config(kind);
    c.se3_tuned.belief.delay_steps = 2;
    c.se3_tuned.belief.time_constant_s = 0.05;
    let s =
        unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), kind as u32, &params(), &c) };
    assert_eq!(s, NqStatus::Ok);
    let ctx = mem.ctx();
    let mut off = x;
    off.x = 0.3;
    let fly = || -> Vec<NqCommand> {
        (0..10)
            .map(|_| unsafe { step(ctx, &off, &r, &a) }.1)
            .collect()
    };
    let first = fly();
    assert_ne!(
        first[0], first[9],
        "the integrator and the ring move the command"
    );
    assert_eq!(unsafe { nq_controller_reset(ctx) }, NqStatus::Ok);
    assert_eq!(fly(), first);
    // SE(3) has no identifier.
    let ctx = init(&mut mem, NqControllerKind::Se3);
    assert_eq!(unsafe { step(ctx, &x, &r, &a) }.0, NqStatus::Ok);
    assert_eq!(
        unsafe { nq_controller_predicted_next(ctx, &mut pred) },
        NqStatus::NoPrediction
    );
    let mut kind = 9;
    assert_eq!(unsafe { nq_controller_kind(ctx, &mut kind) }, NqStatus::Ok);
    assert_eq!(kind, NqControllerKind::Se3 as u32);
}

#[test]
fn inputs_may_sit_at_any_address() {
    let mut mem = Mem::new();
    let ctx = init(&mut mem, NqControllerKind::NeuralSmc);
    let (x, r, a) = hover();
    let (s0, want) = unsafe { step(ctx, &x, &r, &a) };
    assert_eq!(s0, NqStatus::Ok);
    assert_eq!(unsafe { nq_controller_reset(ctx) }, NqStatus::Ok);
    // Copy each input to an odd address and step from there.
    let mut buf = vec![0u8; 4096];
    unsafe {
        let base = buf.as_mut_ptr().add(3);
        let px = base.cast::<NqState>();
        px.write_unaligned(x);
        let pr = base.add(128).cast::<NqRefWindow>();
        pr.write_unaligned(r);
        let pa = base.add(1024).cast::<NqThrusts>();
        pa.write_unaligned(a);
        let po = base.add(2048).cast::<NqCommand>();
        assert_eq!(nq_controller_step(ctx, px, pr, pa, po), NqStatus::Ok);
        assert_eq!(po.read_unaligned(), want);
    }
}

#[test]
fn every_status_has_a_message() {
    for s in neuroquad_ffi::status::ALL_STATUSES {
        let m = unsafe { CStr::from_ptr(nq_status_str(s as i32)) };
        assert!(!m.to_bytes().is_empty());
        assert_eq!(m, s.message());
    }
    let unknown = unsafe { CStr::from_ptr(nq_status_str(-5)) };
    assert_eq!(unknown.to_str().unwrap(), "unknown status");
}
