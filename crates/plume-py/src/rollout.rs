//! `Batch.rollout` and `World.rollout`: T steps in one call, τ in and the recorded
//! states out as numpy arrays.
//!
//! τ is read in place from the caller's array when it is C-contiguous float64 (else
//! converted once): like numpy's own loops, the call assumes no other thread writes
//! that array while it runs; every recorded quantity goes into one buffer allocated up front
//! (fallibly: a rollout too large for memory is a `MemoryError`) and handed to numpy
//! without a copy. Each step moves τ into the chain groups and the recorded rows out of
//! them in one pass ([`plume_core::World::write_rows`] / `read_rows`), without the GIL
//! and in slices that look for Ctrl-C in between ([`crate::stepping`]).

use crate::arrays::tuple;
use crate::errors::{catch, step_error, Failure};
use crate::stepping;
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods};
use plume_core::{ArticulationId, StateField, StepError, World as Sim};
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// The quantities a rollout can record, by name.
const NAMES: [(&str, StateField); 4] = [
    ("q", StateField::Q),
    ("qd", StateField::Qd),
    ("qdd", StateField::Qdd),
    ("tau", StateField::Tau),
];

/// What a rollout runs on: the world, the articulations (one for `World.rollout`) and
/// whether the arrays have a copy axis (`Batch.rollout`).
pub struct Target<'a> {
    pub sim: &'a mut Sim,
    pub ids: &'a [ArticulationId],
    pub dt: f64,
    pub batched: bool,
}

/// The caller's arguments, as Python passed them (`record` None: q and q̇).
pub struct Request<'py, 'a> {
    pub tau: &'a Bound<'py, PyAny>,
    pub steps: Option<i64>,
    pub record: Option<&'a Bound<'py, PyAny>>,
    pub progress: bool,
}

/// Run the rollout and return `{name: array}`; on a failed step or Ctrl-C, the
/// exception carries the finished rows (`rollout`, `rows_valid`).
pub fn run(py: Python<'_>, target: Target<'_>, request: Request<'_, '_>) -> PyResult<Py<PyDict>> {
    let Target {
        sim,
        ids,
        dt,
        batched,
    } = target;
    let count = ids.len();
    if count == 0 {
        return Err(PyValueError::new_err("rollout: no articulation to run"));
    }
    let (nq, nv) = (
        sim.rows_len(ids, StateField::Q) / count,
        sim.rows_len(ids, StateField::Qd) / count,
    );
    let record = match request.record {
        Some(names) => fields(names)?,
        None => vec![NAMES[0], NAMES[1]],
    };
    let tau_array: PyArrayLikeDyn<'_, f64, AllowTypeChange> = request.tau.extract()?;
    let held_shape: Vec<usize> = if batched { vec![count, nv] } else { vec![nv] };
    let shape = tau_array.shape().to_vec();
    let (steps, held) = if shape == held_shape {
        let steps = request.steps.ok_or_else(|| {
            PyValueError::new_err(format!(
                "steps: required when tau is held (shape {})",
                tuple(&shape)
            ))
        })?;
        let steps = u64::try_from(steps)
            .map_err(|_| PyValueError::new_err(format!("steps: must be ≥ 0 (got {steps})")))?;
        (steps, true)
    } else if shape.len() == held_shape.len() + 1 && shape[1..] == held_shape[..] {
        let t = shape[0] as u64;
        if let Some(s) = request.steps.filter(|&s| s as u64 != t || s < 0) {
            return Err(PyValueError::new_err(format!(
                "steps: {s} does not match tau's {t} rows"
            )));
        }
        (t, false)
    } else {
        let expected = if batched {
            format!("(T, {count}, {nv})")
        } else {
            format!("(T, {nv})")
        };
        return Err(PyValueError::new_err(format!(
            "tau: expected an array of shape {expected} or {}, got shape {}",
            tuple(&held_shape),
            tuple(&shape)
        )));
    };
    let owned;
    let tau: &[f64] = match tau_array.as_slice() {
        Ok(s) if tau_array.is_c_contiguous() => s,
        _ => {
            owned = tau_array.as_array().iter().copied().collect::<Vec<f64>>();
            &owned
        }
    };
    if let Some(k) = tau.iter().position(|x| !x.is_finite()) {
        let mut index = Vec::new();
        let mut rest = k;
        for &n in shape.iter().rev() {
            index.push(rest % n);
            rest /= n;
        }
        index.reverse();
        return Err(PyValueError::new_err(format!(
            "tau{index:?}: not finite ({})",
            tau[k]
        )));
    }
    let rows = steps as usize + 1;
    let mut out: Vec<(&str, StateField, usize, Vec<f64>)> = Vec::new();
    for &(name, field) in &record {
        let width = if field == StateField::Q { nq } else { nv } * count;
        let mut buffer = rows.checked_mul(width).and_then(zeroed).ok_or_else(|| {
            PyMemoryError::new_err(format!(
                "rollout: recording {name} for {rows} rows of {width} values does not fit in memory"
            ))
        })?;
        sim.read_rows(ids, field, &mut buffer[..width])
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        out.push((name, field, width, buffer));
    }
    let step_len = count * nv;
    if held {
        sim.write_rows(ids, StateField::Tau, tau)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    let bar = progress_bar(py, request.progress, steps)?;
    let mut done = 0usize;
    let result = stepping::run_with(
        py,
        steps,
        true,
        || {
            catch(|| -> Result<(), Failure> {
                if !held {
                    let t = &tau[done * step_len..(done + 1) * step_len];
                    sim.write_rows(ids, StateField::Tau, t)
                        .map_err(Failure::State)?;
                }
                sim.step(dt).map_err(Failure::Step)?;
                for (_, field, width, buffer) in &mut out {
                    let row = &mut buffer[(done + 1) * *width..(done + 2) * *width];
                    sim.read_rows(ids, *field, row).map_err(Failure::State)?;
                }
                done += 1;
                Ok(())
            })?
        },
        |taken| update(py, bar.as_ref(), taken),
    );
    if let Some(bar) = &bar {
        bar.call_method0(py, "close")?;
    }
    let shaped = |py: Python<'_>, out: Vec<(&str, StateField, usize, Vec<f64>)>| {
        let dict = PyDict::new(py);
        let n = done + 1; // the rows written
        for (name, _, width, mut buffer) in out {
            buffer.truncate(n * width);
            let flat = PyArray1::from_vec(py, buffer);
            let array = if batched {
                flat.reshape([n, count, width / count])?.into_any()
            } else {
                flat.reshape([n, width])?.into_any()
            };
            dict.set_item(name, array)?;
        }
        PyResult::Ok(dict.unbind())
    };
    match result {
        Ok(()) => shaped(py, out),
        Err(e) => {
            let err = match e {
                stepping::Stopped::Failed(Failure::Step(e)) => batch_error(py, e, ids, batched),
                stepping::Stopped::Failed(f) => f.into_pyerr(py),
                stepping::Stopped::Python(err) => err,
            };
            if err.is_instance_of::<crate::errors::DivergenceError>(py)
                || err.is_instance_of::<PyKeyboardInterrupt>(py)
            {
                let value = err.value(py);
                value.setattr("rollout", shaped(py, out)?)?;
                value.setattr("rows_valid", done + 1)?;
            }
            Err(err)
        }
    }
}

