//! How plume's Rust errors become Python exceptions.
//!
//! A Python user should be able to catch every failure with the exception a Python
//! library would raise, and read the same message the `plume` command prints:
//! - a bad scene file → `ValueError` with the file, line and field path
//!   (`double.toml:14: link "upper".inertia: …`); a file that cannot be read →
//!   `FileNotFoundError` / `OSError` with the same message as the CLI;
//! - a state of the wrong shape or a non-finite value → `ValueError`;
//! - a step that diverges → [`DivergenceError`] (a `RuntimeError`) naming the step and
//!   the link, with the parts as attributes;
//! - a trace that cannot be written → `OSError`.
//!
//! No Rust panic reaches Python: inputs are checked before they reach plume-core, and
//! the calls into it run under [`guarded`], which turns a panic (a bug) into a
//! `RuntimeError` rather than pyo3's `PanicException`, which `except Exception` misses.

use plume_core::{StateError, StepError};
use plume_scene::SceneError;
use plume_trace::TraceError;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

pyo3::create_exception!(
    plume,
    DivergenceError,
    PyRuntimeError,
    "A step whose result is not finite, exceeds a limit, or whose solver failed.\n\n\
     The world keeps the state it had before the failed step. Attributes: `step` (index of\n\
     the failed step), `time` (simulated time at its start, s), `link` (name of the first\n\
     offending link, or None for a solver failure), `quantity` ('q', 'qd', 'qdd' or None),\n\
     `copy` (in a Batch, the index of the failed copy; else None). One a rollout raises also\n\
     has `rollout` (the rows finished before the failed step) and `rows_valid` (how many)."
);

/// A scene that cannot be loaded, with the CLI's message.
pub fn scene_error(e: SceneError) -> PyErr {
    let message = e.to_string();
    match e {
        SceneError::Read { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message)
        }
        SceneError::Read { .. } => PyOSError::new_err(message),
        SceneError::Invalid { .. } => PyValueError::new_err(message),
    }
}

/// A state assignment that does not fit.
pub fn state_error(e: StateError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A trace that cannot be written.
pub fn trace_error(e: TraceError) -> PyErr {
    PyOSError::new_err(e.to_string())
}

/// A failed step: [`DivergenceError`] with its parts as attributes, or `ValueError` for
/// a bad time step.
pub fn step_error(py: Python<'_>, e: StepError) -> PyErr {
    let message = e.to_string();
    let Some(at) = e.at() else {
        return PyValueError::new_err(message); // InvalidDt: no step was taken
    };
    let (step, time) = (at.step, at.time);
    let (link, quantity) = match &e {
        StepError::NonFinite { link, quantity, .. }
        | StepError::LimitExceeded { link, quantity, .. } => (Some(link.clone()), Some(*quantity)),
        _ => (None, None),
    };
    let err = DivergenceError::new_err(message);
    let value = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail short of running
    // out of memory; if it does, the message alone still says everything.
    let _ = value.setattr("step", step);
    let _ = value.setattr("time", time);
    let _ = value.setattr("link", link);
    let _ = value.setattr("quantity", quantity);
    let _ = value.setattr("copy", None::<usize>); // a batch's names the copy (rollout.rs)
    err
}

/// Why a run of steps stopped early, kept as Rust values so that it can be produced
/// while the GIL is released and turned into an exception afterwards.
#[derive(Debug)]
pub enum Failure {
    /// A step failed.
    Step(StepError),
    /// The trace could not be written.
    Trace(TraceError),
    /// A state assignment between steps was refused.
    State(StateError),
    /// plume panicked: a bug.
    Panic(String),
}

impl Failure {
    /// The Python exception for this failure.
    pub fn into_pyerr(self, py: Python<'_>) -> PyErr {
        match self {
            Failure::Step(e) => step_error(py, e),
            Failure::Trace(e) => trace_error(e),
            Failure::State(e) => state_error(e),
            Failure::Panic(message) => internal_error(&message),
        }
    }
}

fn internal_error(message: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "plume internal error (a bug, please report it): {message}"
    ))
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".to_owned())
}

/// Run `f`, turning a panic into [`Failure::Panic`].
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, Failure> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| Failure::Panic(panic_message(&*p)))
}

/// Run `f`, turning a panic into a `RuntimeError`.
pub fn guarded<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| internal_error(&panic_message(&*p)))
}
