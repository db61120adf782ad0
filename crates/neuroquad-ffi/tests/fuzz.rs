//! A seeded fuzz of the C ABI, called as C calls it: vehicle parameters and controller
//! configurations with random bytes and values (NaN, infinities, subnormals, `DBL_MAX`, random
//! bit patterns), random kinds, controllers stepped with random states, references and applied
//! thrusts, simulators loaded with random `KEY=VALUE` settings and stepped with random thrusts,
//! delayed-horizon filters built from random tunings and fed random IMU samples and fixes.
//! Every call must return a status its documentation lists (never `PANIC`), and every `OK`
//! must come with finite numbers (and parameters inside their declared ranges). Bounded by a
//! fixed number of cases (well under a second in release, a few seconds in debug). The counts
//! are printed (`cargo test -p neuroquad-ffi --test fuzz -- --nocapture`).

use core::ffi::{c_char, c_void};
use core::ptr::null_mut;
use neuroquad_core::params::RANGES;
use neuroquad_ffi::config::NqControllerConfig;
use neuroquad_ffi::controller::*;
use neuroquad_ffi::estimator::{
    NqEstimatorInit, NqEstimatorStd, NqImuSample, NqPositionMeasurement,
};
use neuroquad_ffi::horizon::*;
use neuroquad_ffi::kind::NqControllerKind;
use neuroquad_ffi::sim::*;
use neuroquad_ffi::types::*;
use neuroquad_ffi::NqStatus;
use std::collections::BTreeMap;
use std::ffi::CString;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A hostile number: a special value, a random bit pattern, or `near` scaled.
    fn value(&mut self, near: f64) -> f64 {
        const SPECIAL: [f64; 10] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            5e-324,
            f64::MAX,
            -f64::MAX,
            1e300,
            -1.0,
        ];
        match self.below(4) {
            0 => SPECIAL[self.below(SPECIAL.len() as u64) as usize],
            1 => f64::from_bits(self.next()),
            _ => near * (1.0 + (self.unit() - 0.5) * 0.2),
        }
    }
}

/// Context memory, aligned for every context.
#[repr(C, align(16))]
struct Mem([u8; NQ_CONTROLLER_CONTEXT_MAX]);

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn state_values(s: &NqState) -> [f64; 12] {
    [
        s.phi, s.theta, s.psi, s.p, s.q, s.r, s.x, s.y, s.z, s.u, s.v, s.w,
    ]
}

