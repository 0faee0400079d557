//! `World.record(path)` and `World.serve(port)`: the CLI's MCAP trace and live view,
//! written while Python steps the world.
//!
//! The world owns the open [`Trace`] (so that `World.step` writes a frame after every
//! step without asking anyone); the [`Recording`] returned to Python is only a handle
//! that closes it. Closing ends the file the way `plume run` does: the last state (if
//! not written yet), then the outcome — `completed`, `diverged` (the DivergenceError's
//! message), `interrupted` (KeyboardInterrupt) or `failed` (any other exception) — then
//! the summary and footer. A world dropped with a recording open still finishes the
//! file (plume-trace finishes on drop), without an outcome.

use crate::errors::{guarded, trace_error, DivergenceError};
use crate::world::World;
use plume_trace::{Pace, TraceWriter};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyType;
use std::path::PathBuf;

/// An open trace, owned by the world it records.
pub struct Trace {
    /// Which `record()` or `serve()` call opened it.
    pub token: u64,
    pub writer: TraceWriter,
    /// A live view's pace, if it has one.
    pub pace: Option<Pace>,
}

impl Trace {
    /// Where it goes, for messages: the file, or the live view's address.
    pub fn describe(&self) -> String {
        match (self.writer.path(), self.writer.live_port()) {
            (Some(p), _) => p.display().to_string(),
            (None, Some(port)) => format!("ws://{}:{port}", plume_trace::LIVE_HOST),
            (None, None) => "nowhere".to_owned(),
        }
    }
}

/// Close the world's trace if it is the one opened with `token`: last frame, outcome,
/// footer. Returns the frames written, or `None` if that trace was already closed.
pub fn close(world: &mut World, token: u64, status: &str, detail: &str) -> PyResult<Option<u64>> {
    if world.trace.as_ref().is_none_or(|t| t.token != token) {
        return Ok(None);
    }
    let Some(Trace { mut writer, .. }) = world.trace.take() else {
        return Ok(None);
    };
    let (sim, id) = (&world.sim, world.id);
    let summary = guarded(|| {
        writer.write_frame(sim, id)?;
        writer.record_outcome(status, detail)?;
        writer.finish()
    })?
    .map_err(trace_error)?;
    Ok(Some(summary.frames))
}

/// An open MCAP recording or live view of a world (from `World.record` or
/// `World.serve`). Closes on leaving a `with` block, or on `close()`.
#[pyclass(module = "plume", name = "Recording")]
pub struct Recording {
    world: Py<World>,
    token: u64,
    path: Option<PathBuf>,
    port: Option<u16>,
    /// Frames in the finished file, once closed.
    frames: Option<u64>,
}

impl Recording {
    /// A handle on the trace opened with `token` on `world`.
    pub fn new(world: Py<World>, token: u64, path: Option<PathBuf>, port: Option<u16>) -> Self {
        Self {
            world,
            token,
            path,
            port,
            frames: None,
        }
    }

    fn finish(&mut self, py: Python<'_>, status: &str, detail: &str) -> PyResult<()> {
        let mut world = self.world.bind(py).borrow_mut();
        if let Some(frames) = close(&mut world, self.token, status, detail)? {
            self.frames = Some(frames);
        }
        Ok(())
    }
}

#[pymethods]
impl Recording {
    /// The trace file (None: a live view only).
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// The live view's port on 127.0.0.1 (None: no live view).
    #[getter]
    fn port(&self) -> Option<u16> {
        self.port
    }

    /// The live view's address, `ws://127.0.0.1:PORT`, to open in Foxglove (None: no
    /// live view).
    #[getter]
    fn url(&self) -> Option<String> {
        self.port
            .map(|p| format!("ws://{}:{p}", plume_trace::LIVE_HOST))
    }

    /// Whether the trace is closed (finished and readable).
    #[getter]
    fn closed(&self, py: Python<'_>) -> bool {
        let world = self.world.bind(py).borrow();
        world.trace.as_ref().is_none_or(|t| t.token != self.token)
    }

    /// Frames (time instants) written so far: one on each of `/joint_states`,
    /// `/energy`, `/momentum` and `/tf`.
    #[getter]
    fn frames(&self, py: Python<'_>) -> u64 {
        let world = self.world.bind(py).borrow();
        match &world.trace {
            Some(t) if t.token == self.token => t.writer.summary().frames,
            _ => self.frames.unwrap_or(0),
        }
    }

    /// Finish the trace with outcome `completed`. Closing twice does nothing.
    fn close(&mut self, py: Python<'_>) -> PyResult<()> {
        self.finish(py, "completed", "")
    }

    fn __enter__(slf: Bound<'_, Self>) -> Bound<'_, Self> {
        slf
    }

    /// Finish the trace with the outcome the exception (if any) tells; never swallows it.
    fn __exit__(
        &mut self,
        py: Python<'_>,
        exc_type: Option<Bound<'_, PyType>>,
        exc_value: Option<Bound<'_, PyAny>>,
        _traceback: Option<Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let detail = exc_value
            .as_ref()
            .and_then(|e| e.str().ok())
            .map(|s| s.to_string())
            .unwrap_or_default();
        let status = match &exc_type {
            None => "completed",
            Some(t) if t.is_subclass_of::<DivergenceError>()? => "diverged",
            Some(t) if t.is_subclass_of::<PyKeyboardInterrupt>()? => "interrupted",
            Some(_) => "failed",
        };
        let detail = match (&exc_type, status) {
            (Some(t), "failed") => format!("{}: {detail}", t.name()?),
            (_, "interrupted") => {
                let t = self.world.bind(py).borrow().sim.time();
                format!("KeyboardInterrupt at t = {t:.6} s")
            }
            _ => detail,
        };
        self.finish(py, status, &detail)?;
        Ok(false)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let state = if self.closed(py) { "closed" } else { "open" };
        let to = match (&self.path, self.url()) {
            (Some(p), None) => p.display().to_string(),
            (None, Some(url)) => url,
            (Some(p), Some(url)) => format!("{} and {url}", p.display()),
            (None, None) => String::new(),
        };
        format!(
            "<plume.Recording {to:?}: {} frames, {state}>",
            self.frames(py)
        )
    }
}
