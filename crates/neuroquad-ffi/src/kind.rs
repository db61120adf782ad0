//! The controller kinds of the ABI: the one table that says, for each kind, its name (the
//! simulator's `--controller` name), its family (which section of [`NqControllerConfig`] it
//! reads and which core type it builds), its preset (what `nq_controller_config_default` sets
//! over the core's defaults) and how it is built.
//!
//! Adding a controller (the simulator's `neuroquad_sim::controllers::NAMES` lists them; every
//! name needs a kind here, in the same order; the simulator appends new names, so a kind
//! keeps its number):
//! * **a kind of an existing family** (a real-vehicle `neural-smc` that is a new preset of
//!   `NeuralSmcConfig`; a new `Se3TunedDesign`): a variant of [`NqControllerKind`] (the next
//!   number, never renumber), a row of [`KINDS`] (name, family, preset, build), and the header
//!   re-blessed (`NQ_BLESS_HEADER=1 cargo test -p neuroquad-ffi --test header`): about ten
//!   lines. If the simulator resolves the new name to an existing `ControllerSpec` variant,
//!   `nq_sim_controller_setup` needs nothing; the preset must make
//!   `nq_controller_config_default` equal the simulator's resolution of empty tables.
//! * **a new option of an existing family** (a field of `NeuralSmcConfig` or
//!   `Se3TunedDesign`, as the neural family's options beyond the paper were added): the
//!   conversions of its section fail to compile until the field has its C twin (flag `u8`,
//!   enumeration `u32`, nested struct `repr(C)`), both conversions and its check in the
//!   section's `validate_*`; then step 6 below (an ABI change).
//! * **a new family** (a new core type, config struct or constructor argument), as `se3-tuned`
//!   was added: also
//!   1. a section struct in [`crate::config`] (its own file under `src/config/` when large, as
//!      [`crate::config::se3_tuned`]) mirroring the core's types field for field: conversions
//!      both ways that destructure the core's structs exhaustively, flags `u8` and
//!      enumerations `u32` checked, and a `validate_*` naming the C field
//!      (`config.se3_tuned.design.lag_inversion`); everything the core constructor takes
//!      besides `Params` belongs in the section (so `se3-tuned`'s `NqActuatorBelief`, which a
//!      new family taking a belief reuses);
//!   2. a field of [`NqControllerConfig`] and its defaults in `core_defaults`;
//!   3. a variant of [`Family`], of [`crate::controller::Inner`] (and its arms in `get`,
//!      `get_mut` and `validate` there);
//!   4. its static signal table in [`crate::telemetry`] from the core's `SIGNALS`, and the
//!      `NQ_MAX_SIGNALS` assertion in `lib.rs`;
//!   5. the `ControllerSpec` arm of `crate::sim::config_of` (the compiler points at it:
//!      the match is exhaustive) and of `tests/kinds.rs`'s defaults test;
//!   6. `NQ_ABI_VERSION` bumped (the layout of `NqControllerConfig` changed; the context
//!      magic in `controller.rs` carries it), the header re-blessed, and the README's
//!      kinds and sizes (`nq_controller_size()` may grow; `NQ_CONTROLLER_CONTEXT_MAX` is the
//!      published bound).
//!
//! `tests/kinds.rs` fails when the simulator knows a controller name that has no kind here,
//! when a kind's defaults differ from what the simulator resolves for that name, or when a
//! kind built through `nq_sim_controller_setup` flies `circle_wind` or `circle_wind_real`
//! differently from the simulator's own controller.

use crate::config::NqControllerConfig;
use crate::controller::Inner;
use crate::nq_core::airframe;
use crate::nq_core::neural::{NeuralSmc, NeuralSmcConfig, NominalSmc};
use crate::nq_core::params::Params;
use crate::nq_core::rhonn::Structure;
use crate::nq_core::se3::{Se3Controller, Se3Gains};
use crate::nq_core::se3_tuned::Se3Tuned;
use crate::types::double;
use core::ffi::CStr;

/// The controllers of `neuroquad-core` (`kind` arguments are `uint32_t` holding one of these).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NqControllerKind {
    /// `neural-smc`: the paper's controller (RHONN + EKF, block control, saturated sliding
    /// mode), rate-carry structure.
    NeuralSmc = 0,
    /// `neural-smc-literal`: the same with eq. (6) as printed (literal structure).
    NeuralSmcLiteral = 1,
    /// `nominal-smc`: the same block control and sliding mode on the nominal model, no
    /// learning (the ablation).
    NominalSmc = 2,
    /// `se3`: the geometric SE(3) tracking baseline (Lee, Leok, McClamroch).
    Se3 = 3,
    /// `se3-tuned`: the SE(3) law with jerk and snap feed-forward, anti-windup integral, a
    /// predictor over the believed delay and a partial inversion of the believed rotor lag,
    /// gains tuned automatically (the strong baseline).
    Se3Tuned = 4,
    /// `neural-smc-vehicle`: the paper's law made to fly a real vehicle (the core's
    /// `NeuralSmcConfig::vehicle()`: delay and lag compensation over the believed actuators,
    /// training on the delivered thrust, reaching laws, body-rate observer, speed terms,
    /// moving-target tilt shaper); the simulator's default controller.
    NeuralSmcVehicle = 5,
}

/// Which section of the configuration a kind reads and which core type it builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// `NqControllerConfig::neural_smc`, `neuroquad_core::neural::NeuralSmc`.
    NeuralSmc,
    /// `NqControllerConfig::se3`, `neuroquad_core::se3::Se3Controller`.
    Se3,
    /// `NqControllerConfig::se3_tuned`, `neuroquad_core::se3_tuned::Se3Tuned`.
    Se3Tuned,
}