/// A failed step's DivergenceError; in a batch it names the copy (`copy`, its index).
pub fn batch_error(py: Python<'_>, e: StepError, ids: &[ArticulationId], batched: bool) -> PyErr {
    let articulation = match &e {
        StepError::NonFinite { articulation, .. }
        | StepError::LimitExceeded { articulation, .. } => Some(*articulation),
        _ => None,
    };
    let copy = articulation.and_then(|a| ids.iter().position(|id| id.index() == a));
    let err = step_error(py, e);
    if batched {
        let value = err.value(py);
        let _ = value.setattr("copy", copy);
        if let Some(k) = copy {
            let message = format!(
                "copy {k}: {}",
                value.str().map_or(String::new(), |s| s.to_string())
            );
            let _ = value.setattr("args", (message,));
        }
    }
    err
}

/// The recorded quantities, from a sequence of names.
fn fields(record: &Bound<'_, PyAny>) -> PyResult<Vec<(&'static str, StateField)>> {
    let names: Vec<String> = if record.is_instance_of::<PyString>() {
        vec![record.extract()?]
    } else {
        record.extract().map_err(|_| {
            PyTypeError::new_err(
                "record: expected a sequence of names from 'q', 'qd', 'qdd', 'tau'",
            )
        })?
    };
    let mut out = Vec::new();
    for name in names {
        let found = NAMES.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "record: unknown quantity '{name}' (expected 'q', 'qd', 'qdd' or 'tau')"
            ))
        })?;
        if !out.contains(found) {
            out.push(*found);
        }
    }
    Ok(out)
}

/// A tqdm bar of `total` steps, if asked for and tqdm is installed (else a warning).
fn progress_bar(py: Python<'_>, on: bool, total: u64) -> PyResult<Option<Py<PyAny>>> {
    if !on {
        return Ok(None);
    }
    match py.import("tqdm") {
        Ok(tqdm) => {
            let kwargs = PyDict::new(py);
            kwargs.set_item("total", total)?;
            kwargs.set_item("unit", "step")?;
            kwargs.set_item("desc", "rollout")?;
            Ok(Some(
                tqdm.getattr("tqdm")?.call((), Some(&kwargs))?.unbind(),
            ))
        }
        Err(_) => {
            let warnings = py.import("warnings")?;
            warnings.call_method1("warn", ("progress=True: install tqdm for a progress bar",))?;
            Ok(None)
        }
    }
}

fn update(py: Python<'_>, bar: Option<&Py<PyAny>>, taken: u64) -> PyResult<()> {
    if let Some(bar) = bar {
        bar.call_method1(py, "update", (taken,))?;
    }
    Ok(())
}

/// `len` zeros, or `None` if they do not fit in memory. Allocated zeroed (calloc), so
/// the operating system supplies zero pages as rows are first written instead of this
/// writing every row twice.
fn zeroed(len: usize) -> Option<Vec<f64>> {
    if len == 0 {
        return Some(Vec::new());
    }
    let layout = std::alloc::Layout::array::<f64>(len).ok()?;
    // SAFETY: `layout` has non-zero size (len > 0).
    let ptr = unsafe { std::alloc::alloc_zeroed(layout) }.cast::<f64>();
    if ptr.is_null() {
        return None;
    }
    // SAFETY: `ptr` comes from the global allocator with the layout of `len` f64s, all
    // of them initialised (zero bits are 0.0), so it is a valid Vec of length and
    // capacity `len`.
    Some(unsafe { Vec::from_raw_parts(ptr, len, len) })
}
