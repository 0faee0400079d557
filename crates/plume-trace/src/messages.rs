//! The JSON body of each message, built from a read-only look at the world.
//!
//! The per-frame messages are plain `Serialize` structs written straight into a reused
//! buffer: building `serde_json::Value` trees instead cost most of a 64-link frame in
//! allocations. The one-off `/scene` message is built as a `Value`.

use glam::{DMat3, DQuat, DVec3};
use plume_core::reference::Energy;
use plume_core::Placement;
use plume_scene::{Shape, ShapeKind};
use serde::Serialize;
use serde_json::{json, Value};

/// The frame every root link hangs from.
pub const WORLD_FRAME: &str = "world";

/// Simulated seconds as MCAP nanoseconds (the trace's log time).
pub fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// Foxglove's `time`.
#[derive(Clone, Copy, Serialize)]
pub struct Stamp {
    sec: u64,
    nsec: u64,
}

impl Stamp {
    /// Simulated seconds as `{sec, nsec}`.
    pub fn at(t: f64) -> Self {
        let ns = nanos(t);
        Stamp {
            sec: ns / 1_000_000_000,
            nsec: ns % 1_000_000_000,
        }
    }
}

/// Foxglove's `Vector3`.
#[derive(Clone, Copy, Serialize)]
pub struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

impl From<DVec3> for Vector3 {
    fn from(v: DVec3) -> Self {
        Vector3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

/// Foxglove's `Quaternion`.
#[derive(Clone, Copy, Serialize)]
pub struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl From<&DMat3> for Quaternion {
    fn from(r: &DMat3) -> Self {
        let q = DQuat::from_mat3(r).normalize();
        Quaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        }
    }
}

/// One `plume.JointState`.
#[derive(Serialize)]
pub struct JointState<'a> {
    /// Simulated time, s.
    pub t: f64,
    /// Names of the velocity coordinates (of `velocity`, `acceleration`, `effort`):
    /// the joint names of 1-dof joints, `joint.vx` … `joint.wz` for multi-dof ones.
    pub name: &'a [String],
    /// Names of the configuration coordinates (of `position`), written only when they
    /// differ from `name` (a spherical or free joint: `joint.x` … `joint.qw`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_name: Option<&'a [String]>,
    /// q.
    pub position: &'a [f64],
    /// q̇.
    pub velocity: &'a [f64],
    /// q̈.
    pub acceleration: &'a [f64],
    /// τ.
    pub effort: &'a [f64],
}

/// One `plume.Energy`.
#[derive(Serialize)]
pub struct EnergyMsg {
    t: f64,
    kinetic: f64,
    potential: f64,
    total: f64,
}

impl EnergyMsg {
    /// The energy `e` at time `t`.
    pub fn new(t: f64, e: &Energy) -> Self {
        EnergyMsg {
            t,
            kinetic: e.kinetic,
            potential: e.potential,
            total: e.total(),
        }
    }
}

/// One `plume.Momentum`.
#[derive(Serialize)]
pub struct MomentumMsg {
    t: f64,
    linear: Vector3,
    angular: Vector3,
}

impl MomentumMsg {
    /// The momentum (`linear`, `angular` about the world origin, world coordinates) at
    /// time `t`.
    pub fn new(t: f64, linear: DVec3, angular: DVec3) -> Self {
        MomentumMsg {
            t,
            linear: linear.into(),
            angular: angular.into(),
        }
    }
}

/// One `foxglove.FrameTransform`: a child frame placed in its parent's.
#[derive(Serialize)]
pub struct FrameTransform<'a> {
    timestamp: Stamp,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: Vector3,
    rotation: Quaternion,
}

impl<'a> FrameTransform<'a> {
    /// `child`'s frame placed at `p` in `parent`'s, at time `t`.
    pub fn new(t: f64, parent: &'a str, child: &'a str, p: &Placement) -> Self {
        FrameTransform {
            timestamp: Stamp::at(t),
            parent_frame_id: parent,
            child_frame_id: child,
            translation: p.translation.into(),
            rotation: (&p.rotation).into(),
        }
    }
}

/// One `foxglove.FrameTransforms`.
#[derive(Serialize)]
pub struct FrameTransforms<'a> {
    /// Every frame's transform.
    pub transforms: &'a [FrameTransform<'a>],
}

fn pose(p: &Placement) -> Value {
    json!({ "position": Vector3::from(p.translation), "orientation": Quaternion::from(&p.rotation) })
}

fn color(c: &[f64; 4]) -> Value {
    json!({ "r": c[0], "g": c[1], "b": c[2], "a": c[3] })
}

/// One `foxglove.SceneEntity` drawing `shape` in the frame of link `frame`. A capsule is
/// a cylinder and two spheres (Foxglove has no capsule primitive).
pub fn entity(frame: &str, shape: &Shape) -> Value {
    let (mut cubes, mut spheres, mut cylinders) = (Vec::new(), Vec::new(), Vec::new());
    let rgba = color(&shape.color);
    match shape.kind {
        ShapeKind::Box { size } => {
            cubes.push(
                json!({ "pose": pose(&shape.pose), "size": Vector3::from(size), "color": rgba }),
            );
        }
        ShapeKind::Capsule { radius, length } => {
            let d = 2.0 * radius;
            let axis = shape.pose.rotation.z_axis;
            for end in [-0.5, 0.5] {
                let centre = Placement {
                    translation: shape.pose.translation + axis * (end * length),
                    ..shape.pose
                };
                let size = Vector3::from(DVec3::splat(d));
                spheres.push(json!({ "pose": pose(&centre), "size": size, "color": rgba }));
            }
            if length > 0.0 {
                cylinders.push(json!({
                    "pose": pose(&shape.pose),
                    "size": Vector3::from(DVec3::new(d, d, length)),
                    "bottom_scale": 1.0,
                    "top_scale": 1.0,
                    "color": rgba,
                }));
            }
        }
    }
    json!({
        "timestamp": Stamp::at(0.0),
        "frame_id": frame,
        "id": frame,
        "lifetime": { "sec": 0, "nsec": 0 },
        "frame_locked": true,
        "metadata": [],
        "arrows": [],
        "cubes": cubes,
        "spheres": spheres,
        "cylinders": cylinders,
        "lines": [],
        "triangles": [],
        "texts": [],
        "models": [],
    })
}
