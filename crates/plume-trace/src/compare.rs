//! Several engines' runs of one scene in one trace, so that Foxglove overlays them
//! ([`CompareTraceWriter`]).
//!
//! [`TraceWriter`](crate::TraceWriter) reads a plume world as it steps; a comparison has
//! finished runs instead — per engine, a list of states that may come from an engine
//! other than plume — so this writer takes each state as a [`Frame`], whichever engine
//! recorded it, and never sees a world.

use crate::messages::{self, EnergyMsg, Joints, Transforms};
use crate::sink::{ChannelIndex, Outputs, Sink};
use crate::{
    metadata, schemas, TraceError, TraceSummary, TOPIC_ENERGY, TOPIC_JOINT_STATES, TOPIC_SCENE,
    TOPIC_TF, WORLD_FRAME,
};
use foxglove::messages::{FrameTransforms, JointStates, SceneUpdate};
use plume_core::{Frame, Placement};
use plume_scene::Scene;
use std::collections::BTreeMap;
use std::path::Path;

/// One engine of a [`CompareTraceWriter`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlay<'a> {
    /// The engine's name: the first part of its topics and frame ids (`plume`,
    /// `rapier`; `/` is the separator, so it should not contain one).
    pub name: &'a str,
    /// RGBA, each in [0, 1], of all its link shapes (replacing the scene's colours, so
    /// that the engines can be told apart).
    pub color: [f64; 4],
}

/// One engine's channels and frame ids.
#[derive(Debug)]
struct Engine {
    name: String,
    joint_states: ChannelIndex,
    energy: ChannelIndex,
    tf: ChannelIndex,
    /// `world` → `<engine>/<link>` per link, then `world` → `<engine>/<frame>` per
    /// fixed frame.
    transforms: Transforms,
    links: usize,
    /// Log time of the last state written, to skip writing the same instant twice.
    last_time: Option<u64>,
    written: u64,
}

/// Writes several engines' runs of one scene into one MCAP file. Finishes the file
/// when dropped.
///
/// Each engine ([`Overlay`]) gets its own copy of the per-frame topics under its name,
/// and its own copy of the articulation in the 3D panel:
/// - `/<engine>/joint_states`, `/<engine>/energy`, `/<engine>/tf`: the messages and
///   schemas of a [`TraceWriter`](crate::TraceWriter) trace. The link poses are world
///   poses, so every link's frame `<engine>/<link>` (and every fixed frame
///   `<engine>/<frame>`) hangs from `world` directly: the engines' frames never mix,
///   and both articulations show in one panel.
/// - `/scene`: each link's shape once per engine, on that engine's frames, in that
///   engine's colour.
/// - metadata `plume`: the record of a `TraceWriter` trace plus `engines` (the names,
///   comma-separated) and whatever the caller adds; `plume.outcome` from
///   [`record_outcome`](Self::record_outcome).
#[derive(Debug)]
pub struct CompareTraceWriter {
    sink: Sink,
    engines: Vec<Engine>,
    /// The `joint_states` message, shared by the engines (same joints).
    joints: Joints,
    /// Per fixed frame: the link it is welded to (`None`: the world) and its placement
    /// there.
    fixed: Vec<(Option<usize>, Placement)>,
    /// The fixed frames' world poses at the state being written, reused.
    fixed_poses: Vec<Placement>,
}

