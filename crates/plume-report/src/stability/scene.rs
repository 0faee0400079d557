//! The scenes of the stability report: [`StressScene`], and loading them from files.

use crate::error::ReportError;
use glam::DVec3;
use plume_core::ArticulationSpec;
use std::path::Path;

/// One scene of the stability report: an articulation under gravity, with the dt its
/// file was written for and the horizon it is run over.
#[derive(Clone, Debug, PartialEq)]
pub struct StressScene {
    /// Name used in tables and charts (a file's stem, e.g. `stiff_spring`).
    pub name: String,
    /// The articulation.
    pub spec: ArticulationSpec,
    /// Gravity in the world frame, m/s².
    pub gravity: DVec3,
    /// The scene's own time step, s; also run when
    /// [`StabilityOptions::include_scene_dt`](super::StabilityOptions::include_scene_dt) is set.
    pub dt: f64,
    /// How long each run lasts, s (capped by [`StabilityOptions::max_horizon`](super::StabilityOptions::max_horizon)).
    pub horizon: f64,
}

impl StressScene {
    /// A scene with dt = 1/60 s and a 10 s horizon.
    pub fn new(name: impl Into<String>, spec: ArticulationSpec, gravity: DVec3) -> Self {
        Self {
            name: name.into(),
            spec,
            gravity,
            dt: 1.0 / 60.0,
            horizon: 10.0,
        }
    }

    /// A loaded scene file: its articulation and gravity, its `dt`, and its `duration`
    /// as the horizon.
    pub fn from_scene(name: impl Into<String>, scene: &plume_scene::Scene) -> Self {
        Self {
            name: name.into(),
            spec: scene.spec.clone(),
            gravity: scene.gravity,
            dt: scene.dt,
            horizon: scene.duration,
        }
    }

    /// Read a scene file ([`plume_scene::Scene::load`]); its name is the file stem.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ReportError> {
        let path = path.as_ref();
        let scene = plume_scene::Scene::load(path)?;
        let name = path
            .file_stem()
            .map_or_else(|| scene.file.clone(), |s| s.to_string_lossy().into_owned());
        Ok(Self::from_scene(name, &scene))
    }
}

/// Every `*.toml` scene in `dir` (not recursing), sorted by file name — how `plume
/// report stability` finds `scenes/stress/`.
pub fn load_stress_scenes(dir: impl AsRef<Path>) -> Result<Vec<StressScene>, ReportError> {
    let dir = dir.as_ref();
    let io = |source| ReportError::Io {
        path: dir.to_owned(),
        source,
    };
    let mut paths = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "toml") {
            paths.push(path);
        }
    }
    paths.sort();
    paths.iter().map(StressScene::load).collect()
}