/// Statuses seen per entry point; `bad` collects any case that broke the contract.
#[derive(Default)]
struct Tally {
    seen: BTreeMap<(&'static str, String), usize>,
    bad: Vec<String>,
    calls: usize,
}

impl Tally {
    fn note(&mut self, f: &'static str, s: NqStatus, allowed: &[NqStatus], case: usize) {
        self.calls += 1;
        *self.seen.entry((f, format!("{s:?}"))).or_default() += 1;
        if !allowed.contains(&s) {
            self.bad.push(format!("case {case}: {f} returned {s:?}"));
        }
    }
    fn check(&mut self, ok: bool, what: impl FnOnce() -> String) {
        if !ok {
            self.bad.push(what());
        }
    }
}

fn mutate_params(rng: &mut Rng, p: &mut NqParams) {
    for _ in 0..=rng.below(2) {
        let slot = match rng.below(10) {
            0 => &mut p.inertia[0],
            1 => &mut p.inertia[1],
            2 => &mut p.inertia[2],
            3 => &mut p.mass,
            4 => &mut p.thrust_max,
            5 => &mut p.k_s,
            6 => &mut p.arm,
            7 => &mut p.rotor_height,
            8 => &mut p.gravity,
            _ => &mut p.ts,
        };
        *slot = rng.value(*slot);
    }
}

/// Random bytes over the configuration: every field is an `f64`, `u32` or `u8`, so any bit
/// pattern is a value C could pass.
fn mutate_config(rng: &mut Rng, c: &mut NqControllerConfig) {
    let len = core::mem::size_of::<NqControllerConfig>();
    let bytes = unsafe {
        core::slice::from_raw_parts_mut((c as *mut NqControllerConfig).cast::<u8>(), len)
    };
    for _ in 0..rng.below(4) {
        let at = rng.below(len as u64) as usize;
        if rng.below(2) == 0 {
            bytes[at] = rng.next() as u8;
        } else {
            // A whole aligned f64 slot with a hostile number.
            let at = at / 8 * 8;
            if at + 8 <= len {
                let old = f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
                bytes[at..at + 8].copy_from_slice(&rng.value(old).to_le_bytes());
            }
        }
    }
}

fn random_state(rng: &mut Rng) -> NqState {
    let mut v = [0.0f64; 12];
    v[8] = 1.0;
    for x in &mut v {
        *x = if rng.below(8) == 0 {
            rng.value(*x + 0.1)
        } else {
            *x + (rng.unit() - 0.5) * 0.2
        };
    }
    NqState {
        phi: v[0],
        theta: v[1],
        psi: v[2],
        p: v[3],
        q: v[4],
        r: v[5],
        x: v[6],
        y: v[7],
        z: v[8],
        u: v[9],
        v: v[10],
        w: v[11],
    }
}

fn random_window(rng: &mut Rng) -> NqRefWindow {
    let point = |rng: &mut Rng| {
        let mut f = |near: f64| {
            if rng.below(16) == 0 {
                rng.value(near + 0.1)
            } else {
                near + rng.unit() - 0.5
            }
        };
        NqRefPoint {
            pos: [f(0.0), f(0.0), f(1.0)],
            vel: [f(0.0), f(0.0), f(0.0)],
            acc: [f(0.0), f(0.0), f(0.0)],
            yaw: f(0.0),
            yaw_rate: f(0.0),
        }
    };
    NqRefWindow {
        points: [point(rng), point(rng), point(rng)],
    }
}

fn fuzz_controllers(rng: &mut Rng, t: &mut Tally, cases: usize) {
    use NqStatus::*;
    let kinds = NqControllerKind::NeuralSmcVehicle as u64 + 1;
    let mut mem = Box::new(Mem([0; NQ_CONTROLLER_CONTEXT_MAX]));
    for case in 0..cases {
        let mut p = NqParams::from(neuroquad_core::Params::default());
        if rng.below(2) == 0 {
            mutate_params(rng, &mut p);
        }
        let mut field: *const c_char = core::ptr::null();
        let s = unsafe { nq_params_validate(&p, &mut field) };
        t.note("nq_params_validate", s, &[Ok, InvalidParams], case);
        if s == Ok {
            let core: neuroquad_core::Params = p.into();
            let values = [
                core.inertia[0],
                core.inertia[1],
                core.inertia[2],
                core.mass,
                core.thrust_max,
                core.k_s,
                core.arm,
                core.rotor_height,
                core.gravity,
                core.ts,
            ];
            let keys = [0, 0, 0, 1, 2, 3, 4, 5, 6, 7];
            t.check(
                values.iter().zip(keys).all(|(v, k)| RANGES[k].contains(*v)),
                || format!("case {case}: nq_params_validate accepted {p:?}"),
            );
        }
        // Now and then a kind that does not exist.
        let kind = rng.below(kinds + 2) as u32;
        let mut c = NqControllerConfig::core_defaults();
        let s = unsafe { nq_controller_config_default(kind, &mut c) };
        t.note("nq_controller_config_default", s, &[Ok, UnknownKind], case);
        mutate_config(rng, &mut c);
        let s = unsafe { nq_controller_config_validate(kind, &p, &c, &mut field) };
        t.note(
            "nq_controller_config_validate",
            s,
            &[Ok, UnknownKind, InvalidParams, InvalidConfig],
            case,
        );
        let ptr: *mut c_void = mem.0.as_mut_ptr().cast();
        let s = unsafe { nq_controller_init(ptr, NQ_CONTROLLER_CONTEXT_MAX, kind, &p, &c) };
        t.note(
            "nq_controller_init",
            s,
            &[Ok, UnknownKind, InvalidParams, InvalidConfig],
            case,
        );
        if s != Ok {
            continue;
        }
        let ctx: *mut NqController = ptr.cast();
        let mut applied = NqThrusts {
            thrust: [p.mass * p.gravity / 4.0; 4],
        };
        for _ in 0..20 {
            let (x, w) = (random_state(rng), random_window(rng));
            let mut out = unsafe { core::mem::zeroed::<NqCommand>() };
            let s = unsafe { nq_controller_step(ctx, &x, &w, &applied, &mut out) };
            t.note(
                "nq_controller_step",
                s,
                &[
                    Ok,
                    NonFiniteState,
                    NonFiniteReference,
                    NonFiniteInput,
                    SingularAttitude,
                ],
                case,
            );
            if s == Ok {
                let th = out.thrusts.thrust;
                let r = [
                    out.requested.roll,
                    out.requested.pitch,
                    out.requested.yaw,
                    out.requested.thrust,
                ];
                t.check(finite(&th) && finite(&r), || {
                    format!("case {case}: OK with non-finite command {out:?} for {x:?}")
                });
                applied = out.thrusts;
            }
            let mut next = unsafe { core::mem::zeroed::<NqState>() };
            let s = unsafe { nq_controller_predicted_next(ctx, &mut next) };
            t.note("nq_controller_predicted_next", s, &[Ok, NoPrediction], case);
            if s == Ok {
                t.check(finite(&state_values(&next)), || {
                    format!("case {case}: OK with a non-finite prediction")
                });
            }
        }
    }
}

fn fuzz_sims(rng: &mut Rng, t: &mut Tally, cases: usize) {
    use NqStatus::*;
    let keys = [
        "airframe.ts_s",
        "airframe.mass_kg",
        "airframe.inertia_kg_m2",
        "duration_s",
        "plant.cd",
        "wind.mean_speed_m_s",
        "sensors.position_std_m",
        "trajectory.join_s",
        "seed",
        "limits.max_tilt_deg",
        "plant.substeps",
        "airframe.thrust_max_n",
    ];
    for case in 0..cases {
        let mut settings = vec!["duration_s=12".to_string()];
        for _ in 0..rng.below(3).saturating_sub(1) {
            let key = keys[rng.below(keys.len() as u64) as usize];
            let value = match rng.below(4) {
                0 => format!("{:e}", rng.value(1.0)),
                1 => (rng.next() as i64).to_string(),
                2 => "\"x\"".to_string(),
                _ => format!("[{}, 1]", rng.value(0.03)),
            };
            settings.push(format!("{key}={value}"));
        }
        let owned: Vec<CString> = settings
            .iter()
            .map(|s| CString::new(s.as_str()).unwrap())
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
        let name = CString::new(if rng.below(2) == 0 {
            "circle_wind"
        } else {
            "rossler"
        })
        .unwrap();
        let mut h = null_mut();
        let mut err = [0 as c_char; 128];
        let s = unsafe {
            nq_sim_new(
                if rng.below(4) == 0 {
                    rng.below(6) as u32
                } else {
                    1
                },
                name.as_ptr(),
                ptrs.as_ptr(),
                ptrs.len(),
                &mut h,
                err.as_mut_ptr(),
                err.len(),
            )
        };
        t.note(
            "nq_sim_new",
            s,
            &[Ok, Scenario, InvalidInput, InvalidString],
            case,
        );
        if s != Ok {
            continue;
        }
        for _ in 0..60 {
            let mut thrust = [3.5f64; 4];
            if rng.below(4) == 0 {
                let i = rng.below(4) as usize;
                thrust[i] = rng.value(3.5);
            }
            let mut out = unsafe { core::mem::zeroed::<NqTransition>() };
            let s = unsafe { nq_sim_step(h, &NqThrusts { thrust }, &mut out) };
            t.note("nq_sim_step", s, &[Ok, NonFiniteInput, Ended], case);
            if s == Ok {
                t.check(
                    finite(&state_values(&out.state)) && out.t.is_finite(),
                    || format!("case {case}: OK with a non-finite transition"),
                );
            }
        }
        unsafe { nq_sim_free(h) };
    }
}

fn std_values(s: &NqEstimatorStd) -> Vec<f64> {
    [
        s.position,
        s.velocity,
        s.attitude,
        s.gyro_bias,
        s.accel_bias,
    ]
    .concat()
}

/// A hostile number now and then, else `near`.
fn sometimes(rng: &mut Rng, near: f64) -> f64 {
    if rng.below(8) == 0 {
        rng.value(near)
    } else {
        near * (1.0 + (rng.unit() - 0.5) * 0.2)
    }
}

fn fuzz_horizon(rng: &mut Rng, t: &mut Tally, cases: usize) {
    use NqStatus::*;
    #[repr(C, align(16))]
    struct HorizonMem([u8; NQ_HORIZON_CONTEXT_MAX]);
    let mut mem = Box::new(HorizonMem([0; NQ_HORIZON_CONTEXT_MAX]));
    let base = NqHorizonConfig::from(neuroquad_core::estimator::HorizonConfig::default());
    for case in 0..cases {
        let mut c = base;
        if rng.below(3) == 0 {
            match rng.below(5) {
                0 => c.fusion_period_s = rng.value(0.01),
                1 => c.delay_s = rng.value(0.02),
                2 => c.filter.gyro_noise_density = rng.value(c.filter.gyro_noise_density),
                3 => c.filter.innovation_gate = rng.value(16.0),
                _ => c.filter.max_imu_dt = rng.value(0.05),
            }
        }
        let s0 = neuroquad_core::state::State::at_rest(nalgebra::Vector3::new(0.0, 0.0, 1.0), 0.0);
        let mut init = NqEstimatorInit {
            state: s0.into(),
            gyro_bias: [0.0; 3],
            accel_bias: [0.0; 3],
            std: c.filter.initial_std,
        };
        if rng.below(4) == 0 {
            init.state.z = rng.value(1.0);
            init.std.velocity = rng.value(0.1);
        }
        let ptr: *mut c_void = mem.0.as_mut_ptr().cast();
        let s = unsafe { nq_horizon_init(ptr, NQ_HORIZON_CONTEXT_MAX, &c, &init) };
        t.note(
            "nq_horizon_init",
            s,
            &[Ok, InvalidConfig, NonFiniteInput, Numerical],
            case,
        );
        if s != Ok {
            continue;
        }
        let h: *mut NqHorizon = ptr.cast();
        for k in 0..40 {
            let imu = NqImuSample {
                gyro: [
                    sometimes(rng, 0.1),
                    sometimes(rng, -0.1),
                    sometimes(rng, 0.2),
                ],
                accel: [
                    sometimes(rng, 0.3),
                    sometimes(rng, 0.1),
                    sometimes(rng, 9.8),
                ],
                dt: sometimes(rng, 0.002),
            };
            let s = unsafe { nq_horizon_propagate(h, &imu) };
            t.note(
                "nq_horizon_propagate",
                s,
                &[Ok, NonFiniteInput, BadInterval, Numerical],
                case,
            );
            let mut x = NqState::default();
            let st = unsafe { nq_horizon_state(h, &mut x) };
            t.check(st != Ok || finite(&state_values(&x)), || {
                format!("case {case}: sample {k}: the estimate given is not finite: {x:?}")
            });
            if k % 4 == 3 {
                let m = NqPositionMeasurement {
                    position: [
                        sometimes(rng, 0.01),
                        sometimes(rng, 0.01),
                        sometimes(rng, 1.0),
                    ],
                    std: [sometimes(rng, 0.02); 3],
                    latency_s: sometimes(rng, 0.008),
                };
                let s = unsafe { nq_horizon_update_position(h, &m) };
                t.note(
                    "nq_horizon_update_position",
                    s,
                    &[Ok, NonFiniteInput, InvalidInput, TooOld, QueueFull],
                    case,
                );
            }
            if k % 8 == 7 {
                let m = NqPoseMeasurement {
                    position: [0.0, 0.0, sometimes(rng, 1.0)],
                    position_std: [0.02; 3],
                    quaternion: [sometimes(rng, 1.0), sometimes(rng, 0.01), 0.0, 0.0],
                    attitude_std: sometimes(rng, 0.02),
                    latency_s: sometimes(rng, 0.004),
                };
                let s = unsafe { nq_horizon_update_pose(h, &m) };
                t.note(
                    "nq_horizon_update_pose",
                    s,
                    &[Ok, NonFiniteInput, InvalidInput, TooOld, QueueFull],
                    case,
                );
            }
        }
        let mut x = NqState::default();
        let mut sd = NqEstimatorStd::default();
        let s = unsafe { nq_horizon_state(h, &mut x) };
        t.note("nq_horizon_state", s, &[Ok, Numerical], case);
        let s2 = unsafe { nq_horizon_std(h, &mut sd) };
        t.note("nq_horizon_std", s2, &[Ok], case);
        // An estimate is finite whenever it is given; the filter's own covariance always is.
        t.check(s != Ok || finite(&state_values(&x)), || {
            format!("case {case}: the horizon filter's estimate is not finite: {x:?}")
        });
        t.check(finite(&std_values(&sd)), || {
            format!("case {case}: the horizon filter's std is not finite: {sd:?}")
        });
    }
}

#[test]
fn hostile_values_get_documented_statuses_and_every_ok_is_finite() {
    let mut rng = Rng(0x5EED_0017);
    let mut t = Tally::default();
    let cases = if cfg!(debug_assertions) { 1500 } else { 20_000 };
    fuzz_controllers(&mut rng, &mut t, cases);
    fuzz_sims(&mut rng, &mut t, cases / 15);
    fuzz_horizon(&mut rng, &mut t, cases / 10);
    println!("{} calls", t.calls);
    for ((f, s), n) in &t.seen {
        println!("{f:32} {s:20} {n}");
    }
    let panics: usize = t
        .seen
        .iter()
        .filter(|((_, s), _)| s == "Panic")
        .map(|(_, n)| n)
        .sum();
    println!("panics {panics}, contract breaks {}", t.bad.len());
    assert!(
        t.bad.is_empty(),
        "{} breaks, first: {:?}",
        t.bad.len(),
        &t.bad[..t.bad.len().min(5)]
    );
    // The fuzz reaches past the checks: some controllers fly, some steps are refused.
    for (f, s) in [
        ("nq_controller_step", "Ok"),
        ("nq_controller_init", "InvalidConfig"),
        ("nq_sim_step", "Ok"),
        ("nq_params_validate", "InvalidParams"),
        ("nq_horizon_propagate", "Ok"),
        ("nq_horizon_propagate", "BadInterval"),
        ("nq_horizon_update_pose", "Ok"),
        ("nq_horizon_init", "InvalidConfig"),
    ] {
        assert!(
            t.seen.contains_key(&(f, s.to_string())),
            "{f} never returned {s}"
        );
    }
}
