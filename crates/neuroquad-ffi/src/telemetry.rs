//! Telemetry descriptors as C strings, derived at compile time from the core's signal tables
//! (`neuroquad_core::neural::SIGNALS` and, for a neural controller with an option beyond the
//! paper on, `SIGNALS_EXTENDED`; `neuroquad_core::se3::SIGNALS`,
//! `neuroquad_core::se3_tuned::SIGNALS`, the group names of
//! `SignalGroup::name`): nothing here retypes a name or a unit. Which table a controller
//! reports is the core's choice (`Controller::signals`), found in [`of`]. Each table is a `static` of
//! NUL-terminated byte arrays, so `NqSignal`'s pointers live as long as the program and need no
//! heap. A name longer than the fixed capacity fails the build (a `const` assertion).

use crate::controller::Inner;
use crate::nq_core::controller::Controller;
use crate::nq_core::telemetry::{Signal, SignalGroup};
use core::ffi::c_char;

/// Capacity of a signal name, with its NUL.
const NAME_CAP: usize = 32;
/// Capacity of a unit, with its NUL.
const UNIT_CAP: usize = 8;
/// Capacity of a group name, with its NUL.
const GROUP_CAP: usize = 24;

/// `s` as a NUL-terminated array of `CAP` bytes (a compile error when it does not fit or
/// contains a NUL).
const fn c_array<const CAP: usize>(s: &str) -> [u8; CAP] {
    let b = s.as_bytes();
    assert!(b.len() < CAP, "telemetry text too long for its C array");
    let mut out = [0u8; CAP];
    let mut i = 0;
    while i < b.len() {
        assert!(b[i] != 0, "telemetry text contains a NUL");
        out[i] = b[i];
        i += 1;
    }
    out
}

/// The C strings of one controller family's signals, in the order of its telemetry.
pub struct CSignals<const N: usize> {
    names: [[u8; NAME_CAP]; N],
    units: [[u8; UNIT_CAP]; N],
    signals: [Signal; N],
}

impl<const N: usize> CSignals<N> {
    /// Built from a core table (in a `static`, at compile time).
    pub const fn new(signals: [Signal; N]) -> Self {
        let mut names = [[0u8; NAME_CAP]; N];
        let mut units = [[0u8; UNIT_CAP]; N];
        let mut i = 0;
        while i < N {
            names[i] = c_array::<NAME_CAP>(signals[i].name);
            units[i] = c_array::<UNIT_CAP>(signals[i].unit);
            i += 1;
        }
        CSignals {
            names,
            units,
            signals,
        }
    }

    fn view(&'static self) -> Table {
        Table {
            names: &self.names,
            units: &self.units,
            signals: &self.signals,
        }
    }
}

/// A family's table without its length in the type.
#[derive(Clone, Copy)]
pub struct Table {
    names: &'static [[u8; NAME_CAP]],
    units: &'static [[u8; UNIT_CAP]],
    /// The core's descriptors, in telemetry order.
    pub signals: &'static [Signal],
}

static NEURAL_SMC: CSignals<{ crate::nq_core::neural::SIGNALS.len() }> =
    CSignals::new(crate::nq_core::neural::SIGNALS);
static NEURAL_SMC_EXTENDED: CSignals<{ crate::nq_core::neural::SIGNALS_EXTENDED.len() }> =
    CSignals::new(crate::nq_core::neural::SIGNALS_EXTENDED);
static SE3: CSignals<{ crate::nq_core::se3::SIGNALS.len() }> =
    CSignals::new(crate::nq_core::se3::SIGNALS);
static SE3_TUNED: CSignals<{ crate::nq_core::se3_tuned::SIGNALS.len() }> =
    CSignals::new(crate::nq_core::se3_tuned::SIGNALS);

static GROUPS: [[u8; GROUP_CAP]; SignalGroup::ALL.len()] = {
    let mut out = [[0u8; GROUP_CAP]; SignalGroup::ALL.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = c_array::<GROUP_CAP>(SignalGroup::ALL[i].name());
        i += 1;
    }
    out
};

/// The signal table of a built controller: its family's, and for the neural family the one
/// the core reports for its configuration (the paper's 38 signals, or the extended table when
/// an option beyond the paper is on; the core decides, and the two tables are told apart by
/// their lengths, asserted distinct below).
pub fn of(ctrl: &Inner) -> Table {
    match ctrl {
        Inner::NeuralSmc(c) => {
            if c.signals().len() == NEURAL_SMC.signals.len() {
                NEURAL_SMC.view()
            } else {
                NEURAL_SMC_EXTENDED.view()
            }
        }
        Inner::Se3(_) => SE3.view(),
        Inner::Se3Tuned(_) => SE3_TUNED.view(),
    }
}

const _: () = assert!(
    crate::nq_core::neural::SIGNALS.len() != crate::nq_core::neural::SIGNALS_EXTENDED.len()
);

/// Index of `g` in `SignalGroup::ALL` (its `group_id`).
fn group_id(g: SignalGroup) -> usize {
    SignalGroup::ALL.iter().position(|a| *a == g).unwrap_or(0)
}

/// The description of one telemetry signal. The strings are static and NUL-terminated (never
/// freed, never NULL).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct NqSignal {
    /// Column name, unique within a controller (`xhat_phi`, `w10_5`, `s1_2`, `se3_att_err`).
    pub name: *const c_char,
    /// SI unit (`rad`, `rad/s`, `m`, `m/s`, `m s`; `1` for dimensionless numbers and flags).
    pub unit: *const c_char,
    /// The group's name (`state_estimate`, `adapted_weight`, `sliding_variable`,
    /// `block_error`, `attitude_reference`, `integrator_state`, `tracking_error`,
    /// `limit_active`, `other`).
    pub group: *const c_char,
    /// The group as a number: its position in the list above.
    pub group_id: u32,
    /// For a `state_estimate`: the index (0..12) of the state component it estimates
    /// (phi, theta, psi, p, q, r, x, y, z, u, v, w); -1 otherwise.
    pub estimates: i32,
}

impl Table {
    /// Number of signals.
    pub fn len(&self) -> usize {
        self.signals.len()
    }

    /// True for a controller without telemetry.
    pub fn is_empty(&self) -> bool {
        self.signals.is_empty()
    }

    /// The descriptor of signal `i`.
    pub fn describe(&self, i: usize) -> Option<NqSignal> {
        let s = self.signals.get(i)?;
        let g = group_id(s.group);
        Some(NqSignal {
            name: self.names[i].as_ptr().cast(),
            unit: self.units[i].as_ptr().cast(),
            group: GROUPS[g].as_ptr().cast(),
            group_id: g as u32,
            estimates: s.estimates.map_or(-1, |e| e as i32),
        })
    }
}
