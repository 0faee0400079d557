//! Running `n` steps from one Python call.
//!
//! A long run releases the GIL, so that other Python threads go on while plume steps,
//! and it does so in slices of about [`SLICE`] of wall time, taking the GIL back
//! between slices to look for Ctrl-C: `KeyboardInterrupt` stops a long `step(n)` within
//! a slice, with every step taken so far kept. A short run (a single `World.step()`,
//! the usual control loop) keeps the GIL: releasing and re-taking it would cost more
//! than the step.

use crate::errors::Failure;
use pyo3::prelude::*;
use std::time::{Duration, Instant};

/// Wall time between looks at Python's signal flag during a long run.
const SLICE: Duration = Duration::from_millis(50);
/// Steps between looks at the clock within a slice.
const CLOCK_EVERY: u64 = 64;

/// Why a run of steps stopped short.
pub enum Stopped {
    /// A step failed.
    Failed(Failure),
    /// Python raised between slices (Ctrl-C's `KeyboardInterrupt`, or the slice hook).
    Python(PyErr),
}

/// Take `n` steps with `step`; `release_gil` runs them without the GIL, in slices.
pub fn run<F>(py: Python<'_>, n: u64, release_gil: bool, step: F) -> PyResult<()>
where
    F: FnMut() -> Result<(), Failure> + Send,
{
    run_with(py, n, release_gil, step, |_| Ok(())).map_err(|e| match e {
        Stopped::Failed(f) => f.into_pyerr(py),
        Stopped::Python(err) => err,
    })
}

/// [`run`], calling `after_slice` with the GIL held after each slice with the steps
/// that slice took (a progress bar's update).
pub fn run_with<F, G>(
    py: Python<'_>,
    n: u64,
    release_gil: bool,
    mut step: F,
    mut after_slice: G,
) -> Result<(), Stopped>
where
    F: FnMut() -> Result<(), Failure> + Send,
    G: FnMut(u64) -> PyResult<()>,
{
    if !release_gil {
        for _ in 0..n {
            step().map_err(Stopped::Failed)?;
        }
        return after_slice(n).map_err(Stopped::Python);
    }
    let mut done = 0;
    while done < n {
        let remaining = n - done;
        let (taken, result) = py.detach(|| slice(remaining, &mut step));
        done += taken;
        after_slice(taken).map_err(Stopped::Python)?;
        result.map_err(Stopped::Failed)?;
        if done < n {
            py.check_signals().map_err(Stopped::Python)?;
        }
    }
    Ok(())
}

/// Up to `n` steps, stopping early after about [`SLICE`]. Returns the steps taken.
fn slice<F>(n: u64, step: &mut F) -> (u64, Result<(), Failure>)
where
    F: FnMut() -> Result<(), Failure>,
{
    let started = Instant::now();
    for k in 0..n {
        if let Err(e) = step() {
            return (k, Err(e));
        }
        if (k + 1) % CLOCK_EVERY == 0 && started.elapsed() >= SLICE {
            return (k + 1, Ok(()));
        }
    }
    (n, Ok(()))
}

/// The number of steps asked for: a non-negative integer.
pub fn count(n: i64) -> PyResult<u64> {
    u64::try_from(n)
        .map_err(|_| pyo3::exceptions::PyValueError::new_err(format!("n: must be ≥ 0 (got {n})")))
}
