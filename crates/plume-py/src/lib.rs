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
//! - [`stepping`] is the step loop shared by both (GIL release, Ctrl-C);
//! - [`arrays`] converts numpy in and out;
//! - [`errors`] maps Rust errors to Python exceptions and keeps panics out.
#![warn(missing_docs)]

mod arrays;
mod batch;
mod errors;
mod record;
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

/// The extension module `plume._plume`.
#[pymodule]
fn _plume(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(load, m)?)?;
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
