//! Python values to the library's types and back: the scenario argument, `set=` settings,
//! states, reference windows, thrusts and a period's measurements as NumPy arrays.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use neuroquad_core::measurements::{
    ImuBias, ImuMeasurement, Measurements, PositionFix, MAX_IMU_SAMPLES,
};
use neuroquad_core::reference::RefWindow;
use neuroquad_core::state::{State, Thrusts};
use neuroquad_sim::source::ScenarioSource;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::Path;

/// `e` (raised while converting the argument `what`) with `what: ` before its message, the
/// exception type kept: the user reads which argument was wrong.
pub fn named(py: Python<'_>, what: &str, e: PyErr) -> PyErr {
    let msg = e.value(py).to_string();
    if msg.starts_with(what) {
        return e;
    }
    // A type whose constructor takes more than a message (UnicodeEncodeError) is raised as
    // the ValueError it derives from.
    let renamed = if e.is_instance_of::<pyo3::exceptions::PyUnicodeError>(py) {
        PyValueError::new_err(format!("{what}: {msg}"))
    } else {
        PyErr::from_type(e.get_type(py), format!("{what}: {msg}"))
    };
    renamed.set_cause(py, Some(e));
    renamed
}

/// A Python integer argument `what` (an `int` or anything with `__index__`, not a bool): a
/// `TypeError` naming `what` for anything else, a `ValueError` for one too large for 128 bits.
fn integer(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<i128> {
    let type_error = || {
        let ty = obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "?".into());
        PyTypeError::new_err(format!("{what}: expected an int, got {ty}"))
    };
    if obj.is_instance_of::<PyBool>() {
        return Err(type_error());
    }
    obj.extract::<i128>().map_err(|e| {
        if e.is_instance_of::<PyOverflowError>(obj.py()) {
            PyValueError::new_err(format!("{what}: {obj} is out of range"))
        } else {
            type_error()
        }
    })
}

/// A seed argument `what`: None, or an int in `[0, 2^64 - 1]` (anything else is a
/// `ValueError` or `TypeError` naming `what`).
pub fn seed_of(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Option<u64>> {
    if obj.is_none() {
        return Ok(None);
    }
    let v = integer(obj, what).map_err(|e| {
        if e.is_instance_of::<PyValueError>(obj.py()) {
            PyValueError::new_err(format!("{what}: must lie in [0, 2^64 - 1] (got {obj})"))
        } else {
            e
        }
    })?;
    u64::try_from(v)
        .map(Some)
        .map_err(|_| PyValueError::new_err(format!("{what}: must lie in [0, 2^64 - 1] (got {v})")))
}

/// A size argument `what`: an int from 0 (the library checks its documented range and names
/// `what` too).
pub fn size_of(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    let v = integer(obj, what)?;
    usize::try_from(v).map_err(|_| {
        PyValueError::new_err(if v < 0 {
            format!("{what}: must not be negative (got {v})")
        } else {
            format!("{what}: {v} is out of range")
        })
    })
}

/// `seed=` (for `#[pyo3(from_py_with)]`).
pub fn seed(obj: &Bound<'_, PyAny>) -> PyResult<Option<u64>> {
    seed_of(obj, "seed")
}

/// `num_envs=`.
pub fn num_envs(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    size_of(obj, "num_envs")
}

/// `lookahead=`.
pub fn lookahead(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    size_of(obj, "lookahead")
}

/// `lookahead_stride=`.
pub fn lookahead_stride(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    size_of(obj, "lookahead_stride")
}

/// `runs=`.
pub fn runs(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    size_of(obj, "runs")
}

/// `max_steps=` (None: the scenario's duration).
pub fn max_steps(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        return Ok(None);
    }
    size_of(obj, "max_steps").map(Some)
}

/// `threads=` (None: rayon's global pool).
pub fn threads(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        return Ok(None);
    }
    size_of(obj, "threads").map(Some)
}

/// Refuse complex numbers for the array argument `what` (NumPy would drop the imaginary part
/// with only a warning).
pub fn real(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
    let kind: String = obj
        .py()
        .import("numpy")?
        .call_method1("asarray", (obj,))
        .and_then(|a| a.getattr("dtype")?.getattr("kind")?.extract())
        .map_err(|e| named(obj.py(), what, e))?;
    if kind == "c" {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected real numbers, got complex ones"
        )));
    }
    Ok(())
}

