//! The lane path: [`LANES`] vehicles of one plant integrated together, each number of the
//! vehicles' states a fixed-size array with one lane per vehicle (structure of arrays), so the
//! compiler evaluates the derivative of eq. (4) with its rotor, flapping, drag and wind loads
//! for all of them in SIMD registers. The batch of learning environments
//! ([`crate::env::batch`]) takes it for the plants it covers; every other plant, and the
//! single environment, take the scalar path of [`Plant::rk4_in_place`].
//!
//! # What it covers
//!
//! [`Plant::lane_plant`] gives a [`LanePlant`] for a plant without registered effects, with
//! the identity actuator slot (no lag, no rotor faults: the delivered thrust is the command
//! over the whole sub-step), the `+` layout with blade flapping on and drag on or off: the
//! ideal world's effect set. Anything else is `None` and takes the scalar path. A built-in
//! effect added to [`Plant`] is either refused there or computed by the lane derivative as the
//! scalar path computes it (the tests below compare the two).
//!
//! # Why the numbers are the scalar path's
//!
//! Each lane runs exactly the scalar path's operations in its order: the rotation of
//! `Trig::rotation`, the body wind `Rᵀ V_wind`, the written-out `+` flapping branch of
//! [`super::rotors`], the drag of [`super::drag`], the rigid body's `x'`
//! ([`super::rigid_body`]), RK4's stages and combination (`plant::state`) and the stages'
//! sines and cosines ([`super::sincos`], per lane). IEEE 754 rounds each lane's add, multiply,
//! divide and square root as the scalar instruction does, Rust never fuses a multiply and an
//! add, and the sines and cosines fall back to `libm` per lane where the scalar path does, so
//! every lane's bytes equal the scalar path's (the tests compare them on random states, with
//! and without the AVX2 build). The AVX2 build ([`LanePlant::rk4_checked`] picks it at run time) is
//! the same source compiled for wider registers, without FMA.

use super::sincos::sincos_lanes;
use super::{MassProps, Plant};
use neuroquad_core::model::Trig;
use neuroquad_core::state::{State, Thrusts};

/// Vehicles a lane step integrates together (four `f64` fill one AVX2 register, two SSE2 ones).
pub const LANES: usize = 4;

/// One number of each of the [`LANES`] vehicles.
pub type Lane = [f64; LANES];

// The components of a state, in `State::to_array`'s order.
const PHI: usize = 0;
const THETA: usize = 1;
const PSI: usize = 2;
const P: usize = 3;
const Q: usize = 4;
const R: usize = 5;
const X: usize = 6;
const Y: usize = 7;
const Z: usize = 8;
const U: usize = 9;
const V: usize = 10;
const W: usize = 11;

/// The constants of the rotors' written-out `+` flapping branch ([`super::rotors`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlusFlapping {
    pub(super) arm: f64,
    pub(super) rotor_height: f64,
    pub(super) k_s: f64,
    pub(super) flap_sin: f64,
    pub(super) flap_cos: f64,
    pub(super) inv_flap_vs: f64,
}

/// The constants the lane path reads from a plant it covers (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LanePlant {
    gravity: f64,
    rotors: PlusFlapping,
    /// `Cd` when drag is on.
    cd: Option<f64>,
}

impl Plant {
    /// The lane path's view of this plant, when it covers its effect set (see [`lanes`](self)).
    pub fn lane_plant(&self) -> Option<LanePlant> {
        // Every part named: a part added to the plant fails to compile here until the lanes
        // refuse it or compute it. The geometry and the configuration reach the lanes through
        // the parts built from them; the air's wind is each lane's input.
        let Plant {
            params: _,
            config: _,
            actuators,
            air: _,
            rotors,
            drag,
            body,
            user,
            n_effect_states: _,
        } = self;
        if !user.is_empty() || !actuators.is_identity() {
            return None;
        }
        Some(LanePlant {
            gravity: body.gravity(),
            rotors: rotors.plus_flapping()?,
            cd: drag.coefficient(),
        })
    }
}

/// The rigid-body states of [`LANES`] vehicles, component by component (`State::to_array`'s
/// order).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LaneStates(pub [Lane; 12]);

impl LaneStates {
    /// The states `xs`, one a lane.
    pub fn gather(xs: [&State; LANES]) -> LaneStates {
        let a = xs.map(State::to_array);
        LaneStates(core::array::from_fn(|c| core::array::from_fn(|i| a[i][c])))
    }

