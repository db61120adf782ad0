//! The telemetry of [`NeuralSmc`] and [`NominalSmc`](super::NominalSmc): one table of probes (descriptor and
//! reader together, see [`crate::telemetry`]) for the paper's law, and the same table followed
//! by the signals of the options beyond the paper ([`EXTENDED`]), which a controller with any
//! of them on reports instead. The paper's controller keeps exactly its 38 signals. Also the
//! parameters it reports (`visit_params`: every key of its configuration and what is derived
//! from it).

use crate::real::Real;

use super::NeuralSmc;
use crate::telemetry::{self, Probe, Signal, SignalGroup};

/// The telemetry of [`NeuralSmc`] and [`NominalSmc`]: one row per signal, descriptor and
/// value together (see [`crate::telemetry`]).
///
/// `xhat_*`: the identifier's estimate `x̂_k` (eq. 6); `w*`: the adapted weights; `s1_*`, `s2_*`:
/// the sliding variables `S1 = z2`, `S2 = z4` (eqs. 21-23); `z1_*`, `z3_*`: the block errors of
/// blocks A and C; `phi_r`, `theta_r`, `psi_r`: the attitude reference `x1r,k`; `sat_v1`,
/// `sat_v2` are 1 on the steps where eq. (22) / eq. (23) clipped the equivalent control to
/// `v1,0` / `v2,0` (`Command::saturated` stays the mixer's saturation).
pub(super) const TABLE: [Probe<NeuralSmc>; 38] = [
    estimate("xhat_phi", "rad", 0, |c| c.tel.xhat.phi),
    estimate("xhat_theta", "rad", 1, |c| c.tel.xhat.theta),
    estimate("xhat_psi", "rad", 2, |c| c.tel.xhat.psi),
    estimate("xhat_p", "rad/s", 3, |c| c.tel.xhat.p),
    estimate("xhat_q", "rad/s", 4, |c| c.tel.xhat.q),
    estimate("xhat_r", "rad/s", 5, |c| c.tel.xhat.r),
    estimate("xhat_x", "m", 6, |c| c.tel.xhat.x),
    estimate("xhat_y", "m", 7, |c| c.tel.xhat.y),
    estimate("xhat_z", "m", 8, |c| c.tel.xhat.z),
    estimate("xhat_u", "m/s", 9, |c| c.tel.xhat.u),
    estimate("xhat_v", "m/s", 10, |c| c.tel.xhat.v),
    estimate("xhat_w", "m/s", 11, |c| c.tel.xhat.w),
    signal("w4_1", "rad/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.rates[0][0]
    }),
    signal("w4_2", "rad/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.rates[0][1]
    }),
    signal("w5_1", "rad/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.rates[1][0]
    }),
    signal("w5_2", "rad/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.rates[1][1]
    }),
    signal("w6_1", "rad/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.rates[2][0]
    }),
    signal("w6_2", "rad/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.rates[2][1]
    }),
    signal("w10_5", "m/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.velocity[0]
    }),
    signal("w11_5", "m/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.velocity[1]
    }),
    signal("w12_5", "m/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.velocity[2]
    }),
    signal("s1_1", "rad/s", SignalGroup::SlidingVariable, |c| {
        c.tel.s1.x
    }),
    signal("s1_2", "rad/s", SignalGroup::SlidingVariable, |c| {
        c.tel.s1.y
    }),
    signal("s1_3", "rad/s", SignalGroup::SlidingVariable, |c| {
        c.tel.s1.z
    }),
    signal("s2_1", "m/s", SignalGroup::SlidingVariable, |c| c.tel.s2.x),
    signal("s2_2", "m/s", SignalGroup::SlidingVariable, |c| c.tel.s2.y),
    signal("s2_3", "m/s", SignalGroup::SlidingVariable, |c| c.tel.s2.z),
    signal("z1_1", "rad", SignalGroup::BlockError, |c| c.tel.z1.x),
    signal("z1_2", "rad", SignalGroup::BlockError, |c| c.tel.z1.y),
    signal("z1_3", "rad", SignalGroup::BlockError, |c| c.tel.z1.z),
    signal("z3_1", "m", SignalGroup::BlockError, |c| c.tel.z3.x),
    signal("z3_2", "m", SignalGroup::BlockError, |c| c.tel.z3.y),
    signal("z3_3", "m", SignalGroup::BlockError, |c| c.tel.z3.z),
    signal("phi_r", "rad", SignalGroup::AttitudeReference, |c| {
        c.tel.att_ref.x
    }),
    signal("theta_r", "rad", SignalGroup::AttitudeReference, |c| {
        c.tel.att_ref.y
    }),
    signal("psi_r", "rad", SignalGroup::AttitudeReference, |c| {
        c.tel.att_ref.z
    }),
    signal("sat_v1", "1", SignalGroup::LimitActive, |c| {
        c.tel.sat_v1 as u8 as Real
    }),
    signal("sat_v2", "1", SignalGroup::LimitActive, |c| {
        c.tel.sat_v2 as u8 as Real
    }),
];

