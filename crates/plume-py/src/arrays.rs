//! numpy in and out.
//!
//! The state of record lives in plume-core's ECS, scattered over archetype columns, so
//! a numpy array cannot be a view of it. Reads therefore return a fresh float64 array
//! (copy-on-read: `w.q` costs one small allocation; keep the array if you read it
//! often), and writes accept any array-like that numpy can turn into float64 — a list,
//! a tuple, an array of another dtype — of exactly the right shape, else `ValueError`.

use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArray3, PyArrayLikeDyn, PyArrayMethods,
    PyUntypedArrayMethods,
};
use plume_core::StateError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

type ArrayLike<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// Read `value` as float64 of shape `shape`; `quantity` names it in errors. Non-finite
/// entries are refused (`q[1]: not finite (nan)`).
pub fn read(
    value: &Bound<'_, PyAny>,
    quantity: &'static str,
    shape: &[usize],
) -> PyResult<Vec<f64>> {
    let array: ArrayLike<'_> = value.extract()?;
    if array.shape() != shape {
        return Err(shape_error(quantity, &tuple(shape), array.shape()));
    }
    finite(quantity, flatten(&array))
}

/// Read a per-copy quantity of a batch: shape `(rows, cols)`, or `(cols,)` for the same
/// row in every copy. Returns the rows.
pub fn read_rows(
    value: &Bound<'_, PyAny>,
    quantity: &'static str,
    rows: usize,
    cols: usize,
) -> PyResult<Vec<Vec<f64>>> {
    let array: ArrayLike<'_> = value.extract()?;
    let data = if array.shape() == [rows, cols] {
        finite(quantity, flatten(&array))?
    } else if array.shape() == [cols] {
        finite(quantity, flatten(&array))?.repeat(rows)
    } else {
        let expected = format!("{} or {}", tuple(&[rows, cols]), tuple(&[cols]));
        return Err(shape_error(quantity, &expected, array.shape()));
    };
    Ok(data.chunks(cols.max(1)).map(<[f64]>::to_vec).collect())
}

/// [`read_rows`] without the copies: call `f` with the `(rows, cols)` values in C
/// order, in place when `value` is a C-contiguous float64 array (a `(cols,)` array is
/// repeated for every row). Finiteness is `f`'s to check.
pub fn with_rows<T>(
    value: &Bound<'_, PyAny>,
    quantity: &'static str,
    rows: usize,
    cols: usize,
    f: impl FnOnce(&[f64]) -> PyResult<T>,
) -> PyResult<T> {
    let array: ArrayLike<'_> = value.extract()?;
    if array.shape() == [rows, cols] {
        match array.as_slice() {
            Ok(data) if array.is_c_contiguous() => f(data),
            _ => f(&flatten(&array)),
        }
    } else if array.shape() == [cols] {
        f(&flatten(&array).repeat(rows))
    } else {
        let expected = format!("{} or {}", tuple(&[rows, cols]), tuple(&[cols]));
        Err(shape_error(quantity, &expected, array.shape()))
    }
}

fn shape_error(quantity: &str, expected: &str, got: &[usize]) -> PyErr {
    PyValueError::new_err(format!(
        "{quantity}: expected an array of shape {expected}, got shape {}",
        tuple(got)
    ))
}

/// The elements in C order, whatever the array's strides.
fn flatten(array: &ArrayLike<'_>) -> Vec<f64> {
    // `as_slice` also accepts Fortran order, whose memory order is not C order.
    match array.as_slice() {
        Ok(contiguous) if array.is_c_contiguous() => contiguous.to_vec(),
        _ => array.as_array().iter().copied().collect(),
    }
}

/// Refuse NaN and ±inf, naming the first (flat index).
fn finite(quantity: &'static str, data: Vec<f64>) -> PyResult<Vec<f64>> {
    match data.iter().position(|x| !x.is_finite()) {
        None => Ok(data),
        Some(index) => {
            let e = StateError::NonFinite {
                quantity,
                index,
                value: data[index],
            };
            Err(PyValueError::new_err(e.to_string()))
        }
    }
}

/// Python's spelling of a shape: `(2,)`, `(4096, 2)`.
pub fn tuple(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(usize::to_string).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// A new 1-D float64 array.
pub fn vector(py: Python<'_>, data: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    PyArray1::from_vec(py, data)
}

/// A new `(rows, cols)` float64 array from row-major `data`.
pub fn matrix(
    py: Python<'_>,
    rows: usize,
    cols: usize,
    data: Vec<f64>,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    PyArray1::from_vec(py, data).reshape([rows, cols])
}

/// A new `(n, rows, cols)` float64 array from row-major `data`.
pub fn stack(
    py: Python<'_>,
    n: usize,
    rows: usize,
    cols: usize,
    data: Vec<f64>,
) -> PyResult<Bound<'_, PyArray3<f64>>> {
    PyArray1::from_vec(py, data).reshape([n, rows, cols])
}
