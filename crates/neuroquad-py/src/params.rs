//! `neuroquad.Params`: the vehicle parameters a controller designs with (Table II), by hand
//! with the keys of a scenario's `[airframe]` table or from a scenario, validated by the core's
//! declared ranges (`neuroquad_core::params::RANGES`). This module only converts.

use crate::convert;
use crate::errors;
use neuroquad_core::params::{Layout, ParamError, Params, RANGES};
use neuroquad_sim::source::load;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The vehicle parameters a controller designs with.
///
/// `Params(**keys)`: keyword arguments with the keys of a scenario's `[airframe]` table
/// (`inertia_kg_m2` (three), `mass_kg`, `thrust_max_n`, `k_s_m`, `arm_m`, `rotor_height_m`,
/// `gravity_m_s2`, `ts_s`, `layout` `"+"` or `"x"`), each defaulting to Table II's Qball-X4; validated as the scenario
/// file is (a `ValueError` naming the key). `Params.from_scenario(scenario, set=None)`: what
/// the scenario's controllers believe (`[controller.model]` over `[airframe]`).
#[pyclass(frozen, module = "neuroquad", name = "Params")]
#[derive(Clone)]
pub struct PyParams {
    pub(crate) p: Params,
}

/// A `ParamError` as a `ValueError` naming the Python key.
fn param_error(e: ParamError) -> PyErr {
    let msg = e.to_string();
    let msg = match msg.strip_prefix("inertia[") {
        Some(rest) => format!("inertia_kg_m2[{rest}"),
        None => msg,
    };
    PyValueError::new_err(format!("Params: {msg}"))
}

/// A float keyword argument `key` (not a bool, not complex).
fn float_arg(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<f64> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{key}: expected a number, got bool"
        )));
    }
    obj.extract::<f64>()
        .map_err(|_| PyTypeError::new_err(format!("{key}: expected a number")))
}

#[pymethods]
impl PyParams {
    #[new]
    #[pyo3(signature = (**keys))]
    fn new(keys: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut p = Params::default();
        if let Some(keys) = keys {
            for (k, v) in keys.iter() {
                let key: String = k.extract()?;
                match key.as_str() {
                    "inertia_kg_m2" => {
                        let values: Vec<f64> = v.extract().map_err(|_| {
                            PyTypeError::new_err("inertia_kg_m2: expected three numbers")
                        })?;
                        p.inertia = values.as_slice().try_into().map_err(|_| {
                            PyValueError::new_err(format!(
                                "inertia_kg_m2: expected three numbers, got {}",
                                values.len()
                            ))
                        })?;
                    }
                    "mass_kg" => p.mass = float_arg(&v, &key)?,
                    "thrust_max_n" => p.thrust_max = float_arg(&v, &key)?,
                    "k_s_m" => p.k_s = float_arg(&v, &key)?,
                    "arm_m" => p.arm = float_arg(&v, &key)?,
                    "rotor_height_m" => p.rotor_height = float_arg(&v, &key)?,
                    "gravity_m_s2" => p.gravity = float_arg(&v, &key)?,
                    "ts_s" => p.ts = float_arg(&v, &key)?,
                    "layout" => {
                        let name: String = v
                            .extract()
                            .map_err(|_| PyTypeError::new_err("layout: expected \"+\" or \"x\""))?;
                        p.layout = Layout::from_name(&name).ok_or_else(|| {
                            PyValueError::new_err(format!(
                                "Params: layout: must be \"+\" or \"x\", not {name:?}"
                            ))
                        })?;
                    }
                    other => {
                        return Err(PyTypeError::new_err(format!(
                            "Params: unknown key `{other}` (known: {}, layout)",
                            RANGES.map(|r| r.key).join(", ")
                        )))
                    }
                }
            }
        }
        p.validate().map_err(param_error)?;
        Ok(PyParams { p })
    }

    /// What the controllers of `scenario` believe (`[controller.model]` over `[airframe]`).
    #[staticmethod]
    #[pyo3(signature = (scenario, set = None))]
    fn from_scenario(
        scenario: &Bound<'_, PyAny>,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let src = convert::source(scenario)?;
        let sc = load(&src, &convert::settings(set)?).map_err(errors::load)?;
        Ok(PyParams {
            p: sc.controller_model().params,
        })
    }

    /// `[I1, I2, I3]`, kg m^2.
    #[getter]
    fn inertia_kg_m2(&self) -> (f64, f64, f64) {
        let i = self.p.inertia;
        (i[0], i[1], i[2])
    }

    /// Mass, kg.
    #[getter]
    fn mass_kg(&self) -> f64 {
        self.p.mass
    }

    /// Per-rotor thrust limit, N.
    #[getter]
    fn thrust_max_n(&self) -> f64 {
        self.p.thrust_max
    }

    /// Yaw moment per newton of thrust, m.
    #[getter]
    fn k_s_m(&self) -> f64 {
        self.p.k_s
    }

    /// Arm length, m.
    #[getter]
    fn arm_m(&self) -> f64 {
        self.p.arm
    }

    /// Rotor plane height above the centre of mass, m.
    #[getter]
    fn rotor_height_m(&self) -> f64 {
        self.p.rotor_height
    }

    /// Gravity, m/s^2.
    #[getter]
    fn gravity_m_s2(&self) -> f64 {
        self.p.gravity
    }

    /// Control period, s.
    #[getter]
    fn ts_s(&self) -> f64 {
        self.p.ts
    }

    /// Rotor layout, `"+"` (rotor 1 on +b1, 2 on -b1, 3 on +b2, 4 on -b2) or `"x"` (rotor 1
    /// front-left, 2 back-right, 3 back-left, 4 front-right); seen from above, rotors 1-2 turn
    /// clockwise and 3-4 counter-clockwise in both.
    #[getter]
    fn layout(&self) -> &'static str {
        self.p.layout.name()
    }

    /// Hover thrust per rotor, m g / 4, N.
    #[getter]
    fn hover_thrust(&self) -> f64 {
        self.p.hover_thrust_per_rotor()
    }

    /// The keys and values, as `Params(**d)` takes them.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("inertia_kg_m2", self.p.inertia.to_vec())?;
        d.set_item("mass_kg", self.p.mass)?;
        d.set_item("thrust_max_n", self.p.thrust_max)?;
        d.set_item("k_s_m", self.p.k_s)?;
        d.set_item("arm_m", self.p.arm)?;
        d.set_item("rotor_height_m", self.p.rotor_height)?;
        d.set_item("gravity_m_s2", self.p.gravity)?;
        d.set_item("ts_s", self.p.ts)?;
        d.set_item("layout", self.p.layout.name())?;
        Ok(d)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyParams>()
            .map(|o| o.get().p == self.p)
            .unwrap_or(false)
    }

    fn __repr__(&self) -> String {
        let p = &self.p;
        format!(
            "Params(inertia_kg_m2={:?}, mass_kg={}, thrust_max_n={}, k_s_m={}, arm_m={}, rotor_height_m={}, gravity_m_s2={}, ts_s={}, layout={:?})",
            p.inertia, p.mass, p.thrust_max, p.k_s, p.arm, p.rotor_height, p.gravity, p.ts, p.layout.name()
        )
    }
}
