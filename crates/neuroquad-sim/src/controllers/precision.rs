//! The precision a controller flies in (`[controller] precision`): `f64`, the simulator's own
//! arithmetic, or `f32`, the arithmetic of a flight controller whose FPU is single precision
//! (the Crazyflie's Cortex-M4F), flown by the same source compiled in single precision
//! (`neuroquad-core-f32`).
//!
//! An `f32` controller is the resolved [`ControllerSpec`] carried into the single-precision
//! core: every configuration crosses through its option table (the one declaration of every
//! key, read from one core and written into the other, key by key), the vehicle parameters and
//! the actuator belief field by field. At every step the adapter rounds what the controller
//! receives (state, reference window, applied thrusts, the period's measurements) to `f32` and
//! widens what it returns (command, prediction, telemetry) exactly ([`crate::convert`], the
//! crossing the single-precision estimators share), so the rest of the simulator does not know
//! which precision flies.

use super::{BoxedController, ControllerSpec};
use crate::convert::{Narrow, Widen};
use neuroquad_core as wide;
use neuroquad_core::options::OptionDef;
use neuroquad_core_f32 as single;
use serde::Deserialize;

/// The arithmetic a controller flies in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Double precision: the simulator's arithmetic (and the paper scenarios' golden hashes).
    #[default]
    F64,
    /// Single precision: the flight build's arithmetic (`neuroquad-core-f32`).
    F32,
}

impl Precision {
    /// Its name as a scenario writes it.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }
}

/// Write every option of `from` (the f64 core's rows `wide`) into `into` (the f32 core's rows
/// `narrow`, the same declaration compiled in single precision: the same keys in the same
/// order), each value rounded to `f32`.
fn through_table<W, N>(
    wide: &[OptionDef<W>],
    narrow: &[single::options::OptionDef<N>],
    from: &W,
    into: &mut N,
) {
    debug_assert_eq!(wide.len(), narrow.len());
    for (w, n) in wide.iter().zip(narrow) {
        debug_assert_eq!(w.key, n.key);
        for i in 0..w.len {
            (n.set)(into, i, (w.get)(from, i).narrow());
        }
    }
}

/// The `neural_smc` family's configuration in single precision: its option table, the
/// actuators it believes in and its initial weights.
pub fn neural_config(c: &wide::NeuralSmcConfig) -> single::NeuralSmcConfig {
    let mut out = single::NeuralSmcConfig {
        actuator: single::neural::ActuatorModel {
            time_constant_s: c.actuator.time_constant_s.narrow(),
            delay_steps: c.actuator.delay_steps,
        },
        initial_weights: c.initial_weights.narrow(),
        ..single::NeuralSmcConfig::default()
    };
    through_table(
        &wide::neural::OPTIONS,
        &single::neural::OPTIONS,
        c,
        &mut out,
    );
    out
}

/// The SE(3) design in single precision.
pub fn se3_design(d: &wide::se3::Se3Design) -> single::se3::Se3Design {
    let mut out = single::se3::Se3Design::DEFAULT;
    through_table(&wide::se3::OPTIONS, &single::se3::OPTIONS, d, &mut out);
    out
}

/// The tuned SE(3) design in single precision.
pub fn se3_tuned_design(d: &wide::se3_tuned::Se3TunedDesign) -> single::se3_tuned::Se3TunedDesign {
    let mut out = single::se3_tuned::Se3TunedDesign::DEFAULT;
    through_table(
        &wide::se3_tuned::OPTIONS,
        &single::se3_tuned::OPTIONS,
        d,
        &mut out,
    );
    out
}

/// The INDI design in single precision.
pub fn indi_design(d: &wide::indi::IndiDesign) -> single::indi::IndiDesign {
    let mut out = single::indi::IndiDesign::DEFAULT;
    through_table(&wide::indi::OPTIONS, &single::indi::OPTIONS, d, &mut out);
    out
}

/// The actuator belief of `se3-tuned` and `indi` in single precision.
pub fn belief(b: &wide::se3_tuned::ActuatorBelief) -> single::se3_tuned::ActuatorBelief {
    single::se3_tuned::ActuatorBelief {
        time_constant_s: b.time_constant_s.narrow(),
        delay_steps: b.delay_steps,
    }
}

/// The controller `spec` describes, flown in single precision for a vehicle it believes has
/// the parameters `p`.
pub fn build_f32(spec: &ControllerSpec, p: wide::Params) -> BoxedController {
    let q = p.narrow();
    let inner: Box<dyn single::Controller + Send> = match spec {
        ControllerSpec::NeuralSmc { name, config } => {
            Box::new(single::NeuralSmc::new(q, neural_config(config)).named(name))
        }
        ControllerSpec::Se3 { design } => Box::new(single::se3::Se3Controller::from_design(
            q,
            &se3_design(design),
        )),
        ControllerSpec::Se3Tuned { design, belief: b } => Box::new(
            single::se3_tuned::Se3Tuned::new(q, se3_tuned_design(design), belief(b)),
        ),
        ControllerSpec::Indi { design, belief: b } => {
            Box::new(single::indi::Indi::new(q, indi_design(design), belief(b)))
        }
    };
    // The f64 twin of the same spec names the signals (the tables are the same declaration;
    // the simulator's types are the f64 core's) and reports the configuration as written.
    Box::new(Single {
        inner,
        twin: spec.build(p),
    })
}

