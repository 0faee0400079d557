//! # plume-trace
//!
//! Record a simulation as an [MCAP](https://mcap.dev) file that Foxglove opens as it is:
//! joint states and energy to plot, link poses and shapes for the 3D panel, and the
//! scene text itself so that a trace says exactly what produced it.
//!
//! A trace is only worth having if it survives the runs that go wrong, so the writer
//! finishes the file (summary, footer) on [`TraceWriter::finish`] *and* when it is
//! dropped — a run that diverges, is interrupted or hits an error still leaves a valid
//! file. The writer only reads the world; it never steps or mutates it, so the same
//! writer serves the command line and, later, the Python bindings.
//!
//! ## What is in a trace
//! All messages are JSON with JSON Schema schemas ([`schemas`]); log time = simulated
//! time.
//! - `/joint_states` (`plume.JointState`): `t`, `name`, `position`, `velocity`,
//!   `acceleration`, `effort`, in dof order — one per [`TraceWriter::write_frame`].
//! - `/energy` (`plume.Energy`): `t`, `kinetic`, `potential`, `total`, with each frame.
//! - `/momentum` (`plume.Momentum`): `t`, `linear` and `angular` (`x`, `y`, `z`), the
//!   articulation's total momentum in world coordinates about the world origin, with
//!   each frame (constant when no gravity, joint or external force acts).
//! - `/tf` (`foxglove.FrameTransforms`): every link's frame in its parent's (root links
//!   in `world`), plus the scene's fixed frames, with each frame.
//! - `/scene` (`foxglove.SceneUpdate`): one entity per link (its box or capsule),
//!   written once when the trace is created.
//! - metadata `plume`: `scene` (the text), `scene_file`, `scene_format`,
//!   `plume_version`, `integrator`, `dt`, `gravity`; and `plume.outcome`
//!   ([`TraceWriter::record_outcome`]) when the run says how it ended.
//!
//! [`CompareTraceWriter`] writes the finished runs of several engines (`plume compare`:
//! plume and rapier) into one trace, each engine's topics and frames under its own
//! prefix (`/plume/joint_states`, `rapier/<link>`), so that Foxglove overlays them.
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let scene = plume_scene::Scene::load("scenes/double_pendulum_45.toml")?;
//! let (mut world, id) = scene.build()?;
//! let mut trace = plume_trace::TraceWriter::create("double.mcap", &scene)?;
//! world.forward()?; // q̈ at the initial state, for the first message
//! trace.write_frame(&world, id)?;
//! for _ in 0..600 {
//!     world.step(scene.dt)?;
//!     trace.write_frame(&world, id)?;
//! }
//! trace.finish()?;
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]

mod compare;
mod messages;
pub mod schemas;
mod sink;

pub use compare::{CompareTraceWriter, EngineState, Overlay};

pub use messages::WORLD_FRAME;

use messages::{EnergyMsg, FrameTransform, FrameTransforms, JointState, MomentumMsg};
use plume_core::{reference, ArticulationId, Energy, Placement, World};
use plume_scene::Scene;
use sink::{ChannelIndex, Sink};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Topic of the joint states.
pub const TOPIC_JOINT_STATES: &str = "/joint_states";
/// Topic of the energy.
pub const TOPIC_ENERGY: &str = "/energy";
/// Topic of the total momentum.
pub const TOPIC_MOMENTUM: &str = "/momentum";
/// Topic of the link poses.
pub const TOPIC_TF: &str = "/tf";
/// Topic of the link shapes.
pub const TOPIC_SCENE: &str = "/scene";

/// plume's version, as recorded in every trace.
pub const PLUME_VERSION: &str = env!("CARGO_PKG_VERSION");

/// A trace that could not be written.
#[derive(Debug, Error)]
pub enum TraceError {
    /// Creating or writing the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The trace file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The MCAP writer refused a record.
    #[error("{path}: {source}")]
    Mcap {
        /// The trace file.
        path: PathBuf,
        /// The MCAP error.
        source: mcap::McapError,
    },
}

/// How many messages a trace holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraceSummary {
    /// Frames written: messages on `/joint_states` (and on each of `/energy`,
    /// `/momentum` and `/tf`).
    pub frames: u64,
    /// All messages, `/scene` included.
    pub messages: u64,
}

