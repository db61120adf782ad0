//! Typed telemetry: the internal signals a controller exposes (identifier estimates, adapted
//! weights, sliding variables, block errors, references, limit flags), each described once by a
//! [`Signal`] (name, unit, group) and read by one function, in one table per controller.
//!
//! A controller keeps a `const` table of [`Probe`]s, one row per signal: the descriptor and a
//! function that reads the value off the controller. The descriptor list handed to loggers
//! ([`crate::Controller::signals`]) is derived from that table at compile time by [`signals`],
//! and the values ([`crate::Controller::telemetry`]) are read through the same rows by [`read`],
//! so names, units and values cannot drift apart. Front ends select signals by their declared
//! [`SignalGroup`] (the identification-error figure takes every [`SignalGroup::StateEstimate`]),
//! never by a name prefix. Everything is static: no heap, usable on the vehicle.
//!
//! ```
//! use neuroquad_core::telemetry::{self, Probe, Signal, SignalGroup};
//!
//! struct Pd { err: f64, saturated: bool }
//!
//! const TABLE: [Probe<Pd>; 2] = [
//!     Probe::new(Signal::new("pd_err", "m", SignalGroup::TrackingError), |c| c.err),
//!     Probe::new(Signal::new("pd_sat", "1", SignalGroup::LimitActive), |c| c.saturated as u8 as f64),
//! ];
//! const SIGNALS: [Signal; 2] = telemetry::signals(&TABLE);
//!
//! let c = Pd { err: 0.25, saturated: true };
//! let mut out = [0.0; 2];
//! telemetry::read(&c, &TABLE, &mut out);
//! assert_eq!(out, [0.25, 1.0]);
//! assert_eq!(SIGNALS[0].name, "pd_err");
//! assert_eq!(SIGNALS[1].group, SignalGroup::LimitActive);
//! ```

use crate::real::Real;

/// What kind of quantity a signal is. Figures and loggers select signals by group.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SignalGroup {
    /// The identifier's one-step estimate `x̂` of a plant state component (eq. 6); the state
    /// component is [`Signal::estimates`].
    StateEstimate,
    /// An adapted weight of the RHONN, trained on-line by the EKF (eq. 6, Section III-A).
    AdaptedWeight,
    /// A sliding variable `S` of the discrete-time sliding mode (eqs. 21-23).
    SlidingVariable,
    /// A block-control tracking error `z` (eqs. 7-20).
    BlockError,
    /// An attitude reference the controller produced (the red boxes of Fig. 4, SE(3)'s `Rd`).
    AttitudeReference,
    /// The state of an integrator inside the controller.
    IntegratorState,
    /// A tracking error the controller computed for itself (e.g. SE(3)'s attitude error angle).
    TrackingError,
    /// 1 on the steps where a limit of the law was active, 0 otherwise.
    LimitActive,
    /// Anything else.
    Other,
}

impl SignalGroup {
    /// Every group, in declaration order.
    pub const ALL: [SignalGroup; 9] = [
        SignalGroup::StateEstimate,
        SignalGroup::AdaptedWeight,
        SignalGroup::SlidingVariable,
        SignalGroup::BlockError,
        SignalGroup::AttitudeReference,
        SignalGroup::IntegratorState,
        SignalGroup::TrackingError,
        SignalGroup::LimitActive,
        SignalGroup::Other,
    ];

    /// A short snake_case name (for metadata files and bindings).
    pub const fn name(self) -> &'static str {
        match self {
            SignalGroup::StateEstimate => "state_estimate",
            SignalGroup::AdaptedWeight => "adapted_weight",
            SignalGroup::SlidingVariable => "sliding_variable",
            SignalGroup::BlockError => "block_error",
            SignalGroup::AttitudeReference => "attitude_reference",
            SignalGroup::IntegratorState => "integrator_state",
            SignalGroup::TrackingError => "tracking_error",
            SignalGroup::LimitActive => "limit_active",
            SignalGroup::Other => "other",
        }
    }
}