    /// Lane `i`'s state.
    pub fn lane(&self, i: usize) -> State {
        State::from_array(core::array::from_fn(|c| self.0[c][i]))
    }

    /// Whether every lane's state passes [`Plant::check`] with the delivered thrusts `thrust`
    /// on a plant the lanes cover (no effect states): every number finite and every pitch
    /// away from ±90 deg. One test of all the lanes; `false` says only that some lane may
    /// fail, and each is then checked alone.
    #[inline(always)]
    pub fn all_pass_check(&self, thrust: &[Lane; 4]) -> bool {
        // `v × 0` is 0 for a finite `v` and NaN otherwise (`math::all_finite`, over lanes).
        let mut zero = [0.0; LANES];
        for l in self.0.iter().chain(thrust.iter()) {
            for i in 0..LANES {
                zero[i] += l[i] * 0.0;
            }
        }
        zero.iter().all(|z| *z == 0.0)
            && !self.0[THETA]
                .iter()
                .any(|t| super::rigid_body::pitch_singular(*t))
    }

    /// `self + h d` (`State::add_scaled` per lane).
    #[inline(always)]
    // Indexed loops over components and lanes: the form the vectoriser takes.
    #[allow(clippy::needless_range_loop)]
    fn add_scaled(&self, h: f64, d: &LaneStates) -> LaneStates {
        let mut out = [[0.0; LANES]; 12];
        for c in 0..12 {
            for i in 0..LANES {
                out[c][i] = self.0[c][i] + h * d.0[c][i];
            }
        }
        LaneStates(out)
    }

    /// `self + h6 (k1 + 2 k2 + 2 k3 + k4)` (`State::rk4_combine` per lane).
    #[inline(always)]
    // Indexed loops over components and lanes: the form the vectoriser takes.
    #[allow(clippy::needless_range_loop)]
    fn rk4_combine(&self, h6: f64, k: [&LaneStates; 4]) -> LaneStates {
        let mut out = [[0.0; LANES]; 12];
        for c in 0..12 {
            for i in 0..LANES {
                let (b1, b2, b3, b4) = (k[0].0[c][i], k[1].0[c][i], k[2].0[c][i], k[3].0[c][i]);
                out[c][i] = self.0[c][i] + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
            }
        }
        LaneStates(out)
    }
}

/// The attitudes' sines and cosines of [`LANES`] vehicles ([`Trig`] per lane).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LaneTrig {
    sf: Lane,
    cf: Lane,
    st: Lane,
    ct: Lane,
    sp: Lane,
    cp: Lane,
}

impl LaneTrig {
    /// The sines and cosines of each lane's attitude: `sincos::trig_of`'s numbers, bit for bit.
    #[inline(always)]
    pub fn of(x: &LaneStates) -> LaneTrig {
        // The three angles of every lane in one loop: the compiler vectorises a loop of
        // `3 LANES` (three loops of `LANES`, unrolled, it leaves scalar).
        let a: [f64; 3 * LANES] = core::array::from_fn(|i| x.0[PHI + i / LANES][i % LANES]);
        let (s, c) = sincos_lanes(a);
        let part =
            |v: &[f64; 3 * LANES], k: usize| -> Lane { core::array::from_fn(|i| v[k * LANES + i]) };
        LaneTrig {
            sf: part(&s, 0),
            cf: part(&c, 0),
            st: part(&s, 1),
            ct: part(&c, 1),
            sp: part(&s, 2),
            cp: part(&c, 2),
        }
    }

    /// `ts`, one a lane.
    pub fn gather(ts: [&Trig; LANES]) -> LaneTrig {
        LaneTrig {
            sf: ts.map(|t| t.sf),
            cf: ts.map(|t| t.cf),
            st: ts.map(|t| t.st),
            ct: ts.map(|t| t.ct),
            sp: ts.map(|t| t.sp),
            cp: ts.map(|t| t.cp),
        }
    }

    /// Lane `i`'s sines and cosines.
    pub fn lane(&self, i: usize) -> Trig {
        Trig {
            sf: self.sf[i],
            cf: self.cf[i],
            st: self.st[i],
            ct: self.ct[i],
            sp: self.sp[i],
            cp: self.cp[i],
        }
    }
}