impl CompareTraceWriter {
    /// Create (or truncate) the trace at `path` for `scene` run by `engines`: writes
    /// the metadata (`plume run`'s record, `engines`, and `extra_metadata` on top), the
    /// schemas and channels, and the `/scene` shapes of every engine.
    pub fn create(
        path: impl AsRef<Path>,
        scene: &Scene,
        engines: &[Overlay<'_>],
        extra_metadata: &[(&str, String)],
    ) -> Result<Self, TraceError> {
        let outputs = Outputs {
            file: Some(path.as_ref().to_path_buf()),
            live_port: None,
        };
        let mut sink = Sink::open(&outputs)?;
        let mut record = metadata(scene);
        let names: Vec<&str> = engines.iter().map(|e| e.name).collect();
        record.insert("engines".to_owned(), names.join(","));
        for (k, v) in extra_metadata {
            record.insert((*k).to_owned(), v.clone());
        }
        sink.write_metadata("plume", record)?;

        let links = scene.links();
        let mut added = Vec::with_capacity(engines.len());
        for e in engines {
            let topic = |t: &str| format!("/{}{t}", e.name);
            let joint_states = sink.add_typed::<JointStates>(&topic(TOPIC_JOINT_STATES))?;
            let energy =
                sink.add_json(&topic(TOPIC_ENERGY), schemas::ENERGY, &schemas::energy())?;
            let tf = sink.add_typed::<FrameTransforms>(&topic(TOPIC_TF))?;
            let frame = |n: &str| format!("{}/{n}", e.name);
            let frames: Vec<String> = links
                .iter()
                .map(|l| frame(&l.name))
                .chain(scene.fixed_frames.iter().map(|f| frame(&f.name)))
                .collect();
            added.push(Engine {
                name: e.name.to_owned(),
                joint_states,
                energy,
                tf,
                transforms: Transforms::new(frames.iter().map(|f| (WORLD_FRAME, f.as_str()))),
                links: links.len(),
                last_time: None,
                written: 0,
            });
        }
        let scene_channel = sink.add_typed::<SceneUpdate>(TOPIC_SCENE)?;
        let entities = engines
            .iter()
            .zip(&added)
            .flat_map(|(e, engine)| {
                let frames = &engine.transforms.0.transforms[..engine.links];
                frames.iter().zip(&scene.shapes).map(|(f, s)| {
                    let shape = plume_scene::Shape {
                        color: e.color,
                        ..*s
                    };
                    messages::entity(&f.child_frame_id, &shape)
                })
            })
            .collect();
        let update = SceneUpdate {
            deletions: Vec::new(),
            entities,
        };
        sink.write_typed(scene_channel, 0, &update, true);

        let link_index = |name: &str| links.iter().position(|l| l.name == name);
        Ok(CompareTraceWriter {
            sink,
            engines: added,
            joints: Joints::new(links, &scene.joint_names),
            fixed: scene
                .fixed_frames
                .iter()
                .map(|f| (f.parent.as_deref().and_then(link_index), f.placement))
                .collect(),
            fixed_poses: Vec::with_capacity(scene.fixed_frames.len()),
        })
    }

    /// The trace file's path.
    pub fn path(&self) -> &Path {
        self.sink
            .path
            .as_deref()
            .expect("a comparison is written to a file")
    }

    /// Messages written so far; `frames` counts every engine's.
    pub fn summary(&self) -> TraceSummary {
        TraceSummary {
            frames: self.engines.iter().map(|e| e.written).sum(),
            messages: self.sink.messages,
        }
    }

    /// States written so far for the `engine`-th overlay given to
    /// [`create`](Self::create).
    ///
    /// # Panics
    /// If there is no such engine.
    pub fn frames(&self, engine: usize) -> u64 {
        self.engines[engine].written
    }

    /// Write one state of the `engine`-th overlay given to [`create`](Self::create):
    /// one message on each of its `joint_states`, `energy` and `tf` topics. A second
    /// state of the same engine at the same instant is skipped; returns whether it was
    /// written.
    ///
    /// # Panics
    /// If there is no such engine, or `state.link_poses` does not hold one pose per
    /// link of the scene, in the order of [`Scene::links`].
    pub fn write_state(&mut self, engine: usize, state: &Frame) -> Result<bool, TraceError> {
        self.sink.check()?;
        let e = &mut self.engines[engine];
        assert_eq!(state.link_poses.len(), e.links, "one pose per link");
        let (t, log_time) = (state.t, messages::nanos(state.t));
        if e.last_time == Some(log_time) {
            return Ok(false);
        }
        self.fixed_poses.clear();
        let fixed_poses = self.fixed.iter().map(|&(link, p)| match link {
            None => p,
            Some(i) => {
                let l = &state.link_poses[i];
                Placement {
                    rotation: l.rotation * p.rotation,
                    translation: l.translation + l.rotation * p.translation,
                }
            }
        });
        self.fixed_poses.extend(fixed_poses);
        e.transforms.set(t, &state.link_poses, &self.fixed_poses);
        let joint_states = self
            .joints
            .set(t, &state.q, &state.qd, &state.qdd, &state.tau);
        let sink = &mut self.sink;
        sink.write_typed(e.joint_states, log_time, joint_states, false);
        let energy = EnergyMsg::new(t, &state.energy);
        sink.write_json(e.energy, log_time, &energy, false);
        sink.write_typed(e.tf, log_time, &e.transforms.0, false);
        let e = &mut self.engines[engine];
        e.written += 1;
        e.last_time = Some(log_time);
        Ok(true)
    }

    /// Record how the comparison ended (metadata `plume.outcome`: `status`, free-form
    /// `detail`, and `frames.<engine>` for each engine).
    pub fn record_outcome(&mut self, status: &str, detail: &str) -> Result<(), TraceError> {
        let mut m = BTreeMap::new();
        m.insert("status".to_owned(), status.to_owned());
        m.insert("detail".to_owned(), detail.to_owned());
        for e in &self.engines {
            m.insert(format!("frames.{}", e.name), e.written.to_string());
        }
        self.sink.write_metadata("plume.outcome", m)
    }

    /// Write the summary and footer and close the file.
    pub fn finish(mut self) -> Result<TraceSummary, TraceError> {
        self.sink.close()?;
        Ok(self.summary())
    }
}

impl Drop for CompareTraceWriter {
    /// Finish the file so that an early exit still leaves a valid trace.
    fn drop(&mut self) {
        let _ = self.sink.close();
    }
}