/// The description of one telemetry signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Signal {
    /// Column name, unique within a controller (`xhat_phi`, `w10_5`, `s1_2`, ...).
    pub name: &'static str,
    /// SI unit (`rad`, `rad/s`, `m`, `m/s`, `m s`; `1` for dimensionless numbers and flags).
    pub unit: &'static str,
    /// What kind of quantity it is.
    pub group: SignalGroup,
    /// For a [`SignalGroup::StateEstimate`]: the index (0..12) in
    /// [`crate::state::STATE_NAMES`] of the state component it estimates.
    pub estimates: Option<usize>,
}

impl Signal {
    /// A signal that estimates no state component.
    pub const fn new(name: &'static str, unit: &'static str, group: SignalGroup) -> Self {
        Signal {
            name,
            unit,
            group,
            estimates: None,
        }
    }

    /// An estimate of state component `index` (0..12, the paper's `x_{index+1}`).
    pub const fn estimate(name: &'static str, unit: &'static str, index: usize) -> Self {
        Signal {
            name,
            unit,
            group: SignalGroup::StateEstimate,
            estimates: Some(index),
        }
    }
}

/// One row of a controller's telemetry table: a signal and how to read its value off `C`.
pub struct Probe<C> {
    /// The descriptor.
    pub signal: Signal,
    /// Reads the current value.
    pub read: fn(&C) -> Real,
}

impl<C> Probe<C> {
    /// A row (a `const fn`, so tables are `const`).
    pub const fn new(signal: Signal, read: fn(&C) -> Real) -> Self {
        Probe { signal, read }
    }
}

/// The descriptors of a table, in its order (evaluated at compile time in a `const`).
pub const fn signals<C, const N: usize>(table: &[Probe<C>; N]) -> [Signal; N] {
    let mut out = [Signal::new("", "", SignalGroup::Other); N];
    let mut i = 0;
    while i < N {
        out[i] = table[i].signal;
        i += 1;
    }
    out
}

/// Read every row of `table` into `out` (up to the shorter of the two). Values are made finite
/// so a log never holds NaN or infinities: NaN is written as 0, ±∞ as ±`f64::MAX` (only
/// astronomically large finite inputs produce them).
pub fn read<C>(c: &C, table: &[Probe<C>], out: &mut [Real]) {
    for (o, row) in out.iter_mut().zip(table) {
        let v = (row.read)(c);
        *o = if v.is_nan() {
            0.0
        } else {
            crate::math::clamp(v, Real::MIN, Real::MAX)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Two {
        a: Real,
    }

    const TABLE: [Probe<Two>; 2] = [
        Probe::new(Signal::estimate("xhat_p", "rad/s", 3), |c| c.a),
        Probe::new(Signal::new("flag", "1", SignalGroup::LimitActive), |c| {
            c.a * 2.0
        }),
    ];

    #[test]
    fn descriptors_follow_the_table_and_values_are_made_finite() {
        const S: [Signal; 2] = signals(&TABLE);
        assert_eq!(S[0].estimates, Some(3));
        assert_eq!(S[0].group, SignalGroup::StateEstimate);
        assert_eq!(S[1].name, "flag");
        let mut out = [7.0; 3];
        read(&Two { a: Real::NAN }, &TABLE, &mut out);
        assert_eq!(out, [0.0, 0.0, 7.0]);
        read(&Two { a: Real::INFINITY }, &TABLE, &mut out[..1]);
        assert_eq!(out[0], Real::MAX);
        read(&Two { a: 1.5 }, &TABLE, &mut out);
        assert_eq!(&out[..2], &[1.5, 3.0]);
    }

    #[test]
    fn group_names_are_unique() {
        for (i, a) in SignalGroup::ALL.iter().enumerate() {
            for b in &SignalGroup::ALL[i + 1..] {
                assert_ne!(a.name(), b.name());
            }
        }
    }
}