/// What each lane holds over an RK4 sub-step: its true mass properties, the inertial wind and
/// the delivered thrusts (the command, on the identity actuator slot).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LaneInputs {
    /// Mass, kg.
    pub mass: Lane,
    /// Principal inertia `[I1, I2, I3]`, kg m².
    pub inertia: [Lane; 3],
    /// Inertial wind, m/s.
    pub wind: [Lane; 3],
    /// Rotor thrusts, N.
    pub thrust: [Lane; 4],
}

impl LaneInputs {
    /// Set lane `i` to the mass properties `mp`, the wind `wind` and the thrusts `thrusts`.
    // Indexed loops over components and lanes: the form the vectoriser takes.
    #[allow(clippy::needless_range_loop)]
    pub fn set(&mut self, i: usize, mp: &MassProps, wind: &[f64; 3], thrusts: &Thrusts) {
        self.mass[i] = mp.mass;
        for c in 0..3 {
            self.inertia[c][i] = mp.inertia[c];
            self.wind[c][i] = wind[c];
        }
        for c in 0..4 {
            self.thrust[c][i] = thrusts.0[c];
        }
    }
}

impl LanePlant {
    /// The rigid body's `x'` of each lane under its loads (`Plant::derivative_with`'s body part
    /// per lane; see the module documentation for the order of operations).
    #[inline(always)]
    fn derivative_lanes(&self, x: &LaneStates, tr: &LaneTrig, u: &LaneInputs) -> LaneStates {
        let c = &self.rotors;
        let (l, d, inv_vs) = (c.arm, c.rotor_height, c.inv_flap_vs);
        let (fs, fc) = (c.flap_sin, c.flap_cos);
        let g = self.gravity;
        let x = &x.0;
        let mut out = [[0.0; LANES]; 12];
        for i in 0..LANES {
            let (sf, cf, st, ct, sp, cp) =
                (tr.sf[i], tr.cf[i], tr.st[i], tr.ct[i], tr.sp[i], tr.cp[i]);
            // `Trig::rotation`, row by row.
            let r00 = ct * cp;
            let r01 = sf * st * cp - cf * sp;
            let r02 = cf * st * cp + sf * sp;
            let r10 = ct * sp;
            let r11 = sf * st * sp + cf * cp;
            let r12 = cf * st * sp - sf * cp;
            let r20 = -st;
            let r21 = sf * ct;
            let r22 = cf * ct;
            let (p, q, r) = (x[P][i], x[Q][i], x[R][i]);
            let (vu, vv, vw) = (x[U][i], x[V][i], x[W][i]);
            let (w0, w1, w2) = (u.wind[0][i], u.wind[1][i], u.wind[2][i]);
            // The wind in body axes, `Rᵀ V_wind` (`Air::body_wind`).
            let wbx = r00 * w0 + r10 * w1 + r20 * w2;
            let wby = r01 * w0 + r11 * w1 + r21 * w2;
            let wbz = r02 * w0 + r12 * w1 + r22 * w2;
            // The rotors' `+` flapping branch.
            let ax = wbx - vu;
            let ay = wby - vv;
            let hub = [
                (ax - q * d, ay - (r * l - p * d)),
                (ax - q * d, ay - (-r * l - p * d)),
                (ax - (q * d - r * l), ay + p * d),
                (ax - (q * d + r * l), ay + p * d),
            ];
            let t = [
                u.thrust[0][i],
                u.thrust[1][i],
                u.thrust[2][i],
                u.thrust[3][i],
            ];
            let mut f = [[0.0; 3]; 4];
            for j in 0..4 {
                let du = (hub[j].0 * inv_vs).clamp(-1.0, 1.0);
                let dv = (hub[j].1 * inv_vs).clamp(-1.0, 1.0);
                f[j] = [t[j] * (du * fs), t[j] * (dv * fs), t[j] * fc];
            }
            let rfx = f[0][0] + f[1][0] + f[2][0] + f[3][0];
            let rfy = f[0][1] + f[1][1] + f[2][1] + f[3][1];
            let rfz = f[0][2] + f[1][2] + f[2][2] + f[3][2];
            let mx = -d * (f[0][1] + f[1][1] + f[2][1] + f[3][1]) + l * (f[2][2] - f[3][2]);
            let my = d * (f[0][0] + f[1][0] + f[2][0] + f[3][0]) - l * (f[0][2] - f[1][2]);
            let mut mz = l * (f[0][1] - f[1][1]) - l * (f[2][0] - f[3][0]);
            mz += c.k_s * (t[0] + t[1] - t[2] - t[3]);
            // The drag (zero when off, added as the scalar path adds it).
            let (dx, dy, dz) = match self.cd {
                Some(cd) => {
                    let (gx, gy, gz) = (wbx - vu, wby - vv, wbz - vw);
                    let s = cd * (gx * gx + gy * gy + gz * gz).sqrt();
                    (s * gx, s * gy, s * gz)
                }
                None => (0.0, 0.0, 0.0),
            };
            let (fx, fy, fz) = (rfx + dx, rfy + dy, rfz + dz);
            // The rigid body.
            let (i1, i2, i3) = (u.inertia[0][i], u.inertia[1][i], u.inertia[2][i]);
            out[P][i] = (mx - (q * (i3 * r) - r * (i2 * q))) / i1;
            out[Q][i] = (my - (r * (i1 * p) - p * (i3 * r))) / i2;
            out[R][i] = (mz - (p * (i2 * q) - q * (i1 * p))) / i3;
            let m = u.mass[i];
            out[U][i] = -(q * vw - r * vv) + fx / m + g * st;
            out[V][i] = -(r * vu - p * vw) + fy / m + -g * sf * ct;
            out[W][i] = -(p * vv - q * vu) + fz / m + -g * cf * ct;
            let inv_ct = 1.0 / ct;
            let sq_cr = sf * q + cf * r;
            out[PHI][i] = p + sq_cr * (st * inv_ct);
            out[THETA][i] = cf * q - sf * r;
            out[PSI][i] = sq_cr * inv_ct;
            out[X][i] = r00 * vu + r01 * vv + r02 * vw;
            out[Y][i] = r10 * vu + r11 * vv + r12 * vw;
            out[Z][i] = r20 * vu + r21 * vv + r22 * vw;
        }
        LaneStates(out)
    }

