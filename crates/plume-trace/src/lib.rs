//! # plume-trace
//!
//! Record a simulation as an [MCAP](https://mcap.dev) file that Foxglove opens as it is,
//! or serve it live to Foxglove over its WebSocket protocol: joint states and energy to
//! plot, link poses and shapes for the 3D panel, and the scene text itself so that a
//! trace says exactly what produced it. Both go through the
//! [Foxglove SDK](https://docs.rs/foxglove) (`foxglove` crate): its typed messages, its
//! MCAP writer and, with the `live` feature, its WebSocket server.
//!
//! A trace is only worth having if it survives the runs that go wrong, so the writer
//! finishes the file (summary, footer) on [`TraceWriter::finish`] *and* when it is
//! dropped — a run that diverges, is interrupted or hits an error still leaves a valid
//! file. A write that fails (a full disk) is returned by the next frame. The writer only reads the world; it never steps or mutates it, so the same
//! writer serves the command line and the Python bindings.
//!
//! ## What is in a trace
//! Log time = simulated time. Foxglove's own types are the SDK's protobuf messages
//! (schema encoding `protobuf`, the SDK's descriptors), which Foxglove's panels read
//! natively; plume's own are JSON with JSON Schemas ([`schemas`]).
//! - `/joint_states` (`foxglove.JointStates`): per joint its `name`, `position`,
//!   `velocity`, `acceleration` (q̈) and `effort` (τ), mimic joints included — one per
//!   [`TraceWriter::write_frame`]. A ball or free joint has a position-only entry per
//!   configuration coordinate (`joint.x`, `joint.y`, `joint.z` for a free joint, then
//!   `joint.qx` … `joint.qw`) and a position-less entry per velocity coordinate
//!   (`joint.vx` … `joint.wz`, or `joint.wx` … `joint.wz` for a ball joint).
//! - `/energy` (`plume.Energy`, JSON): `t`, `kinetic`, `potential`, `total`, with each
//!   frame.
//! - `/momentum` (`plume.Momentum`, JSON): `t`, `linear` and `angular` (`x`, `y`, `z`),
//!   the articulation's total momentum in world coordinates about the world origin, with
//!   each frame (constant when no gravity, joint or external force acts).
//! - `/tf` (`foxglove.FrameTransforms`): every link's frame in its parent's (root links
//!   in `world`), plus the scene's fixed frames, with each frame.
//! - `/scene` (`foxglove.SceneUpdate`): one entity per link (its box or capsule),
//!   written once when the trace is created.
//! - `/robot_description` (`foxglove.RobotDescription`, JSON, the schema Foxglove has
//!   proposed), URDF scenes only: the robot file itself (`format` `urdf`, the file
//!   base64 in `data`), written once.
//! - metadata `plume`: `scene` (the text), `scene_file`, `scene_format`,
//!   `plume_version`, `integrator`, `dt`, `gravity`; and `plume.outcome`
//!   ([`TraceWriter::record_outcome`]) when the run says how it ended.
//!
//! A live view ([`Outputs::live_port`]) streams the same topics; a viewer that connects
//! late still gets `/scene` and `/robot_description` when it subscribes.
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
#[cfg(feature = "live")]
mod live;
mod messages;
mod pace;
pub mod schemas;
mod sink;

pub use compare::{CompareTraceWriter, Overlay};
pub use messages::WORLD_FRAME;
pub use pace::Pace;
pub use sink::Outputs;

use foxglove::messages::{FrameTransforms, JointStates, SceneUpdate};
use messages::{EnergyMsg, Joints, MomentumMsg, RobotDescription, Transforms};
use plume_core::{ArticulationId, Energy, Placement, Recorder, World};
use plume_scene::{Scene, SceneFormat};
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
/// Topic of the robot file (URDF scenes).
pub const TOPIC_ROBOT_DESCRIPTION: &str = "/robot_description";

/// The loopback address the live view listens on: never another interface.
pub const LIVE_HOST: &str = "127.0.0.1";

/// plume's version, as recorded in every trace.
pub const PLUME_VERSION: &str = env!("CARGO_PKG_VERSION");