/// A single-precision controller behind the f64 [`wide::Controller`] interface.
struct Single {
    inner: Box<dyn single::Controller + Send>,
    /// The same controller in f64, never stepped: its signal table and parameters.
    twin: BoxedController,
}

impl wide::Controller for Single {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn step(
        &mut self,
        x: &wide::State,
        reference: &wide::RefWindow,
        applied: &wide::Thrusts,
    ) -> Result<wide::Command, wide::ControlError> {
        self.inner
            .step(&x.narrow(), &reference.narrow(), &applied.narrow())
            .map(|c| c.widen())
            .map_err(|e| e.widen())
    }

    fn step_measured(
        &mut self,
        m: &wide::Measurements,
        x: &wide::State,
        reference: &wide::RefWindow,
        applied: &wide::Thrusts,
    ) -> Result<wide::Command, wide::ControlError> {
        self.inner
            .step_measured(
                &m.narrow(),
                &x.narrow(),
                &reference.narrow(),
                &applied.narrow(),
            )
            .map(|c| c.widen())
            .map_err(|e| e.widen())
    }

    fn signals(&self) -> &'static [wide::Signal] {
        self.twin.signals()
    }

    fn telemetry(&self, out: &mut [f64]) {
        let mut buf = [0.0f32; MAX_SIGNALS];
        let n = out.len().min(MAX_SIGNALS);
        self.inner.telemetry(&mut buf[..n]);
        for (o, v) in out.iter_mut().zip(&buf[..n]) {
            *o = v.widen();
        }
    }

    fn predicted_next(&self) -> Option<wide::State> {
        self.inner.predicted_next().widen()
    }

    fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        self.twin.visit_params(visit);
    }
}

/// More signals than any controller's table holds.
const MAX_SIGNALS: usize = 128;

#[cfg(test)]
mod tests {
    use super::*;

    /// The numbers and the words of a `Debug` text, apart.
    fn split(text: &str) -> (String, Vec<f64>) {
        let mut words = String::new();
        let mut numbers = Vec::new();
        let mut rest = text;
        while let Some(i) = rest.find(|c: char| c.is_ascii_digit() || c == '-') {
            words.push_str(&rest[..i]);
            let tail = &rest[i..];
            let end = tail
                .char_indices()
                .skip(1)
                .find(|&(_, c)| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+')))
                .map_or(tail.len(), |(j, _)| j);
            match tail[..end].parse::<f64>() {
                Ok(v) => {
                    words.push('#');
                    numbers.push(v);
                }
                Err(_) => words.push_str(&tail[..end]),
            }
            rest = &tail[end..];
        }
        words.push_str(rest);
        (words, numbers)
    }

    /// Every field of `wide` reached `narrow`: the same structure, every number the f32
    /// rounding of the f64 one (a field the conversion forgot keeps the f32 default and fails).
    fn same_config(wide: &str, narrow: &str) {
        let (ww, wn) = split(wide);
        let (nw, nn) = split(narrow);
        assert_eq!(ww, nw);
        assert_eq!(wn.len(), nn.len());
        for (i, (a, b)) in wn.iter().zip(&nn).enumerate() {
            assert_eq!(*a as f32, *b as f32, "number {i}: {a} became {b}\n{wide}");
        }
    }

    #[test]
    fn every_field_of_every_configuration_crosses_into_f32() {
        // Values away from every default, so a field left at its default shows.
        let mut n = wide::NeuralSmcConfig::vehicle();
        for def in wide::neural::OPTIONS.iter() {
            for i in 0..def.len {
                let v = (def.get)(&n, i);
                let alt = v * 0.9 + 0.013 * (i as f64 + 1.0);
                if def.kind == wide::options::Kind::Real && def.range.contains(alt) {
                    (def.set)(&mut n, i, alt);
                }
            }
        }
        n.initial_weights = core::array::from_fn(|i| 0.1 + 0.07 * i as f64);
        n.actuator.time_constant_s = 0.031;
        n.actuator.delay_steps = 2;
        same_config(&format!("{n:?}"), &format!("{:?}", neural_config(&n)));
        for base in [
            wide::NeuralSmcConfig::default(),
            wide::NeuralSmcConfig::vehicle(),
        ] {
            same_config(&format!("{base:?}"), &format!("{:?}", neural_config(&base)));
        }
        let d = wide::se3::Se3Design::DEFAULT;
        same_config(&format!("{d:?}"), &format!("{:?}", se3_design(&d)));
        let mut t = wide::se3_tuned::Se3TunedDesign::DEFAULT;
        t.poles.pos_wn *= 1.1;
        t.yaw_wn *= 0.9;
        same_config(&format!("{t:?}"), &format!("{:?}", se3_tuned_design(&t)));
        let mut i = wide::indi::IndiDesign::DEFAULT;
        i.filter_hz *= 1.2;
        same_config(&format!("{i:?}"), &format!("{:?}", indi_design(&i)));
        let p = wide::params::QBALL_X4;
        same_config(&format!("{p:?}"), &format!("{:?}", p.narrow()));
    }
}
