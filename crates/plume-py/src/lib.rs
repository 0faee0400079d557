//! # plume-py
//!
//! Python bindings for plume, built by maturin into the wheel whose module is `plume`
//! (this crate is the extension `plume._plume`; `python/plume/__init__.py` re-exports
//! it next to the type stubs). The API follows MuJoCo's and Pinocchio's habits: a world
//! with numpy state arrays in joint order, `step`/`forward`/`reset`, inverse dynamics
//! and the mass matrix, plus what plume adds — MCAP traces and batches.
//!
//! Data flows one way, as in the rest of plume: a scene file or text → plume-scene
//! (checked) → a plume-core world → stepping → plume-trace. This crate only converts at
//! the edges:
//! - [`scene`] loads and builds;
//! - [`world`] is `plume.World`;
//! - [`batch`] is `plume.Batch`, many copies stepped together without the GIL;
//! - [`record`] is `World.record`, the CLI's trace as a context manager;
//! - [`rollout`] is `Batch.rollout` / `World.rollout`: T steps, numpy in and out;
//! - [`stepping`] is the step loop shared by both (GIL release, Ctrl-C);
//! - [`arrays`] converts numpy in and out;
//! - [`errors`] maps Rust errors to Python exceptions and keeps panics out.
#![warn(missing_docs)]

mod arrays;
mod batch;
mod errors;
mod record;
mod rollout;
mod scene;
mod stepping;
mod world;

use pyo3::prelude::*;
use std::path::PathBuf;

/// Load a scene file — TOML, or URDF if the name ends in `.urdf` — into a World.
///
/// Raises ValueError for an invalid scene, with the message `plume check` prints
/// (`file:line: field.path: reason`), and FileNotFoundError / OSError if the file
/// cannot be read. A URDF robot gets gravity (0, 0, −9.81) m/s², dt = 1/240 s,
/// and semi-implicit Euler; with `floating_base=True` its root link hangs on a free
/// joint (6 dof, its inertial simulated) instead of being bolted to the world.
#[pyfunction]
#[pyo3(signature = (path, floating_base = false))]
fn load(path: PathBuf, floating_base: bool) -> PyResult<world::World> {
    world::World::new(scene::load(&path, floating_base)?)
}

/// Run one world `T` steps and return `{name: array}` for what `record` names.
///
/// `world` is a World (it starts from its current state and ends in the last one) or
/// a scene file path (a fresh World, as `plume.load` gives). `tau` is (T, nv), row t
/// the τ of step t, or (nv,) held for `steps` steps; the arrays are (T + 1, nq) for
/// "q" and (T + 1, nv) for "qd", "qdd", "tau", row 0 the initial state. `World.rollout`
/// says the rest; `Batch.rollout` is the same for many copies, with a copy axis.
#[pyfunction(name = "rollout")]
#[pyo3(signature = (world, tau, steps = None, record = None, progress = false))]
fn rollout_one(
    py: Python<'_>,
    world: &Bound<'_, PyAny>,
    tau: &Bound<'_, PyAny>,
    steps: Option<i64>,
    record: Option<&Bound<'_, PyAny>>,
    progress: bool,
) -> PyResult<Py<pyo3::types::PyDict>> {
    if let Ok(w) = world.cast::<world::World>() {
        return w.borrow_mut().rollout(py, tau, steps, record, progress);
    }
    let path: PathBuf = world.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(
            "world: expected a plume.World or a scene file path (str or os.PathLike)",
        )
    })?;
    world::World::new(scene::load(&path, false)?)?.rollout(py, tau, steps, record, progress)
}

/// The extension module `plume._plume`.
#[pymodule]
fn _plume(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(rollout_one, m)?)?;
    m.add_class::<world::World>()?;
    m.add_class::<batch::Batch>()?;
    m.add_class::<record::Recording>()?;
    m.add(
        "DivergenceError",
        m.py().get_type::<errors::DivergenceError>(),
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