/// A trace that could not be written.
#[derive(Debug, Error)]
pub enum TraceError {
    /// Creating or writing the file failed, or the trace is already finished.
    #[error("{path}: {source}")]
    Io {
        /// The trace file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The Foxglove SDK refused: the MCAP file could not be written or finished, or the
    /// live view could not listen.
    #[error("{path}: {source}")]
    Foxglove {
        /// The trace file, or the live view's address.
        path: String,
        /// The SDK's error.
        source: foxglove::FoxgloveError,
    },
    /// A live view was asked of a build without plume-trace's `live` feature.
    #[error("this build of plume has no live view (plume-trace's `live` feature)")]
    NoLive,
}

/// How many messages a trace holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraceSummary {
    /// Frames written: messages on `/joint_states` (and on each of `/energy`,
    /// `/momentum` and `/tf`).
    pub frames: u64,
    /// All messages, `/scene` (and `/robot_description`) included.
    pub messages: u64,
}

/// Writes one articulation's run into an MCAP file, a live view, or both. Finishes the
/// file when dropped.
#[derive(Debug)]
pub struct TraceWriter {
    sink: Sink,
    joints: Joints,
    transforms: Transforms,
    /// Per fixed frame: its placement in its parent's.
    fixed: Vec<Placement>,
    /// Reads the articulation written, from its first frame on: its description is
    /// read once (its structure never changes, and rebuilding it at every frame costs
    /// a parent search per link).
    recorder: Option<Recorder<World>>,
    /// The full tree's state at the frame being written (mimic joints as joints of
    /// their own), reused from frame to frame.
    full: FullState,
    /// Log time of the last frame written, to skip writing the same instant twice.
    last_time: Option<u64>,
    written: u64,
}

/// q, q̇, q̈, τ of the full tree, and each link's pose in its parent's frame.
#[derive(Debug, Default)]
struct FullState {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
    local_poses: Vec<Placement>,
}

impl TraceWriter {
    /// Create (or truncate) the trace at `path` for `scene`: writes the metadata, the
    /// schemas and channels, and the `/scene` shapes.
    pub fn create(path: impl AsRef<Path>, scene: &Scene) -> Result<Self, TraceError> {
        let outputs = Outputs {
            file: Some(path.as_ref().to_path_buf()),
            live_port: None,
        };
        Self::open(&outputs, scene)
    }

    /// Open a writer for `scene` on `outputs`: a file (as [`create`](Self::create)), a
    /// live view, or both, which then get the same messages.
    pub fn open(outputs: &Outputs, scene: &Scene) -> Result<Self, TraceError> {
        let mut sink = Sink::open(outputs)?;
        sink.write_metadata("plume", metadata(scene))?;
        for topic in Topic::ALL {
            let added = match topic {
                Topic::JointStates => sink.add_typed::<JointStates>(topic.name())?,
                Topic::Energy => {
                    sink.add_json(topic.name(), schemas::ENERGY, &schemas::energy())?
                }
                Topic::Tf => sink.add_typed::<FrameTransforms>(topic.name())?,
                Topic::Scene => sink.add_typed::<SceneUpdate>(topic.name())?,
                Topic::Momentum => {
                    sink.add_json(topic.name(), schemas::MOMENTUM, &schemas::momentum())?
                }
                Topic::RobotDescription => sink.add_json(
                    topic.name(),
                    schemas::ROBOT_DESCRIPTION,
                    &schemas::robot_description(),
                )?,
            };
            debug_assert_eq!(added, topic.channel(), "channels are added in Topic order");
        }
        let links = scene.links();
        let entities = links
            .iter()
            .zip(&scene.shapes)
            .map(|(l, s)| messages::entity(&l.name, s))
            .collect();
        let update = SceneUpdate {
            deletions: Vec::new(),
            entities,
        };
        sink.write_typed(Topic::Scene.channel(), 0, &update, true);
        if scene.format == SceneFormat::Urdf {
            let robot = RobotDescription::urdf(&scene.source);
            sink.write_json(Topic::RobotDescription.channel(), 0, &robot, true);
        }

        fn parent(p: &Option<String>) -> &str {
            p.as_deref().unwrap_or(WORLD_FRAME)
        }
        let link_pairs = links.iter().map(|l| (parent(&l.parent), l.name.as_str()));
        let fixed_pairs = scene
            .fixed_frames
            .iter()
            .map(|f| (parent(&f.parent), f.name.as_str()));
        Ok(TraceWriter {
            sink,
            joints: Joints::new(links, &scene.joint_names),
            transforms: Transforms::new(link_pairs.chain(fixed_pairs)),
            fixed: scene.fixed_frames.iter().map(|f| f.placement).collect(),
            recorder: None,
            full: FullState::default(),
            last_time: None,
            written: 0,
        })
    }

    /// The trace file's path (`None`: a live view only).
    pub fn path(&self) -> Option<&Path> {
        self.sink.path.as_deref()
    }