/// An array of actions `what` as float32 with its shape: a float32 array as it is, anything
/// else through float64 with finite numbers beyond float32's range saturated (they are
/// clipped to [-1, 1] anyway; NaN and infinity stay, for the library to refuse by position).
pub fn actions(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<f32>, Vec<usize>)> {
    real(obj, what)?;
    if let Ok(a) = obj.extract::<numpy::PyReadonlyArrayDyn<'_, f32>>() {
        let a = a.as_array();
        return Ok((a.iter().copied().collect(), a.shape().to_vec()));
    }
    let a: numpy::PyArrayLikeDyn<'_, f64, numpy::AllowTypeChange> =
        obj.extract().map_err(|e| named(obj.py(), what, e))?;
    let a = a.as_array();
    let max = f64::from(f32::MAX);
    let values = a
        .iter()
        .map(|&v| {
            if v.is_finite() {
                v.clamp(-max, max) as f32
            } else {
                v as f32
            }
        })
        .collect();
    Ok((values, a.shape().to_vec()))
}

/// The columns of a reference window array (one row per sample `k`, `k+1`, `k+2`).
pub const REFERENCE_FIELDS: [&str; 11] = [
    "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "yaw", "yaw_rate",
];

/// The scenario argument: an `os.PathLike` is a file; a string is a file if that path exists,
/// TOML text if it holds a newline or `=`, and otherwise a built-in name (an unknown name is
/// reported with the built-ins by the library).
pub fn source(obj: &Bound<'_, PyAny>) -> PyResult<ScenarioSource> {
    if obj.is_instance_of::<PyString>() {
        let s: String = obj.extract().map_err(|e| named(obj.py(), "scenario", e))?;
        let s = s.as_str();
        if Path::new(s).exists() {
            return Ok(ScenarioSource::File(s.into()));
        }
        if s.contains('\n') || s.contains('=') {
            return Ok(ScenarioSource::Text(s.to_string()));
        }
        return Ok(ScenarioSource::Builtin(s.to_string()));
    }
    let os = obj.py().import("os")?;
    if obj.is_instance(&os.getattr("PathLike")?)? {
        let p: String = os
            .call_method1("fspath", (obj,))
            .and_then(|p| p.extract())
            .map_err(|e| named(obj.py(), "scenario", e))?;
        return Ok(ScenarioSource::File(p.into()));
    }
    Err(PyTypeError::new_err(
        "scenario: expected a built-in name, a path or TOML text",
    ))
}

/// A Python value as a TOML value (for a `set=` setting).
fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(
            v.extract()
                .map_err(|e| named(v.py(), &format!("set[{key:?}]"), e))?,
        ));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .map(|x| toml_value(key, &x?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    // NumPy scalars and anything else float-like.
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "set[{key:?}]: expected a number, a bool, a string or a list of them"
    )))
}

/// `set=`: a mapping `{dotted key: value}` or a sequence of `"KEY=VALUE"` strings (the CLI's
/// `--set`), as the library's `KEY=VALUE` settings, in order.
pub fn settings(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    if set.is_none() {
        return Ok(Vec::new());
    }
    if let Ok(d) = set.cast::<PyDict>() {
        return d
            .iter()
            .map(|(k, v)| {
                let key: String = k
                    .extract()
                    .map_err(|_| PyTypeError::new_err("set: keys must be strings"))?;
                Ok(format!("{key}={}", toml_value(&key, &v)?))
            })
            .collect();
    }
    if set.is_instance_of::<PyString>() {
        return Ok(vec![set
            .extract()
            .map_err(|e| named(set.py(), "set", e))?]);
    }
    set.try_iter()
        .map_err(|_| PyTypeError::new_err("set: expected a dict or a list of \"KEY=VALUE\""))?
        .map(|s| {
            s?.extract::<String>()
                .map_err(|_| PyTypeError::new_err("set: expected \"KEY=VALUE\" strings"))
        })
        .collect()
}

/// A list of strings, or `None` as empty.
pub fn strings(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Vec<String>> {
    let Some(obj) = obj else {
        return Ok(Vec::new());
    };
    if obj.is_none() {
        return Ok(Vec::new());
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(vec![obj.extract().map_err(|e| named(obj.py(), what, e))?]);
    }
    obj.try_iter()
        .map_err(|e| named(obj.py(), what, e))?
        .map(|s| {
            s?.extract::<String>()
                .map_err(|_| PyTypeError::new_err(format!("{what}: expected strings")))
        })
        .collect()
}

/// The state as a `(12,)` array in the paper's order ([`neuroquad_core::state::STATE_NAMES`]).
pub fn state_array<'py>(py: Python<'py>, x: &State) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &x.to_array())
}

