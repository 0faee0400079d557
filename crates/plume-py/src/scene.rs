//! Scenes in: a file (TOML or URDF by extension) or text, checked by plume-scene, then
//! built into a plume-core world. The Python classes keep the [`Scene`] so that
//! `reset()` can rebuild from it and a trace can record the text that ran.

use crate::errors::{guarded, scene_error};
use plume_core::{ArticulationId, Limits, World as Sim};
use plume_scene::Scene;
use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;
use std::path::Path;

/// Read and check a scene file.
pub fn load(path: &Path, floating_base: bool) -> PyResult<Scene> {
    guarded(|| Scene::load_with(path, floating_base))?.map_err(scene_error)
}

/// Check a TOML scene given as text; `file` names it in messages.
pub fn from_toml(text: &str, file: &str) -> PyResult<Scene> {
    guarded(|| Scene::from_toml_str(file, text))?.map_err(scene_error)
}

/// Check a URDF robot given as text; `file` names it in messages.
pub fn from_urdf(text: &str, file: &str) -> PyResult<Scene> {
    guarded(|| Scene::from_urdf_str(file, text))?.map_err(scene_error)
}

/// A world with `count` copies of the scene's articulation, its gravity and integrator,
/// and the divergence bounds of the CLI ([`Limits::TOOLS`]). A scene as loaded always
/// builds; the error (as the CLI prints it) is for the rest.
pub fn build(scene: &Scene, count: usize) -> PyResult<(Sim, Vec<ArticulationId>)> {
    let fail = |e: plume_core::BuildError| match e {
        plume_core::BuildError::TooLarge { .. } => PyMemoryError::new_err(e.to_string()),
        _ => PyValueError::new_err(format!("{}: {e}", scene.file)),
    };
    guarded(|| {
        let mut sim = Sim::new(scene.gravity);
        sim.set_integrator(scene.integrator);
        sim.set_limits(Limits::TOOLS);
        let ids = sim.add_articulations(&scene.spec, count)?;
        Ok((sim, ids))
    })?
    .map_err(fail)
}

/// The names of the joints that are degrees of freedom, in dof order: the scene's joint
/// names (a TOML link's own name, a URDF `<joint name>`), as the trace writes them.
/// Mimic joints are left out (see [`all_joint_names`]).
pub fn joint_names(scene: &Scene) -> Vec<String> {
    moving(scene, false)
}

/// The names of every moving joint, mimic joints included, in tree order.
pub fn all_joint_names(scene: &Scene) -> Vec<String> {
    moving(scene, true)
}

fn moving(scene: &Scene, followers: bool) -> Vec<String> {
    scene
        .links()
        .iter()
        .zip(&scene.joint_names)
        .filter(|(l, _)| l.joint.kind != plume_core::JointKind::Fixed)
        .filter(|(l, _)| followers || l.mimic.is_none())
        .map(|(_, n)| n.clone())
        .collect()
}

/// The names of every link, parent-before-child (the order of `link_poses`).
pub fn link_names(scene: &Scene) -> Vec<String> {
    scene.links().iter().map(|l| l.name.clone()).collect()
}

/// A time step must be finite and > 0.
pub fn check_dt(dt: f64) -> PyResult<f64> {
    if dt.is_finite() && dt > 0.0 {
        Ok(dt)
    } else {
        Err(PyValueError::new_err(format!(
            "dt: must be finite and > 0 (got {dt})"
        )))
    }
}

/// A limit must be > 0 (`inf` for none).
pub fn check_limit(name: &str, value: f64) -> PyResult<f64> {
    if value > 0.0 {
        Ok(value)
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: must be > 0, or inf for no limit (got {value})"
        )))
    }
}

/// The integrator called `name`, or `ValueError` listing the known ones.
pub fn integrator(name: &str) -> PyResult<plume_core::Integrator> {
    name.parse().map_err(PyValueError::new_err)
}
