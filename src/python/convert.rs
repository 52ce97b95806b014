//! Conversion and checks at the boundary: Rust errors to Python exceptions, physics keyword arguments,
//! Python values to configuration values, array shapes and finiteness, state rows, result arrays.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyBytes, PyDict, PyFloat, PyInt, PySequence, PyString};

use crate::env::config::physics_from_keywords;
use crate::env::Value;
use crate::model::{normalize_quaternion, State, QUAT, STATE_LEN};
use crate::params::{self, Error, Params};

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Invalid { .. } => PyValueError::new_err(e.to_string()),
            Error::Type { .. } | Error::Unknown { .. } => PyTypeError::new_err(e.to_string()),
            Error::Memory { .. } => PyMemoryError::new_err(e.to_string()),
        }
    }
}

/// Builds parameters from keyword overrides of `base`: the physics keywords of the env's declaration
/// (`env::config::KEYWORDS`), through the same conversions and errors (an unknown name is a `TypeError`).
pub fn params_from(kwargs: Option<&Bound<'_, PyDict>>, base: Params) -> PyResult<Params> {
    let items = keyword_values(kwargs)?;
    Ok(physics_from_keywords(base, items.iter().map(|(k, v)| (k.as_str(), v)))?)
}

pub fn params_dict<'py>(py: Python<'py>, p: &Params) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let mut q = *p;
    for name in params::SCALAR_FIELDS {
        d.set_item(name, *q.scalar_mut(name).expect("listed field"))?;
    }
    d.set_item("body_inertia", p.body_inertia.to_vec())?;
    Ok(d)
}

pub fn check_shape(name: &str, shape: &[usize], expected: &[usize]) -> PyResult<()> {
    if shape != expected {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {expected:?}, got {shape:?}"
        )));
    }
    Ok(())
}

pub fn check_finite(name: &str, values: &[f64]) -> PyResult<()> {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name} must be finite, got {} at flat index {i}",
            values[i]
        )));
    }
    Ok(())
}

/// A state row (length 25) checked to be finite with a non-zero quaternion, which is normalised.
pub fn checked_state(name: &str, row: &[f64]) -> PyResult<State> {
    check_finite(name, row)?;
    let qn: f64 = row[QUAT..QUAT + 4].iter().map(|v| v * v).sum();
    if qn < 1e-24 {
        return Err(PyValueError::new_err(format!(
            "{name}: the quaternion must be non-zero"
        )));
    }
    let mut y: State = [0.0; STATE_LEN];
    y.copy_from_slice(row);
    normalize_quaternion(&mut y);
    Ok(y)
}

pub fn rows<'py, const K: usize>(
    py: Python<'py>,
    data: impl Iterator<Item = [f64; K]>,
    n: usize,
) -> Bound<'py, PyArray2<f64>> {
    let mut flat = Vec::with_capacity(n * K);
    for r in data {
        flat.extend_from_slice(&r);
    }
    PyArray1::from_vec(py, flat).reshape([n, K]).expect("shape matches")
}

/// A Python keyword value as a configuration [`Value`]: None, bool, int (of any size), float (numpy
/// scalars too), str, or an ordered sequence of those (list, tuple, numpy array); anything else (a
/// dict, a set, bytes, an iterator) is a `TypeError` naming the argument.
pub fn to_value(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::None);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.is_truthy()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(match v.extract::<i64>() {
            Ok(i) => Value::Int(i),
            Err(_) => Value::BigInt(v.str()?.to_string()),
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::Text(v.extract()?));
    }
    let array = v.hasattr("dtype")? && v.hasattr("item")?;
    if array && v.getattr("ndim")?.extract::<usize>()? == 0 {
        return to_value(name, &v.call_method0("item")?);
    }
    // An ordered sequence: a list, a tuple, a numpy array or any `collections.abc.Sequence` but bytes
    // (a dict would give its keys, a set an arbitrary order).
    let ordered = array
        || (v.cast::<PySequence>().is_ok() && !v.is_instance_of::<PyBytes>() && !v.is_instance_of::<PyByteArray>());
    if ordered {
        let mut out = Vec::new();
        for item in v.try_iter()? {
            out.push(to_value(name, &item?)?);
        }
        return Ok(Value::List(out));
    }
    Err(PyTypeError::new_err(format!(
        "{name} must be a number, bool, string or a list or tuple of those, got {}",
        v.repr().map(|r| r.to_string()).unwrap_or_default()
    )))
}

/// The keyword arguments as (name, value) pairs, in order.
pub fn keyword_values(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, Value)>> {
    let mut out = Vec::new();
    if let Some(kw) = kwargs {
        for (key, value) in kw.iter() {
            let name: String = key.extract()?;
            out.push((name.clone(), to_value(&name, &value)?));
        }
    }
    Ok(out)
}

/// A configuration [`Value`] as a Python object (lists become tuples).
pub fn value_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::None => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::BigInt(digits) => py.import("builtins")?.getattr("int")?.call1((digits.as_str(),))?,
        Value::Float(x) => PyFloat::new(py, *x).into_any(),
        Value::Text(t) => PyString::new(py, t).into_any(),
        Value::List(items) => {
            let objs = items.iter().map(|x| value_to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            pyo3::types::PyTuple::new(py, objs)?.into_any()
        }
    })
}
