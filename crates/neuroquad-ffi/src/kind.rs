//! The controller kinds of the ABI: the one table that says, for each kind, its name (the
//! simulator's `--controller` name), its family (which section of [`NqControllerConfig`] it
//! reads and which core type it builds), its preset (what `nq_controller_config_default` sets
//! over the core's defaults) and how it is built.
//!
//! Adding a controller (issue 9 will add `se3-tuned` and a real-vehicle `neural-smc`):
//! * a kind of an existing family: a variant of [`NqControllerKind`] (next number, never
//!   renumber) and a row of [`KINDS`] (name, family, preset, build): about ten lines;
//! * a new family: also a section struct in [`crate::config`] (conversions, validation), a
//!   field of [`NqControllerConfig`], a variant of [`crate::controller::Inner`] and its static
//!   signal table in [`crate::telemetry`].
//!
//! `tests/kinds.rs` fails when the simulator knows a controller name that has no kind here, or
//! when a kind's defaults and build differ from what the simulator resolves for that name.

use crate::config::{NqControllerConfig, NqStructure};
use crate::controller::Inner;
use core::ffi::CStr;
use neuroquad_core::neural::{NeuralSmc, NominalSmc};
use neuroquad_core::params::Params;
use neuroquad_core::se3::{Se3Controller, Se3Gains};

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
}

/// Which section of the configuration a kind reads and which core type it builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// `NqControllerConfig::neural_smc`, `neuroquad_core::neural::NeuralSmc`.
    NeuralSmc,
    /// `NqControllerConfig::se3`, `neuroquad_core::se3::Se3Controller`.
    Se3,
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

    /// The name as `&str` (the names are ASCII).
    pub fn name_str(&self) -> &'static str {
        core::str::from_utf8(self.name.to_bytes()).unwrap_or("")
    }
}

fn no_preset(_: &mut NqControllerConfig) {}

/// The neural family's core configuration (validated before any build).
fn neural(c: &NqControllerConfig) -> neuroquad_core::NeuralSmcConfig {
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

/// Every kind, in [`NqControllerKind`] order (`KINDS[k].kind as u32 == k`, tested).
pub static KINDS: [KindDef; 4] = [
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
        preset: |c| c.neural_smc.structure = NqStructure::Literal as u32,
        build: |p, c| Inner::NeuralSmc(NeuralSmc::new(p, neural(c)).named("neural-smc-literal")),
    },
    KindDef {
        kind: NqControllerKind::NominalSmc,
        name: c"nominal-smc",
        family: Family::NeuralSmc,
        // The core's ablation constructor forces these three as well (rate-carry, zero
        // weights, no learning): the preset shows them in the default configuration.
        preset: |c| {
            c.neural_smc.structure = NqStructure::RateCarry as u32;
            c.neural_smc.initial_weights = [0.0; 9];
            c.neural_smc.learning = 0;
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
];

/// The row of kind `kind`, if it is one.
pub fn lookup(kind: u32) -> Option<&'static KindDef> {
    KINDS.get(kind as usize)
}
