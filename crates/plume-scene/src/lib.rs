//! # plume-scene
//!
//! Scene files for plume: one file describes one world — gravity, time step, run length,
//! integrator — and one articulation, with URDF semantics (see `scenes/` in the
//! repository for examples). Two formats are read:
//!
//! - **TOML** (`*.toml`), plume's own: every field of plume-core's [`LinkSpec`] plus an
//!   optional display shape per link.
//! - **URDF** (`*.urdf`), for robots that already exist (see [`urdf`] for what is
//!   imported and how fixed joints are welded away).
//!
//! The point of this crate is that a bad file fails *before anything runs* and says
//! where: every [`SceneError`] reads `file:line: field.path: reason`. A loaded
//! [`Scene`] is therefore always buildable. What plume accepts but a reader should
//! know (something read but not simulated, an inertia no real body has) is in
//! [`Scene::notes`].
//!
//! Data flows one way: text → [`Scene`] (checked, with plume-core's own
//! [`ArticulationSpec::validate`] as the last word) → [`Scene::build`] → a
//! [`World`]. Nothing here steps or writes.
//!
//! ```
//! let text = r#"
//! [world]
//! gravity = [0.0, -9.81, 0.0]
//! dt = 0.01
//! duration = 1.0
//!
//! [[link]]
//! name = "bob"
//! parent = "world"
//! mass = 1.0
//! com = [0.0, -1.0, 0.0]
//! inertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]
//! [link.joint]
//! type = "revolute"
//! axis = [0.0, 0.0, 1.0]
//! q = 0.5
//! "#;
//! let scene = plume_scene::Scene::from_toml_str("bob.toml", text).unwrap();
//! let (mut world, id) = scene.build().unwrap();
//! world.step(scene.dt).unwrap();
//! assert!(world.q(id)[0] < 0.5);
//! ```
#![warn(missing_docs)]

mod error;
mod inertia;
mod lenient;
mod locate;
mod shape;
mod toml_scene;
pub mod urdf;

pub use error::SceneError;
pub use shape::{Shape, ShapeKind};

use glam::DVec3;
use plume_core::{
    ArticulationId, ArticulationSpec, BuildError, Integrator, LinkSpec, Placement, World,
};
use std::path::Path;

/// Which format a scene was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneFormat {
    /// plume's TOML scene format.
    Toml,
    /// URDF (XML).
    Urdf,
}

impl SceneFormat {
    /// `"toml"` or `"urdf"`.
    pub fn name(self) -> &'static str {
        match self {
            SceneFormat::Toml => "toml",
            SceneFormat::Urdf => "urdf",
        }
    }
}

/// A frame that moves rigidly with a link but is not one: a URDF link welded onto its
/// parent by a fixed joint. For display only.
#[derive(Clone, Debug, PartialEq)]
pub struct FixedFrame {
    /// The frame's name (the URDF link's).
    pub name: String,
    /// The link it is welded to, or `None` for the fixed world.
    pub parent: Option<String>,
    /// Its placement in that link's frame.
    pub placement: Placement,
}

/// A checked scene: world settings, one articulation, and what a viewer needs.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The file as it was named (used in messages).
    pub file: String,
    /// The file's text, kept so that a trace can record exactly what ran.
    pub source: String,
    /// The format it was read from.
    pub format: SceneFormat,
    /// Gravity in the world frame, m/s².
    pub gravity: DVec3,
    /// Time step, s.
    pub dt: f64,
    /// Run length, s.
    pub duration: f64,
    /// Time integrator.
    pub integrator: Integrator,
    /// The articulation, validated by plume-core.
    pub spec: ArticulationSpec,
    /// Per link of `spec`, the name of its inboard joint (the link's own name in TOML;
    /// the `<joint name>` in URDF).
    pub joint_names: Vec<String>,
    /// Per link of `spec`, its display shape.
    pub shapes: Vec<Shape>,
    /// Frames welded to links (URDF fixed joints), for display.
    pub fixed_frames: Vec<FixedFrame>,
    /// Things read but not simulated (URDF velocity limits, friction…) and inertias no
    /// real body has (simulated as given), one line each; a line that concerns one
    /// element starts with its line in the file (`line 16: link "upper".inertia: …`).
    pub notes: Vec<String>,
}

/// The names of every integrator ([`Integrator::ALL`]), comma-separated, for messages.
pub fn integrator_names() -> String {
    Integrator::ALL.map(Integrator::name).join(", ")
}

impl Scene {
    /// Read and check a scene file: URDF if the name ends in `.urdf`, TOML otherwise.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
            file: file.clone(),
            source,
        })?;
        let is_urdf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        if is_urdf {
            Self::from_urdf_str(&file, &text)
        } else {
            Self::from_toml_str(&file, &text)
        }
    }

    /// Check a TOML scene given as text; `file` names it in errors.
    pub fn from_toml_str(file: &str, text: &str) -> Result<Scene, SceneError> {
        toml_scene::parse(file, text)
    }

    /// Import a URDF robot given as text; `file` names it in errors. The world settings
    /// are [`urdf::URDF_GRAVITY`], [`urdf::URDF_DT`] and [`urdf::URDF_DURATION`].
    pub fn from_urdf_str(file: &str, text: &str) -> Result<Scene, SceneError> {
        urdf::parse(file, text, false)
    }

    /// [`Scene::from_urdf_str`] with the root link on a free joint (`floating_base`):
    /// the robot moves freely in the world, its root's inertial included.
    pub fn from_urdf_str_floating(file: &str, text: &str) -> Result<Scene, SceneError> {
        urdf::parse(file, text, true)
    }

    /// [`Scene::load`], with a URDF robot's root on a free joint when `floating_base`
    /// (ignored for TOML scenes, whose joints say it themselves).
    pub fn load_with(path: impl AsRef<Path>, floating_base: bool) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let is_urdf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        if !(floating_base && is_urdf) {
            return Self::load(path);
        }
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
            file: file.clone(),
            source,
        })?;
        Self::from_urdf_str_floating(&file, &text)
    }

    /// A world holding this scene's articulation, with its gravity and integrator.
    ///
    /// Cannot fail for a scene as loaded (it was validated); it can if `spec` was edited
    /// since.
    pub fn build(&self) -> Result<(World, ArticulationId), BuildError> {
        let mut world = World::new(self.gravity);
        world.set_integrator(self.integrator);
        let id = world.add_articulation(&self.spec)?;
        Ok((world, id))
    }

    /// The links of the articulation, parent-before-child.
    pub fn links(&self) -> &[LinkSpec] {
        &self.spec.links
    }

    /// The number of steps of `dt` that cover `duration` (at least one).
    pub fn steps_for(duration: f64, dt: f64) -> u64 {
        ((duration / dt).round() as u64).max(1)
    }
}
