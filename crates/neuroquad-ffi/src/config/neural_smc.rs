//! The `neural_smc` section: the controller's options by name, over the core's one table of
//! them (`neuroquad_core::neural::OPTIONS`: the RHONN structure of eq. 6, the block-control
//! gains of eqs. 7-20, the identifier's weight filters, the sliding mode's budget of eqs.
//! 21-23, the angle-reference law and every feature beyond the paper that flies it on a real
//! vehicle, `neural-smc-vehicle`). A C program reads and writes an option with
//! `nq_neural_smc_get` / `nq_neural_smc_set` and the key a scenario's
//! `[controller.neural_smc]` table uses (`"k1"`, `"k1[2]"`, `"lag_compensation.share"`); the
//! values sit in `NqNeuralSmcConfig::values` in the table's order, which is not part of the
//! ABI. A new option of the core is therefore no change of this section or of the header.
//!
//! The believed actuators and the initial weights are fields of their own, as before: the
//! simulator fills the actuators from `[controller.model]` and the weights from the run's
//! seed, so `nq_sim_controller_setup` returns them and a round trip is exact.

use super::{bad, Invalid, NqActuatorBelief};
use crate::nq_core::neural::{ActuatorModel, NeuralSmcConfig, MAX_DELAY_STEPS, OPTIONS};
use crate::nq_core::options::{self, OptionDef};
use crate::types::{double, real};
use core::ffi::{c_char, CStr};

/// The longest transport delay, in control periods, `neural_smc.actuator.delay_steps` may
/// hold (the core's `neural::MAX_DELAY_STEPS`, the simulator's limit of
/// `[controller.model] delay_steps` too; `se3-tuned`'s predictor covers `NQ_MAX_DELAY_STEPS`).
pub const NQ_NEURAL_SMC_MAX_DELAY_STEPS: u32 = 32;
const _: () = assert!(NQ_NEURAL_SMC_MAX_DELAY_STEPS as usize == MAX_DELAY_STEPS);

/// The number of option values `NqNeuralSmcConfig::values` holds (room for the options the
/// core adds without a change of layout; checked at compile time).
pub const NQ_NEURAL_SMC_VALUES: usize = 96;
const SLOTS: usize = options::slots(&OPTIONS);
const _: () = assert!(SLOTS <= NQ_NEURAL_SMC_VALUES);

/// The `neural_smc` family (`neural-smc`, `neural-smc-literal`, `nominal-smc`,
/// `neural-smc-vehicle`). Set and read the options with `nq_neural_smc_set` /
/// `nq_neural_smc_get` by their scenario keys (the book's reference page of the controller
/// options lists them with unit, range and default); start from
/// `nq_controller_config_default(kind, ...)`, which holds the kind's preset.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqNeuralSmcConfig {
    /// What the controller believes about its actuators (the simulator's
    /// `[controller.model]`): rotor time constant, s, finite and >= 0, and transport delay,
    /// control periods, at most `NQ_NEURAL_SMC_MAX_DELAY_STEPS`. Read only by the features
    /// that model the actuators (`delay_compensation`, `lag_compensation`,
    /// `train_on_delivered`).
    pub actuator: NqActuatorBelief,
    /// Initial adapted weights [w41, w42, w51, w52, w61, w62, w10_5, w11_5, w12_5]. The
    /// simulator draws them uniformly on [0, 1] from the run's seed (ChaCha8); the default is
    /// 0.5 each. `nq_sim_controller_setup` gives the ones a Rust run of a scenario uses.
    pub initial_weights: [f64; 9],
    /// The options' values, in the order of the core's table (flags 0 or 1, a choice its
    /// index): use `nq_neural_smc_set` / `nq_neural_smc_get`, not positions.
    pub values: [f64; NQ_NEURAL_SMC_VALUES],
}

/// The first slot of each row of [`OPTIONS`].
const fn offsets() -> [usize; OPTIONS.len()] {
    let mut out = [0; OPTIONS.len()];
    let mut i = 1;
    while i < OPTIONS.len() {
        out[i] = out[i - 1] + OPTIONS[i - 1].len;
        i += 1;
    }
    out
}
const OFFSETS: [usize; OPTIONS.len()] = offsets();

/// The longest C field path of a slot (`config.neural_smc.<key>[i]` and its NUL).
const FIELD_LEN: usize = 72;
const PREFIX: &[u8] = b"config.neural_smc.";