    /// One classical RK4 step of length `h` of every lane in place, from the sines and cosines
    /// `trig` of its attitude, the inputs held (`Plant::rk4_in_place`'s rigid body per lane).
    #[inline(always)]
    fn rk4_lanes(&self, x: &mut LaneStates, trig: &LaneTrig, u: &LaneInputs, h: f64) {
        let half = 0.5 * h;
        let k1 = self.derivative_lanes(x, trig, u);
        let x2 = x.add_scaled(half, &k1);
        let k2 = self.derivative_lanes(&x2, &LaneTrig::of(&x2), u);
        let x3 = x.add_scaled(half, &k2);
        let k3 = self.derivative_lanes(&x3, &LaneTrig::of(&x3), u);
        let x4 = x.add_scaled(h, &k3);
        let k4 = self.derivative_lanes(&x4, &LaneTrig::of(&x4), u);
        *x = x.rk4_combine(h / 6.0, [&k1, &k2, &k3, &k4]);
    }

    /// One RK4 step of length `h` of every lane in place and the sines and cosines of its
    /// end, on the baseline instruction set.
    pub fn rk4_portable(
        &self,
        x: &mut LaneStates,
        trig: &LaneTrig,
        u: &LaneInputs,
        h: f64,
    ) -> LaneTrig {
        self.rk4_lanes(x, trig, u, h);
        LaneTrig::of(x)
    }