/// The reference window as a `(3, 11)` array, columns [`REFERENCE_FIELDS`].
pub fn reference_array<'py>(py: Python<'py>, r: &RefWindow) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = r
        .points
        .iter()
        .map(|p| {
            let mut v = Vec::with_capacity(REFERENCE_FIELDS.len());
            v.extend(p.pos.iter());
            v.extend(p.vel.iter());
            v.extend(p.acc.iter());
            v.push(p.yaw);
            v.push(p.yaw_rate);
            v
        })
        .collect();
    PyArray2::from_vec2(py, &rows).expect("three rows of equal length")
}

/// Four thrusts from a NumPy array, list or tuple; `what` names the source in errors.
pub fn thrusts(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Thrusts> {
    real(obj, what)?;
    let values: Vec<f64> = if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        match a.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => a.as_array().iter().copied().collect(),
        }
    } else {
        obj.extract().map_err(|_| {
            PyTypeError::new_err(format!("{what}: expected four thrusts in N (a sequence)"))
        })?
    };
    let t: [f64; 4] = values.as_slice().try_into().map_err(|_| {
        PyValueError::new_err(format!(
            "{what}: expected four thrusts in N, got {}",
            values.len()
        ))
    })?;
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: thrust T{} is not finite ({})",
            i + 1,
            t[i]
        )));
    }
    Ok(Thrusts(t))
}

/// The library's JSON text of `value`, parsed by Python's `json` (so a dict with exactly the
/// keys and numbers of the file the library writes).
pub fn json_value<'py, T: serde::Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = neuroquad_sim::eval::files::json_text(value);
    py.import("json")?.call_method1("loads", (text,))
}

/// The columns of a row of `Observation.imu["samples"]`: the instant, the gyro, the specific force.
pub const IMU_SAMPLE_FIELDS: [&str; 7] = ["t", "gx", "gy", "gz", "ax", "ay", "az"];

/// The period's measurements as a dict of NumPy arrays: `samples` (n, 7) in
/// `IMU_SAMPLE_FIELDS` order; `fix` None or a dict (`position` (3,), `attitude` (4,) as
/// `w, x, y, z` or None, `age_s`, `new`); `bias` None or a dict (`gyro` (3,), `accel` (3,)).
pub fn measurements_dict<'py>(py: Python<'py>, m: &Measurements) -> PyResult<Bound<'py, PyDict>> {
    let rows: Vec<Vec<f64>> = m
        .imu()
        .iter()
        .map(|s| {
            let mut r = Vec::with_capacity(IMU_SAMPLE_FIELDS.len());
            r.push(s.t);
            r.extend(s.gyro.iter());
            r.extend(s.specific_force.iter());
            r
        })
        .collect();
    let samples = if rows.is_empty() {
        numpy::PyArray2::<f64>::zeros(py, [0, IMU_SAMPLE_FIELDS.len()], false)
    } else {
        PyArray2::from_vec2(py, &rows).expect("rows of seven")
    };
    let d = PyDict::new(py);
    d.set_item("samples", samples)?;
    match &m.fix {
        None => d.set_item("fix", py.None())?,
        Some(f) => {
            let fd = PyDict::new(py);
            fd.set_item("position", PyArray1::from_slice(py, f.position.as_slice()))?;
            match &f.attitude {
                None => fd.set_item("attitude", py.None())?,
                Some(q) => {
                    let q = q.quaternion();
                    fd.set_item("attitude", PyArray1::from_slice(py, &[q.w, q.i, q.j, q.k]))?
                }
            }
            fd.set_item("age_s", f.age_s)?;
            fd.set_item("new", f.new)?;
            d.set_item("fix", fd)?;
        }
    }
    match &m.bias {
        None => d.set_item("bias", py.None())?,
        Some(b) => {
            let bd = PyDict::new(py);
            bd.set_item("gyro", PyArray1::from_slice(py, b.gyro.as_slice()))?;
            bd.set_item("accel", PyArray1::from_slice(py, b.accel.as_slice()))?;
            d.set_item("bias", bd)?;
        }
    }
    Ok(d)
}

/// A dict `obj` (named `what` in errors) with only the keys `allowed`, all required.
fn keyed<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    allowed: &[&str],
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let d = obj.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected a dict with keys {allowed:?} (as `Observation.imu` gives)"
        ))
    })?;
    for k in d.keys() {
        let name: String = k.str()?.to_string();
        if !allowed.contains(&name.as_str()) {
            return Err(PyValueError::new_err(format!(
                "{what}: unknown key {name:?} (expected {allowed:?})"
            )));
        }
    }
    allowed
        .iter()
        .map(|k| {
            d.get_item(k)?
                .ok_or_else(|| PyValueError::new_err(format!("{what}: missing key {k:?}")))
        })
        .collect()
}