/// `config.neural_smc.<key>` (with `[i]` for an element of a per-axis option) of every slot,
/// NUL-terminated, for the `field` a refusal names.
const fn fields() -> [[u8; FIELD_LEN]; NQ_NEURAL_SMC_VALUES] {
    let mut out = [[0u8; FIELD_LEN]; NQ_NEURAL_SMC_VALUES];
    let mut row = 0;
    while row < OPTIONS.len() {
        let def = &OPTIONS[row];
        let mut e = 0;
        while e < def.len {
            let slot = &mut out[OFFSETS[row] + e];
            let mut n = 0;
            let mut i = 0;
            while i < PREFIX.len() {
                slot[n] = PREFIX[i];
                n += 1;
                i += 1;
            }
            let key = def.key.as_bytes();
            i = 0;
            while i < key.len() {
                slot[n] = key[i];
                n += 1;
                i += 1;
            }
            if def.len > 1 {
                slot[n] = b'[';
                slot[n + 1] = b'0' + e as u8;
                slot[n + 2] = b']';
                n += 3;
            }
            assert!(n < FIELD_LEN, "a C field path is too long");
            e += 1;
        }
        row += 1;
    }
    out
}
static FIELDS: [[u8; FIELD_LEN]; NQ_NEURAL_SMC_VALUES] = fields();

/// The C field path of slot `slot`.
fn field(slot: usize) -> &'static CStr {
    FIELDS
        .get(slot)
        .and_then(|b| CStr::from_bytes_until_nul(b).ok())
        .unwrap_or(c"config.neural_smc")
}

impl From<ActuatorModel> for NqActuatorBelief {
    /// A delay beyond `u32` (never flown: the core caps it at `MAX_DELAY_STEPS`) saturates.
    fn from(m: ActuatorModel) -> Self {
        let ActuatorModel {
            time_constant_s,
            delay_steps,
        } = m;
        NqActuatorBelief {
            time_constant_s: double(time_constant_s),
            delay_steps: u32::try_from(delay_steps).unwrap_or(u32::MAX),
        }
    }
}

impl From<NqActuatorBelief> for ActuatorModel {
    fn from(b: NqActuatorBelief) -> Self {
        ActuatorModel {
            time_constant_s: real(b.time_constant_s),
            delay_steps: b.delay_steps as usize,
        }
    }
}

impl From<NeuralSmcConfig> for NqNeuralSmcConfig {
    fn from(c: NeuralSmcConfig) -> Self {
        let mut values = [0.0; NQ_NEURAL_SMC_VALUES];
        for (row, def) in OPTIONS.iter().enumerate() {
            for i in 0..def.len {
                values[OFFSETS[row] + i] = (def.get)(&c, i);
            }
        }
        NqNeuralSmcConfig {
            actuator: c.actuator.into(),
            initial_weights: double(c.initial_weights),
            values: double(values),
        }
    }
}

/// Whether `row`'s value is read: its feature is on (by the flag's raw value), or it is a
/// feature's flag or a key of the core law.
fn read(values: &[f64; NQ_NEURAL_SMC_VALUES], row: usize) -> bool {
    let def: &OptionDef<NeuralSmcConfig> = &OPTIONS[row];
    if def.is_enabled_flag() {
        return true;
    }
    let Some(group) = def.group() else {
        return true;
    };
    OPTIONS
        .iter()
        .position(|d| d.is_enabled_flag() && d.group() == Some(group))
        .is_none_or(|flag| values[OFFSETS[flag]] == 1.0)
}

impl NqNeuralSmcConfig {
    /// The core's configuration; `None` when a value that is read fails its row's check
    /// (`validate_neural` names the field).
    pub fn to_core(&self) -> Option<NeuralSmcConfig> {
        let mut c = NeuralSmcConfig {
            actuator: self.actuator.into(),
            initial_weights: real(self.initial_weights),
            ..NeuralSmcConfig::default()
        };
        for (row, def) in OPTIONS.iter().enumerate() {
            if !read(&self.values, row) {
                continue;
            }
            for i in 0..def.len {
                let v = self.values[OFFSETS[row] + i];
                options::check(def, None, real(v)).ok()?;
                (def.set)(&mut c, i, real(v));
            }
        }
        Some(c)
    }

    /// Set option `key` as [`nq_neural_smc_set`] does; `false` (nothing changed) for an
    /// unknown key or a value out of range.
    pub fn set(&mut self, key: &str, value: f64) -> bool {
        match Self::slots_of(key) {
            Some((row, first, n)) if options::check(&OPTIONS[row], None, real(value)).is_ok() => {
                self.values[first..first + n].fill(value);
                true
            }
            _ => false,
        }
    }

    /// The index in [`NqNeuralSmcConfig::values`] of option `key` (`"k1[2]"`: of that element);
    /// the order is the core table's, not part of the ABI.
    pub fn slot(key: &str) -> Option<usize> {
        Self::slots_of(key).map(|(_, first, _)| first)
    }