/// The signals of [`NeuralSmc`] and [`NominalSmc`](super::NominalSmc), in the order of their telemetry.
pub const SIGNALS: [Signal; 38] = telemetry::signals(&TABLE);

const fn estimate(
    name: &'static str,
    unit: &'static str,
    i: usize,
    read: fn(&NeuralSmc) -> Real,
) -> Probe<NeuralSmc> {
    Probe::new(Signal::estimate(name, unit, i), read)
}

const fn signal(
    name: &'static str,
    unit: &'static str,
    group: SignalGroup,
    read: fn(&NeuralSmc) -> Real,
) -> Probe<NeuralSmc> {
    Probe::new(Signal::new(name, unit, group), read)
}

/// The rows of the options beyond the paper: the speed terms' weights `a_{i,j}` of velocity
/// neuron `x_{10+i}` (see [`crate::rhonn::SpeedTerms`]); the actuator model the law
/// compensates with (`act_tau_s`, `act_delay`: the belief `[controller.model]` states, or the
/// candidate `actuator_id` chose); the lap learner's shift of the reference now (`lap_x..z`,
/// inertial, 0 when it is off; [`crate::repetitive`]).
const OPTIONS: [Probe<NeuralSmc>; 11] = [
    signal("a10_drag", "1/m", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.speed[0][0]
    }),
    signal("a10_lin", "1/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.speed[0][1]
    }),
    signal("a11_drag", "1/m", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.speed[1][0]
    }),
    signal("a11_lin", "1/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.speed[1][1]
    }),
    signal("a12_drag", "1/m", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.speed[2][0]
    }),
    signal("a12_lin", "1/s", SignalGroup::AdaptedWeight, |c| {
        c.ident.weights.speed[2][1]
    }),
    signal("act_tau_s", "s", SignalGroup::Other, |c| {
        c.actuator_belief().time_constant_s
    }),
    signal("act_delay", "periods", SignalGroup::Other, |c| {
        c.actuator_belief().delay_steps as Real
    }),
    signal("lap_x", "m", SignalGroup::Other, |c| c.repeat.now().x),
    signal("lap_y", "m", SignalGroup::Other, |c| c.repeat.now().y),
    signal("lap_z", "m", SignalGroup::Other, |c| c.repeat.now().z),
];

/// The paper's table followed by the options' rows.
pub(super) const TABLE_EXTENDED: [Probe<NeuralSmc>; 49] = chain(&TABLE, &OPTIONS);

/// The signals of a [`NeuralSmc`] with any option beyond the paper on: [`SIGNALS`], then the
/// options' signals.
pub const EXTENDED: [Signal; 49] = telemetry::signals(&TABLE_EXTENDED);

/// `a` followed by `b` (`O = N + M`, checked at compile time).
const fn chain<const N: usize, const M: usize, const O: usize>(
    a: &[Probe<NeuralSmc>; N],
    b: &[Probe<NeuralSmc>; M],
) -> [Probe<NeuralSmc>; O] {
    assert!(O == N + M, "chain: O must be N + M");
    let mut out = [const { Probe::new(Signal::new("", "", SignalGroup::Other), zero) }; O];
    let mut i = 0;
    while i < O {
        let row = if i < N { &a[i] } else { &b[i - N] };
        out[i] = Probe::new(row.signal, row.read);
        i += 1;
    }
    out
}

fn zero(_: &NeuralSmc) -> Real {
    0.0
}

impl NeuralSmc {
    /// Every option of the configuration in use (the rows of [`super::OPTIONS`], under their
    /// `summary.json` names), the actuators it believes and the bounds derived from it.
    pub(super) fn report_params(&self, visit: &mut dyn FnMut(&str, Real)) {
        let c = &self.config;
        crate::options::visit_values(&super::OPTIONS, c, visit);
        visit("tilt_accel_limit_rad_s2", self.tilt_accel_limit());
        visit("v1_0", self.bounds.v1_0);
        visit("v2_0", self.bounds.v2_0);
        visit("actuator_time_constant_s", c.actuator.time_constant_s);
        visit("actuator_delay_steps", c.actuator.delay_steps as Real);
    }
}