    /// The port the live view listens on at [`LIVE_HOST`] (`None`: no live view).
    pub fn live_port(&self) -> Option<u16> {
        self.sink.live_port()
    }

    /// Messages written so far.
    pub fn summary(&self) -> TraceSummary {
        TraceSummary {
            frames: self.written,
            messages: self.sink.messages,
        }
    }

    /// Write the articulation's current state at the world's current time: one message
    /// on each of `/joint_states`, `/energy`, `/momentum` and `/tf`. `acceleration` is
    /// whatever q̈ the world holds — call [`World::forward`] before the first frame. A
    /// second frame at the same instant is skipped. Returns the energy written, or
    /// `None` if skipped.
    ///
    /// # Panics
    /// If `id` is not the articulation of the writer's first frame, or not one of the
    /// scene's shape.
    pub fn write_frame(
        &mut self,
        world: &World,
        id: ArticulationId,
    ) -> Result<Option<Energy>, TraceError> {
        // A write that failed since the last frame (the SDK's writer only logs it).
        self.sink.check()?;
        let t = world.time();
        let log_time = messages::nanos(t);
        if self.last_time == Some(log_time) {
            return Ok(None);
        }
        let recorder = self
            .recorder
            .get_or_insert_with(|| Recorder::new(world, id));
        assert_eq!(recorder.id(), id, "a trace writes one articulation");
        recorder.record(world);
        let frame = recorder.frame();
        // Every joint, mimic joints included: the full tree at its full state (the
        // reduced one itself when nothing follows another).
        let (model, full) = (recorder.model(), &mut self.full);
        model.full_q_into(&frame.q, &mut full.q);
        model.full_v_into(&frame.qd, &mut full.qd);
        model.full_v_into(&frame.qdd, &mut full.qdd);
        model.full_tau_into(&frame.tau, &mut full.tau);
        // Each link's frame in its parent's: the joint transform at its q.
        full.local_poses.clear();
        full.local_poses
            .extend(recorder.full_model().links.iter().map(|l| {
                let (rotation, translation) = l.joint.transform(&full.q[l.q_range()]).pose();
                Placement {
                    rotation,
                    translation,
                }
            }));
        self.transforms.set(t, &full.local_poses, &self.fixed);
        let states = self.joints.set(t, &full.q, &full.qd, &full.qdd, &full.tau);
        let sink = &mut self.sink;
        sink.write_typed(Topic::JointStates.channel(), log_time, states, false);
        let energy = frame.energy;
        let energy_msg = EnergyMsg::new(t, &energy);
        sink.write_json(Topic::Energy.channel(), log_time, &energy_msg, false);
        let m = frame.momentum;
        let momentum = MomentumMsg::new(t, m.linear, m.angular);
        sink.write_json(Topic::Momentum.channel(), log_time, &momentum, false);
        sink.write_typed(Topic::Tf.channel(), log_time, &self.transforms.0, false);
        self.written += 1;
        self.last_time = Some(log_time);
        Ok(Some(energy))
    }

    /// Record how the run ended (metadata `plume.outcome`: `status`, e.g. `completed`,
    /// `diverged`, `interrupted`, and free-form `detail`). Only a file records it.
    pub fn record_outcome(&mut self, status: &str, detail: &str) -> Result<(), TraceError> {
        let mut m = BTreeMap::new();
        m.insert("status".to_owned(), status.to_owned());
        m.insert("detail".to_owned(), detail.to_owned());
        m.insert("frames".to_owned(), self.written.to_string());
        self.sink.write_metadata("plume.outcome", m)
    }

    /// Write the summary and footer and close the file; stop the live view.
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

/// The channels of a [`TraceWriter`], in the order they are added to its sink.
#[derive(Clone, Copy)]
enum Topic {
    JointStates,
    Energy,
    Tf,
    Scene,
    Momentum,
    RobotDescription,
}

impl Topic {
    const ALL: [Topic; 6] = [
        Topic::JointStates,
        Topic::Energy,
        Topic::Tf,
        Topic::Scene,
        Topic::Momentum,
        Topic::RobotDescription,
    ];

    fn name(self) -> &'static str {
        match self {
            Topic::JointStates => TOPIC_JOINT_STATES,
            Topic::Energy => TOPIC_ENERGY,
            Topic::Tf => TOPIC_TF,
            Topic::Scene => TOPIC_SCENE,
            Topic::Momentum => TOPIC_MOMENTUM,
            Topic::RobotDescription => TOPIC_ROBOT_DESCRIPTION,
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