    /// [`LanePlant::rk4_portable`] compiled for AVX2 (no FMA: the same numbers).
    ///
    /// # Safety
    /// The CPU must have AVX2 (`is_x86_feature_detected!("avx2")`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub unsafe fn rk4_avx2(
        &self,
        x: &mut LaneStates,
        trig: &LaneTrig,
        u: &LaneInputs,
        h: f64,
    ) -> LaneTrig {
        self.rk4_lanes(x, trig, u, h);
        LaneTrig::of(x)
    }

    /// One RK4 step of length `h` of every lane in place (see [`LanePlant::rk4_portable`]),
    /// returning the sines and cosines of its end and [`LaneStates::all_pass_check`] of it
    /// under the inputs' thrusts, in one call: the AVX2 build (the check compiled with the
    /// step) when the CPU has it.
    #[inline]
    pub fn rk4_checked(
        &self,
        x: &mut LaneStates,
        trig: &LaneTrig,
        u: &LaneInputs,
        h: f64,
    ) -> (LaneTrig, bool) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, checked just above.
                return unsafe { self.rk4_checked_avx2(x, trig, u, h) };
            }
        }
        let t = self.rk4_portable(x, trig, u, h);
        (t, x.all_pass_check(&u.thrust))
    }

    /// [`LanePlant::rk4_checked`] compiled for AVX2 (no FMA: the same numbers).
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn rk4_checked_avx2(
        &self,
        x: &mut LaneStates,
        trig: &LaneTrig,
        u: &LaneInputs,
        h: f64,
    ) -> (LaneTrig, bool) {
        self.rk4_lanes(x, trig, u, h);
        (LaneTrig::of(x), x.all_pass_check(&u.thrust))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{sincos, PlantInput};
    use crate::scenario::builtin;
    use crate::Simulation;
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn same(a: &State, b: &State) -> bool {
        a.to_array()
            .iter()
            .zip(b.to_array().iter())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// A random state, wide enough to reach every branch: flapping saturated and not, angles
    /// inside and outside the sines' kernel range.
    fn random_state(rng: &mut ChaCha8Rng) -> State {
        let mut a = [0.0; 12];
        for (c, v) in a.iter_mut().enumerate() {
            let scale = match c {
                PHI | PSI => 4.0,
                THETA => 1.4,
                P | Q | R => 6.0,
                _ => 8.0,
            };
            *v = scale * rng.random_range(-1.0..=1.0);
        }
        State::from_array(a)
    }

    struct Case {
        x: [State; LANES],
        mp: [MassProps; LANES],
        input: [PlantInput; LANES],
    }

    fn random_case(rng: &mut ChaCha8Rng, nominal: &MassProps) -> Case {
        let x = core::array::from_fn(|_| random_state(rng));
        let mp = core::array::from_fn(|_| MassProps {
            mass: nominal.mass * rng.random_range(0.7..=1.3),
            inertia: nominal.inertia.map(|i| i * rng.random_range(0.7..=1.3)),
        });
        let input = core::array::from_fn(|_| PlantInput {
            command: Thrusts(core::array::from_fn(|_| rng.random_range(0.0..=15.0))),
            wind: Vector3::new(
                rng.random_range(-6.0..=6.0),
                rng.random_range(-6.0..=6.0),
                rng.random_range(-2.0..=2.0),
            ),
        });
        Case { x, mp, input }
    }

    fn lanes_of(c: &Case) -> (LaneStates, LaneTrig, LaneInputs) {
        let x = LaneStates::gather(core::array::from_fn(|i| &c.x[i]));
        let trigs: [Trig; LANES] = core::array::from_fn(|i| sincos::trig_of(&c.x[i]));
        let mut u = LaneInputs::default();
        for i in 0..LANES {
            let w = c.input[i].wind;
            u.set(i, &c.mp[i], &[w.x, w.y, w.z], &c.input[i].command);
        }
        (x, LaneTrig::gather(core::array::from_fn(|i| &trigs[i])), u)
    }

    fn plants() -> Vec<Plant> {
        let mut out = Vec::new();
        for drag in [true, false] {
            let mut sc = builtin("circle_wind").unwrap().unwrap();
            sc.plant.drag = drag;
            out.push(Simulation::new(sc).unwrap().plant.clone());
        }
        out
    }

    #[test]
    fn covers_the_ideal_world_only() {
        let ideal = Simulation::new(builtin("circle_wind").unwrap().unwrap()).unwrap();
        assert!(ideal.plant.lane_plant().is_some());
        let real = Simulation::new(builtin("circle_wind_real").unwrap().unwrap()).unwrap();
        assert!(real.plant.lane_plant().is_none());
        let mut sc = builtin("circle_wind").unwrap().unwrap();
        sc.plant.flapping = false;
        assert!(Simulation::new(sc).unwrap().plant.lane_plant().is_none());
    }

    #[test]
    fn the_lanes_check_passes_exactly_when_every_lane_passes_the_plants() {
        let plant = &plants()[0];
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let edge = core::f64::consts::FRAC_PI_2 - 1e-6;
        let (mut passed, mut refused) = (0, 0);
        for _ in 0..4000 {
            let mut xs: [State; LANES] = core::array::from_fn(|_| random_state(&mut rng));
            let mut thrust: [Lane; 4] = core::array::from_fn(|_| [1.0; LANES]);
            // One lane in four spoilt: a non-finite number, or a pitch at the singularity's
            // margin or a few ulp either side of it.
            if rng.random_range(0..4) == 0 {
                let i = rng.random_range(0..LANES);
                let mut a = xs[i].to_array();
                match rng.random_range(0..4) {
                    0 => {
                        a[rng.random_range(0..12)] =
                            [f64::NAN, f64::INFINITY][rng.random_range(0..2)]
                    }
                    1 => thrust[rng.random_range(0..4)][i] = f64::NEG_INFINITY,
                    _ => {
                        let ulps = rng.random_range(-2i64..=2);
                        let sign = [1.0, -1.0][rng.random_range(0..2)];
                        a[THETA] = sign * f64::from_bits((edge.to_bits() as i64 + ulps) as u64);
                    }
                }
                xs[i] = State::from_array(a);
            }
            let x = LaneStates::gather(core::array::from_fn(|i| &xs[i]));
            let each = (0..LANES).all(|i| {
                let mut s = plant.initial_state(xs[i]);
                s.actuators.thrust = core::array::from_fn(|c| thrust[c][i]);
                plant.check(&s, 0.0).is_ok()
            });
            assert_eq!(x.all_pass_check(&thrust), each, "{xs:?} {thrust:?}");
            if each {
                passed += 1;
            } else {
                refused += 1;
            }
        }
        assert!(
            passed > 1000 && refused > 300,
            "{passed} passed, {refused} refused"
        );
    }

    #[test]
    fn derivative_equals_the_scalar_path_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for plant in plants() {
            let lp = plant.lane_plant().unwrap();
            for _ in 0..2000 {
                let c = random_case(&mut rng, &plant.nominal_mass_props());
                let (x, tr, u) = lanes_of(&c);
                let d = lp.derivative_lanes(&x, &tr, &u);
                for i in 0..LANES {
                    let s = plant.initial_state(c.x[i]);
                    let want = plant
                        .derivative_with(&c.mp[i], 0.0, &s, &tr.lane(i), &c.input[i])
                        .body;
                    assert!(
                        same(&d.lane(i), &want),
                        "lane {i}: {:?} != {want:?}",
                        d.lane(i)
                    );
                }
            }
        }
    }

    #[test]
    fn rk4_equals_the_scalar_path_bit_for_bit_with_and_without_avx2() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for plant in plants() {
            let lp = plant.lane_plant().unwrap();
            let h = plant.params().ts / plant.config().rk4_steps() as f64;
            for _ in 0..2000 {
                let c = random_case(&mut rng, &plant.nominal_mass_props());
                let (x0, tr, u) = lanes_of(&c);
                let mut x = x0;
                let end_trig = lp.rk4_portable(&mut x, &tr, &u, h);
                #[cfg(target_arch = "x86_64")]
                if std::is_x86_feature_detected!("avx2") {
                    let mut y = x0;
                    // SAFETY: the CPU has AVX2.
                    let t = unsafe { lp.rk4_avx2(&mut y, &tr, &u, h) };
                    assert_eq!(
                        format!("{:?}", x.0.map(|l| l.map(f64::to_bits))),
                        format!("{:?}", y.0.map(|l| l.map(f64::to_bits)))
                    );
                    for i in 0..LANES {
                        assert_eq!(
                            format!("{:?}", t.lane(i)),
                            format!("{:?}", end_trig.lane(i))
                        );
                    }
                }
                let mut y = x0;
                let (dispatched, passed) = lp.rk4_checked(&mut y, &tr, &u, h);
                assert_eq!(passed, y.all_pass_check(&u.thrust));
                for i in 0..LANES {
                    let mut s = plant.initial_state(c.x[i]);
                    plant.rk4_in_place(&c.mp[i], 0.0, &mut s, &tr.lane(i), &c.input[i], h, None);
                    assert!(
                        same(&x.lane(i), &s.body),
                        "lane {i}: {:?} != {:?}",
                        x.lane(i),
                        s.body
                    );
                    assert!(same(&y.lane(i), &s.body));
                    let want = sincos::trig_of(&s.body);
                    let got = end_trig.lane(i);
                    let bits = |t: &Trig| [t.sf, t.cf, t.st, t.ct, t.sp, t.cp].map(f64::to_bits);
                    assert_eq!(bits(&got), bits(&want));
                    assert_eq!(bits(&dispatched.lane(i)), bits(&want));
                }
            }
        }
    }
}