    /// Option `key` (element 0 of a per-axis one), as [`nq_neural_smc_get`] reads it.
    pub fn get(&self, key: &str) -> Option<f64> {
        Self::slots_of(key).map(|(_, first, _)| self.values[first])
    }

    /// The slot of `key` (`"k1"` for all three elements, `"k1[2]"` for one) and how many
    /// slots it covers.
    fn slots_of(key: &str) -> Option<(usize, usize, usize)> {
        let (name, index) = match key.strip_suffix(']').and_then(|k| k.split_once('[')) {
            Some((name, i)) => (name, Some(i.parse::<usize>().ok()?)),
            None => (key, None),
        };
        let row = OPTIONS.iter().position(|d| d.key == name)?;
        match index {
            Some(i) if i < OPTIONS[row].len && OPTIONS[row].len > 1 => {
                Some((row, OFFSETS[row] + i, 1))
            }
            Some(_) => None,
            None => Some((row, OFFSETS[row], OPTIONS[row].len)),
        }
    }
}

/// Check the `neural_smc` section: every option that is read against its row of the core's
/// table (the ranges a scenario's `[controller.neural_smc]` is checked against), a feature on
/// without what it needs (the field names the feature's `enabled`; the reference page names
/// what it needs), each weight filter's `p_min <= p0 <= p_max`, the believed actuators and
/// the initial weights.
pub(crate) fn validate_neural(c: &NqNeuralSmcConfig) -> Result<(), Invalid> {
    for (row, def) in OPTIONS.iter().enumerate() {
        if !read(&c.values, row) {
            continue;
        }
        for i in 0..def.len {
            let slot = OFFSETS[row] + i;
            options::check(def, None, real(c.values[slot])).map_err(|_| bad(field(slot)))?;
        }
    }
    if !crate::types::all_finite(&c.initial_weights) {
        return Err(bad(c"config.neural_smc.initial_weights"));
    }
    if !(c.actuator.time_constant_s.is_finite() && c.actuator.time_constant_s >= 0.0) {
        return Err(bad(c"config.neural_smc.actuator.time_constant_s"));
    }
    if c.actuator.delay_steps > NQ_NEURAL_SMC_MAX_DELAY_STEPS {
        return Err(bad(c"config.neural_smc.actuator.delay_steps"));
    }
    let core = c.to_core().ok_or(bad(c"config.neural_smc"))?;
    core.check().map_err(|e| {
        let row = OPTIONS.iter().position(|d| d.key == e.key).unwrap_or(0);
        bad(field(OFFSETS[row] + e.index.unwrap_or(0)))
    })
}

/// Set the option `key` of `config` (its `[controller.neural_smc]` key: `"k1"` sets all three
/// elements, `"k1[2]"` one; a flag is 0 or 1, a choice its index: `structure` 0 literal, 1
/// rate-carry; `angle_law` 0 held-one-step, 1 look-ahead) to `value`, checked against the
/// option's range.
///
/// Statuses: `NULL_POINTER`, `INVALID_CONFIG` (an unknown key, or a value out of range;
/// nothing is changed).
///
/// # Safety
/// `config` must be NULL or writable, `key` NULL or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn nq_neural_smc_set(
    config: *mut NqNeuralSmcConfig,
    key: *const c_char,
    value: f64,
) -> crate::NqStatus {
    crate::status::run(|| {
        let key = crate::mem::read_key(key)?;
        let mut c = crate::mem::read_in(config)?;
        let (row, first, n) =
            NqNeuralSmcConfig::slots_of(key).ok_or(crate::NqStatus::InvalidConfig)?;
        options::check(&OPTIONS[row], None, real(value))
            .map_err(|_| crate::NqStatus::InvalidConfig)?;
        c.values[first..first + n].fill(value);
        crate::mem::write_out(config, c)
    })
}

/// Read the option `key` of `config` into `*out` (`"k1"` reads element 0).
///
/// Statuses: `NULL_POINTER`, `INVALID_CONFIG` (an unknown key).
///
/// # Safety
/// `config` must be NULL or readable, `key` NULL or a NUL-terminated string, `out` NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn nq_neural_smc_get(
    config: *const NqNeuralSmcConfig,
    key: *const c_char,
    out: *mut f64,
) -> crate::NqStatus {
    crate::status::run(|| {
        let key = crate::mem::read_key(key)?;
        let c = crate::mem::read_in(config)?;
        let (_, first, _) =
            NqNeuralSmcConfig::slots_of(key).ok_or(crate::NqStatus::InvalidConfig)?;
        crate::mem::write_out(out, c.values[first])
    })
}