/// Writes one articulation's run into an MCAP file. Finishes the file when dropped.
#[derive(Debug)]
pub struct TraceWriter {
    sink: Sink,
    /// Names of the velocity coordinates (`/joint_states.name`).
    dof_names: Vec<String>,
    /// Names of the configuration coordinates, where they differ.
    position_names: Option<Vec<String>>,
    /// Per link: its name and its parent's frame.
    frames: Vec<(String, String)>,
    /// Fixed frames: (parent frame, name, placement).
    fixed: Vec<(String, String, Placement)>,
    /// Log time of the last frame written, to skip writing the same instant twice.
    last_time: Option<u64>,
    written: u64,
}

impl TraceWriter {
    /// Create (or truncate) the trace at `path` for `scene`: writes the metadata, the
    /// schemas and channels, and the `/scene` shapes.
    pub fn create(path: impl AsRef<Path>, scene: &Scene) -> Result<Self, TraceError> {
        let mut sink = Sink::create(path.as_ref())?;
        sink.write_metadata("plume", metadata(scene))?;
        for (topic, schema_name, schema) in [
            (
                Topic::JointStates,
                schemas::JOINT_STATE,
                schemas::joint_state(),
            ),
            (Topic::Energy, schemas::ENERGY, schemas::energy()),
            (
                Topic::Tf,
                schemas::FRAME_TRANSFORMS,
                schemas::frame_transforms(),
            ),
            (Topic::Scene, schemas::SCENE_UPDATE, schemas::scene_update()),
            (Topic::Momentum, schemas::MOMENTUM, schemas::momentum()),
        ] {
            let added = sink.add_channel(topic.name(), schema_name, &schema)?;
            debug_assert_eq!(added, topic.channel(), "channels are added in Topic order");
        }
        let links = scene.links();
        let entities: Vec<_> = links
            .iter()
            .zip(&scene.shapes)
            .map(|(l, s)| messages::entity(&l.name, s))
            .collect();
        sink.write(
            Topic::Scene.channel(),
            0,
            &serde_json::json!({ "deletions": [], "entities": entities }),
        )?;

        let world = || WORLD_FRAME.to_owned();
        Ok(TraceWriter {
            sink,
            dof_names: coordinate_names(links, &scene.joint_names, false),
            position_names: {
                let q = coordinate_names(links, &scene.joint_names, true);
                let v = coordinate_names(links, &scene.joint_names, false);
                (q != v).then_some(q)
            },
            frames: links
                .iter()
                .map(|l| (l.name.clone(), l.parent.clone().unwrap_or_else(world)))
                .collect(),
            fixed: scene
                .fixed_frames
                .iter()
                .map(|f| {
                    (
                        f.parent.clone().unwrap_or_else(world),
                        f.name.clone(),
                        f.placement,
                    )
                })
                .collect(),
            last_time: None,
            written: 0,
        })
    }

    /// The trace file's path.
    pub fn path(&self) -> &Path {
        &self.sink.path
    }

    /// Messages written so far.
    pub fn summary(&self) -> TraceSummary {
        TraceSummary {
            frames: self.written,
            messages: self.sink.messages,
        }
    }

    /// Write the articulation's current state at the world's current time: one message
    /// on each of `/joint_states`, `/energy`, `/momentum` and `/tf`. `acceleration` is whatever q̈ the
    /// world holds — call [`World::forward`] before the first frame. A second frame at
    /// the same instant is skipped. Returns the energy written, or `None` if skipped.
    pub fn write_frame(
        &mut self,
        world: &World,
        id: ArticulationId,
    ) -> Result<Option<Energy>, TraceError> {
        let t = world.time();
        let log_time = messages::nanos(t);
        if self.last_time == Some(log_time) {
            return Ok(None);
        }
        let reduced = world.model(id);
        let (q, qd) = (world.q(id), world.qd(id));
        let energy = reference::energy(&reduced, world.gravity(), &q, &qd);
        let (linear, angular) = reference::momentum(&reduced, &q, &qd);
        // Every joint, mimic joints included: the full tree at its full state (the
        // reduced one itself when nothing follows another).
        let model = reduced.without_mimic();
        let q = reduced.full_q(&q);
        let qd = reduced.full_v(&qd);
        let qdd = reduced.full_v(&world.qdd(id));
        let tau = reduced.full_tau(&world.tau(id));
        // Each link's frame in its parent's: the joint transform at its q.
        let poses: Vec<Placement> = model
            .links
            .iter()
            .map(|l| {
                let (rotation, translation) = l.joint.transform(&q[l.q_range()]).pose();
                Placement {
                    rotation,
                    translation,
                }
            })
            .collect();
        let links = self
            .frames
            .iter()
            .zip(&poses)
            .map(|((name, parent), p)| (parent, name, p));
        let fixed = self.fixed.iter().map(|(parent, name, p)| (parent, name, p));
        let transforms: Vec<FrameTransform> = links
            .chain(fixed)
            .map(|(parent, name, p)| FrameTransform::new(t, parent, name, p))
            .collect();
        let state = JointState {
            t,
            name: &self.dof_names,
            position_name: self.position_names.as_deref(),
            position: &q,
            velocity: &qd,
            acceleration: &qdd,
            effort: &tau,
        };
        self.sink
            .write(Topic::JointStates.channel(), log_time, &state)?;
        self.sink.write(
            Topic::Energy.channel(),
            log_time,
            &EnergyMsg::new(t, &energy),
        )?;
        self.sink.write(
            Topic::Momentum.channel(),
            log_time,
            &MomentumMsg::new(t, linear, angular),
        )?;
        self.sink.write(
            Topic::Tf.channel(),
            log_time,
            &FrameTransforms {
                transforms: &transforms,
            },
        )?;
        self.written += 1;
        self.last_time = Some(log_time);
        Ok(Some(energy))
    }

