//! A Python controller as a `neuroquad_core::Controller`: the adapter only converts.
//!
//! A Python controller is a callable `f(obs) -> thrusts`, or an object with `step(obs) ->
//! thrusts` and optionally `reset()` (called before each run). `obs` is an [`Observation`]:
//! the measured state, the reference window, the thrusts applied last period and the period's
//! measurements (`imu`: the IMU samples, the position fix, the EKF's bias), plus `k` (the
//! number of times the controller has been stepped since its reset, which in a run is the step
//! index) and `t = k Ts`. It returns four rotor thrusts in N; the plant's actuators limit them
//! to `[0, Tmax]` (a cut counts as saturation). Its name (for summaries and comparisons) is its
//! `name` attribute if it has one, else the function's or the class's name.
//!
//! When the Python code raises (or returns something that is not four finite thrusts), the
//! adapter keeps the exception and refuses the step with `ControlError::External`; the run then
//! stops as any refused run does, with its partial record, and the binding re-raises the
//! exception with that record attached.

use crate::convert;
use crate::sim::Observation;
use neuroquad_core::controller::{Command, ControlError, Controller};
use neuroquad_core::measurements::Measurements;
use neuroquad_core::mixer::mix;
use neuroquad_core::params::Params;
use neuroquad_core::reference::RefWindow;
use neuroquad_core::state::{State, Thrusts};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::sync::Mutex;

/// `name` as a `&'static str`, leaked once per distinct name (controller names are few).
fn intern(name: &str) -> &'static str {
    static NAMES: Mutex<Vec<&'static str>> = Mutex::new(Vec::new());
    let mut names = NAMES.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(n) = names.iter().find(|n| **n == name) {
        return n;
    }
    let leaked: &'static str = Box::leak(name.to_string().into_boxed_str());
    names.push(leaked);
    leaked
}

/// True when `obj` can fly as a controller (a callable or an object with `step`).
pub fn is_controller(obj: &Bound<'_, PyAny>) -> bool {
    !obj.is_instance_of::<PyString>() && (obj.hasattr("step").unwrap_or(false) || obj.is_callable())
}

/// The name a Python controller flies under.
pub fn name_of(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    for attr in ["name", "__name__"] {
        if let Ok(v) = obj.getattr(attr) {
            if let Ok(s) = v.extract::<String>() {
                return Ok(s);
            }
        }
    }
    Ok(obj.get_type().name()?.to_string())
}

/// A Python controller adapted to the `Controller` trait.
pub struct PyController {
    obj: Py<PyAny>,
    step: Py<PyAny>,
    name: &'static str,
    params: Params,
    k: usize,
    error: Option<PyErr>,
}

impl PyController {
    /// Adapt `obj` for a vehicle with nominal parameters `params`.
    pub fn new(obj: &Bound<'_, PyAny>, params: Params) -> PyResult<Self> {
        let step = if obj.hasattr("step")? {
            obj.getattr("step")?
        } else if obj.is_callable() {
            obj.clone()
        } else {
            return Err(PyTypeError::new_err(
                "controller: expected a built-in name, a callable f(obs) -> thrusts, or an object with step(obs)",
            ));
        };
        Ok(PyController {
            obj: obj.clone().unbind(),
            step: step.unbind(),
            name: intern(&name_of(obj)?),
            params,
            k: 0,
            error: None,
        })
    }

    /// Call the object's `reset()` if it has one, and start counting steps from 0.
    pub fn reset(&mut self, py: Python<'_>) -> PyResult<()> {
        self.k = 0;
        self.error = None;
        let obj = self.obj.bind(py);
        if obj.hasattr("step")? && obj.hasattr("reset")? {
            obj.call_method0("reset")?;
        }
        Ok(())
    }

    /// The exception that stopped the last run, if one did.
    pub fn take_error(&mut self) -> Option<PyErr> {
        self.error.take()
    }

    fn call(
        &self,
        py: Python<'_>,
        m: &Measurements,
        x: &State,
        r: &RefWindow,
        applied: &Thrusts,
    ) -> PyResult<Thrusts> {
        // A callable that runs no bytecode (a C function) would never see Ctrl-C otherwise.
        if self.k % neuroquad_sim::runner::cancel::POLL_STEPS == 0 {
            py.check_signals()?;
        }
        let obs = Observation::from_parts(self.k, self.k as f64 * self.params.ts, x, r, applied, m);
        let out = self.step.bind(py).call1((obs,))?;
        convert::thrusts(&out, &format!("controller {:?} returned", self.name))
    }
}

impl Controller for PyController {
    fn name(&self) -> &'static str {
        self.name
    }

    fn step(
        &mut self,
        x: &State,
        reference: &RefWindow,
        applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        self.step_measured(&Measurements::EMPTY, x, reference, applied)
    }

    /// The period's measurements reach the Python code as `obs.imu`.
    fn step_measured(
        &mut self,
        m: &Measurements,
        x: &State,
        reference: &RefWindow,
        applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        let result = Python::attach(|py| {
            self.call(py, m, x, reference, applied).map_err(|e| {
                let kind = e
                    .get_type(py)
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_else(|_| "an exception".into());
                (e, kind)
            })
        });
        self.k += 1;
        match result {
            Ok(thrusts) => Ok(Command {
                thrusts,
                requested: mix(&self.params, &thrusts),
                saturated: false,
            }),
            Err((e, kind)) => {
                self.error = Some(e);
                Err(ControlError::External(intern(&format!(
                    "the Python controller raised {kind}"
                ))))
            }
        }
    }
}