/// `n` finite floats from `obj` as a flat vector with its shape checked (`what` in errors).
fn finite_array(
    obj: &Bound<'_, PyAny>,
    what: &str,
    shape_ok: impl Fn(&[usize]) -> bool,
    expected: &str,
) -> PyResult<(Vec<f64>, Vec<usize>)> {
    real(obj, what)?;
    let a: numpy::PyArrayLikeDyn<'_, f64, numpy::AllowTypeChange> =
        obj.extract().map_err(|e| named(obj.py(), what, e))?;
    let a = a.as_array();
    let shape = a.shape().to_vec();
    if !shape_ok(&shape) {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape {expected}, got {shape:?}"
        )));
    }
    let v: Vec<f64> = a.iter().copied().collect();
    if let Some(j) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: element {j} is not finite ({})",
            v[j]
        )));
    }
    Ok((v, shape))
}

/// A 3-vector from `obj` (`what` in errors).
fn vector3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vector3<f64>> {
    let (v, _) = finite_array(obj, what, |s| s == [3], "(3,)")?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// The period's measurements from the dict `Observation.imu` gives (None: none), `what`
/// naming the argument in errors: at most `MAX_IMU_SAMPLES` samples, every number finite,
/// an attitude quaternion of unit norm.
pub fn measurements(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Measurements> {
    let mut m = Measurements::EMPTY;
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(m);
    };
    let [samples, fix, bias]: [Bound<'_, PyAny>; 3] =
        keyed(obj, what, &["samples", "fix", "bias"])?
            .try_into()
            .expect("three keys");
    let w = IMU_SAMPLE_FIELDS.len();
    let at = format!("{what}['samples']");
    let (v, shape) = finite_array(&samples, &at, |s| s.len() == 2 && s[1] == w, "(n, 7)")?;
    if shape[0] > MAX_IMU_SAMPLES {
        return Err(PyValueError::new_err(format!(
            "{at}: at most {MAX_IMU_SAMPLES} samples a period, got {}",
            shape[0]
        )));
    }
    for r in v.chunks_exact(w) {
        m.push_imu(ImuMeasurement {
            t: r[0],
            gyro: Vector3::new(r[1], r[2], r[3]),
            specific_force: Vector3::new(r[4], r[5], r[6]),
        });
    }
    if !fix.is_none() {
        let at = format!("{what}['fix']");
        let [position, attitude, age_s, new]: [Bound<'_, PyAny>; 4] =
            keyed(&fix, &at, &["position", "attitude", "age_s", "new"])?
                .try_into()
                .expect("four keys");
        let position = vector3(&position, &format!("{at}['position']"))?;
        let attitude = if attitude.is_none() {
            None
        } else {
            let aq = format!("{at}['attitude']");
            let (q, _) = finite_array(&attitude, &aq, |s| s == [4], "(4,) as w, x, y, z")?;
            let q = Quaternion::new(q[0], q[1], q[2], q[3]);
            if (q.norm() - 1.0).abs() > 1e-9 {
                return Err(PyValueError::new_err(format!(
                    "{aq}: expected a unit quaternion, norm {}",
                    q.norm()
                )));
            }
            // Already of unit norm: taken as is, so a fix read from `Observation.imu` comes
            // back bit for bit.
            Some(UnitQuaternion::new_unchecked(q))
        };
        let aa = format!("{at}['age_s']");
        real(&age_s, &aa)?;
        let age_s: f64 = age_s
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("{aa}: expected a number of seconds")))?;
        if !age_s.is_finite() || age_s < 0.0 {
            return Err(PyValueError::new_err(format!(
                "{aa}: must be finite and not negative (got {age_s})"
            )));
        }
        let new = new
            .cast::<PyBool>()
            .map_err(|_| PyTypeError::new_err(format!("{at}['new']: expected a bool")))?
            .is_true();
        m.fix = Some(PositionFix {
            position,
            attitude,
            age_s,
            new,
        });
    }
    if !bias.is_none() {
        let at = format!("{what}['bias']");
        let [gyro, accel]: [Bound<'_, PyAny>; 2] = keyed(&bias, &at, &["gyro", "accel"])?
            .try_into()
            .expect("two keys");
        m.bias = Some(ImuBias {
            gyro: vector3(&gyro, &format!("{at}['gyro']"))?,
            accel: vector3(&accel, &format!("{at}['accel']"))?,
        });
    }
    Ok(m)
}