    /// Record how the run ended (metadata `plume.outcome`: `status`, e.g. `completed`,
    /// `diverged`, `interrupted`, and free-form `detail`).
    pub fn record_outcome(&mut self, status: &str, detail: &str) -> Result<(), TraceError> {
        let mut m = BTreeMap::new();
        m.insert("status".to_owned(), status.to_owned());
        m.insert("detail".to_owned(), detail.to_owned());
        m.insert("frames".to_owned(), self.written.to_string());
        self.sink.write_metadata("plume.outcome", m)
    }

    /// Write the summary and footer and close the file.
    pub fn finish(mut self) -> Result<TraceSummary, TraceError> {
        self.sink.close()?;
        Ok(self.summary())
    }
}

impl Drop for TraceWriter {
    /// Finish the file so that an early exit still leaves a valid trace.
    fn drop(&mut self) {
        let _ = self.sink.close();
    }
}

/// The four channels of a [`TraceWriter`], in the order they are added to its sink.
#[derive(Clone, Copy)]
enum Topic {
    JointStates,
    Energy,
    Tf,
    Scene,
    Momentum,
}

impl Topic {
    fn name(self) -> &'static str {
        match self {
            Topic::JointStates => TOPIC_JOINT_STATES,
            Topic::Energy => TOPIC_ENERGY,
            Topic::Tf => TOPIC_TF,
            Topic::Scene => TOPIC_SCENE,
            Topic::Momentum => TOPIC_MOMENTUM,
        }
    }

    fn channel(self) -> ChannelIndex {
        ChannelIndex(self as usize)
    }
}

fn metadata(scene: &Scene) -> BTreeMap<String, String> {
    let g = scene.gravity;
    [
        ("scene", scene.source.clone()),
        ("scene_file", scene.file.clone()),
        ("scene_format", scene.format.name().to_owned()),
        ("plume_version", PLUME_VERSION.to_owned()),
        ("integrator", scene.integrator.name().to_owned()),
        ("dt", format!("{:?}", scene.dt)),
        ("gravity", format!("[{:?}, {:?}, {:?}]", g.x, g.y, g.z)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v))
    .collect()
}

/// The names of an articulation's coordinates, joint after joint: a 1-dof joint's
/// name, or the name with a suffix per coordinate for a ball or free joint
/// (configuration: `.x .y .z .qx .qy .qz .qw`; velocity: `.vx … .wz`).
fn coordinate_names(
    links: &[plume_core::LinkSpec],
    names: &[String],
    configuration: bool,
) -> Vec<String> {
    let mut out = Vec::new();
    for (l, n) in links.iter().zip(names) {
        let kind = l.joint.kind;
        if kind == plume_core::JointKind::Fixed {
            continue;
        }
        if !kind.is_multi() {
            out.push(n.clone());
            continue;
        }
        let suffixes: &[&str] = match (configuration, kind) {
            (true, plume_core::JointKind::Free) => &["x", "y", "z", "qx", "qy", "qz", "qw"],
            (true, _) => &["qx", "qy", "qz", "qw"],
            (false, _) => kind.dof_suffixes(),
        };
        out.extend(suffixes.iter().map(|s| format!("{n}.{s}")));
    }
    out
}