/// One row of [`KINDS`].
pub struct KindDef {
    /// The kind.
    pub kind: NqControllerKind,
    /// Its name, as the simulator and `Controller::name` spell it.
    pub name: &'static CStr,
    /// Its family.
    pub family: Family,
    /// Its preset over the core's defaults.
    pub preset: fn(&mut NqControllerConfig),
    /// Build it from validated parameters and configuration.
    pub build: fn(Params, &NqControllerConfig) -> Inner,
}

impl KindDef {
    /// The kind's default configuration: the core's defaults with the preset applied.
    pub fn defaults(&self) -> NqControllerConfig {
        let mut c = NqControllerConfig::core_defaults();
        (self.preset)(&mut c);
        c
    }

    /// [`KindDef::defaults`] brought to the airframe and period `p` (`neuroquad_core::airframe`,
    /// as the simulator's `controllers::resolve` does).
    pub fn defaults_for(&self, p: &Params) -> NqControllerConfig {
        let mut c = self.defaults();
        let tilt = airframe::tilt_limit(p);
        match self.family {
            Family::NeuralSmc => c.neural_smc = airframe::neural_smc(neural(&c), p).into(),
            Family::Se3 => c.se3.design.max_tilt = c.se3.design.max_tilt.min(double(tilt)),
            Family::Se3Tuned => {
                if let Some(mut d) = c.se3_tuned.design.to_core() {
                    d.poles.max_tilt = d.poles.max_tilt.min(tilt);
                    c.se3_tuned.design = d.into();
                }
            }
        }
        c
    }

    /// The name as `&str` (the names are ASCII).
    pub fn name_str(&self) -> &'static str {
        core::str::from_utf8(self.name.to_bytes()).unwrap_or("")
    }
}

fn no_preset(_: &mut NqControllerConfig) {}

/// The neural family's core configuration (validated before any build).
fn neural(c: &NqControllerConfig) -> NeuralSmcConfig {
    c.neural_smc.to_core().unwrap_or_default()
}

fn se3(p: Params, c: &NqControllerConfig) -> Inner {
    let s = &c.se3;
    Inner::Se3(if s.explicit_gains == 1 {
        Se3Controller::new(p, Se3Gains::from(s.gains))
    } else {
        Se3Controller::from_design(p, &s.design.into())
    })
}

fn se3_tuned(p: Params, c: &NqControllerConfig) -> Inner {
    let s = &c.se3_tuned;
    // Validated before any build: `to_core` is `Some`.
    let design = s.design.to_core().unwrap_or_default();
    Inner::Se3Tuned(Se3Tuned::new(p, design, s.belief.into()))
}

/// Every kind, in [`NqControllerKind`] order (`KINDS[k].kind as u32 == k`, tested).
pub static KINDS: [KindDef; 6] = [
    KindDef {
        kind: NqControllerKind::NeuralSmc,
        name: c"neural-smc",
        family: Family::NeuralSmc,
        preset: no_preset,
        build: |p, c| Inner::NeuralSmc(NeuralSmc::new(p, neural(c))),
    },
    KindDef {
        kind: NqControllerKind::NeuralSmcLiteral,
        name: c"neural-smc-literal",
        family: Family::NeuralSmc,
        // Eq. (6) as printed: the rate neurons carry no x_{4..6,k} term.
        preset: |c| {
            c.neural_smc = NeuralSmcConfig {
                structure: Structure::Literal,
                ..neural(c)
            }
            .into()
        },
        build: |p, c| Inner::NeuralSmc(NeuralSmc::new_named(p, neural(c), "neural-smc-literal")),
    },
    KindDef {
        kind: NqControllerKind::NominalSmc,
        name: c"nominal-smc",
        family: Family::NeuralSmc,
        // The core's ablation constructor forces these three as well (rate-carry, zero
        // weights, no learning): the preset shows them in the default configuration.
        preset: |c| {
            c.neural_smc = NeuralSmcConfig {
                structure: Structure::RateCarry,
                initial_weights: [0.0; 9],
                learning: false,
                ..neural(c)
            }
            .into()
        },
        build: |p, c| Inner::NeuralSmc(NominalSmc::new(p, neural(c))),
    },
    KindDef {
        kind: NqControllerKind::Se3,
        name: c"se3",
        family: Family::Se3,
        preset: no_preset,
        build: se3,
    },
    KindDef {
        kind: NqControllerKind::Se3Tuned,
        name: c"se3-tuned",
        family: Family::Se3Tuned,
        preset: no_preset,
        build: se3_tuned,
    },
    KindDef {
        kind: NqControllerKind::NeuralSmcVehicle,
        name: c"neural-smc-vehicle",
        family: Family::NeuralSmc,
        // The whole section: the vehicle preset changes gains, the rate neurons' EKF and every
        // option beyond the paper. Its believed actuators stay the core's default (ideal); the
        // simulator's come from `[controller.model]` (`nq_sim_controller_setup`).
        preset: |c| c.neural_smc = NeuralSmcConfig::vehicle().into(),
        build: |p, c| Inner::NeuralSmc(NeuralSmc::new_named(p, neural(c), "neural-smc-vehicle")),
    },
];

/// The row of kind `kind`, if it is one.
pub fn lookup(kind: u32) -> Option<&'static KindDef> {
    KINDS.get(kind as usize)
}
