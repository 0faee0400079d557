//! The body of each message: the Foxglove SDK's typed messages for what Foxglove's
//! panels draw (`/tf`, `/scene`, `/joint_states`), plume's own JSON for what only plume
//! has (`/energy`, `/momentum`), and the robot file (`/robot_description`).
//!
//! The per-frame messages ([`Transforms`], [`Joints`]) are built once with their names
//! and only have their numbers overwritten at each frame, so a frame allocates nothing.

use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, Duration, FrameTransform, FrameTransforms, JointState,
    JointStates, Pose, Quaternion, SceneEntity, SpherePrimitive, Timestamp, Vector3,
};
use glam::{DMat3, DQuat, DVec3};
use plume_core::reference::Energy;
use plume_core::{JointKind, LinkSpec, Placement};
use plume_scene::{Shape, ShapeKind};
use serde::Serialize;

/// The frame every root link hangs from.
pub const WORLD_FRAME: &str = "world";

/// Simulated seconds as MCAP nanoseconds (the trace's log time).
pub fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// Simulated seconds as Foxglove's `time` (saturating past ~136 years).
pub fn stamp(t: f64) -> Timestamp {
    let ns = nanos(t);
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}

fn vector(v: DVec3) -> Vector3 {
    Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn quaternion(r: &DMat3) -> Quaternion {
    let q = DQuat::from_mat3(r).normalize();
    Quaternion {
        x: q.x,
        y: q.y,
        z: q.z,
        w: q.w,
    }
}

fn pose(p: &Placement) -> Pose {
    Pose {
        position: Some(vector(p.translation)),
        orientation: Some(quaternion(&p.rotation)),
    }
}

/// One `foxglove.FrameTransforms` per frame: every (parent, child) pair fixed at
/// creation, their placements written in place.
#[derive(Debug)]
pub struct Transforms(pub FrameTransforms);

impl Transforms {
    /// One transform per `(parent, child)` frame pair, in order.
    pub fn new<'a>(pairs: impl IntoIterator<Item = (&'a str, &'a str)>) -> Self {
        let transforms = pairs
            .into_iter()
            .map(|(parent, child)| FrameTransform {
                timestamp: Some(stamp(0.0)),
                parent_frame_id: parent.to_owned(),
                child_frame_id: child.to_owned(),
                translation: Some(vector(DVec3::ZERO)),
                rotation: Some(quaternion(&DMat3::IDENTITY)),
            })
            .collect();
        Transforms(FrameTransforms { transforms })
    }

    /// Place every child frame at time `t`, in pair order: the first ones at `head`,
    /// the rest at `tail`.
    ///
    /// # Panics
    /// If `head` and `tail` do not hold one placement per pair between them.
    pub fn set(&mut self, t: f64, head: &[Placement], tail: &[Placement]) {
        let n = self.0.transforms.len();
        assert_eq!(head.len() + tail.len(), n, "one pose per frame");
        let timestamp = Some(stamp(t));
        for (f, p) in self.0.transforms.iter_mut().zip(head.iter().chain(tail)) {
            f.timestamp = timestamp;
            f.translation = Some(vector(p.translation));
            f.rotation = Some(quaternion(&p.rotation));
        }
    }
}

/// One `foxglove.JointStates` per frame. A 1-dof joint is one entry with all four
/// numbers. A ball or free joint, whose configuration and velocity coordinates differ
/// in number, is one position-only entry per configuration coordinate
/// (`joint.x joint.y joint.z joint.qx joint.qy joint.qz joint.qw`, a free joint's
/// translation first), then one entry per velocity coordinate (`joint.vx … joint.wz`)
/// with velocity, acceleration and effort and no position.
#[derive(Debug)]
pub struct Joints {
    message: JointStates,
    /// Per entry: index into q, and into q̇ (q̈, τ).
    slots: Vec<(Option<usize>, Option<usize>)>,
}

impl Joints {
    /// The entries of every moving joint of `links`, named from `names` (per link).
    pub fn new(links: &[LinkSpec], names: &[String]) -> Self {
        let (mut joints, mut slots) = (Vec::new(), Vec::new());
        let (mut iq, mut iv) = (0, 0);
        let mut push = |name: String, q: Option<usize>, v: Option<usize>| {
            joints.push(JointState {
                name,
                position: q.map(|_| 0.0),
                velocity: v.map(|_| 0.0),
                acceleration: v.map(|_| 0.0),
                effort: v.map(|_| 0.0),
            });
            slots.push((q, v));
        };
        for (l, n) in links.iter().zip(names) {
            let kind = l.joint.kind;
            if kind == JointKind::Fixed {
                continue;
            }
            if !kind.is_multi() {
                push(n.clone(), Some(iq), Some(iv));
                (iq, iv) = (iq + 1, iv + 1);
                continue;
            }
            let configuration: &[&str] = if kind == JointKind::Free {
                &["x", "y", "z", "qx", "qy", "qz", "qw"]
            } else {
                &["qx", "qy", "qz", "qw"]
            };
            for s in configuration {
                push(format!("{n}.{s}"), Some(iq), None);
                iq += 1;
            }
            for s in kind.dof_suffixes() {
                push(format!("{n}.{s}"), None, Some(iv));
                iv += 1;
            }
        }
        Joints {
            message: JointStates {
                timestamp: Some(stamp(0.0)),
                joints,
            },
            slots,
        }
    }

    /// The message at time `t` for the state (q, q̇, q̈, τ) of the full tree.
    pub fn set(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]) -> &JointStates {
        self.message.timestamp = Some(stamp(t));
        for (j, &(iq, iv)) in self.message.joints.iter_mut().zip(&self.slots) {
            if let Some(i) = iq {
                j.position = Some(q[i]);
            }
            if let Some(i) = iv {
                (j.velocity, j.acceleration, j.effort) = (Some(qd[i]), Some(qdd[i]), Some(tau[i]));
            }
        }
        &self.message
    }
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

/// plume's JSON `Vector3` (`x`, `y`, `z`).
#[derive(Clone, Copy, Serialize)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

impl From<DVec3> for Xyz {
    fn from(v: DVec3) -> Self {
        Xyz {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

/// One `plume.Momentum`.
#[derive(Serialize)]
pub struct MomentumMsg {
    t: f64,
    linear: Xyz,
    angular: Xyz,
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

/// One `foxglove.RobotDescription` (JSON): the robot file itself, for a URDF scene.
#[derive(Serialize)]
pub struct RobotDescription {
    url: String,
    /// The file's bytes, base64 (JSON's encoding of protobuf `bytes`).
    data: String,
    format: &'static str,
}

impl RobotDescription {
    /// The URDF text `urdf`.
    pub fn urdf(urdf: &str) -> Self {
        use base64::Engine;
        RobotDescription {
            url: String::new(),
            data: base64::engine::general_purpose::STANDARD.encode(urdf),
            format: "urdf",
        }
    }
}

fn color(c: &[f64; 4]) -> Color {
    Color {
        r: c[0],
        g: c[1],
        b: c[2],
        a: c[3],
    }
}

/// One `foxglove.SceneEntity` drawing `shape` in the frame of link `frame`. A capsule is
/// a cylinder and two spheres (Foxglove has no capsule primitive).
pub fn entity(frame: &str, shape: &Shape) -> SceneEntity {
    let mut e = SceneEntity {
        timestamp: Some(stamp(0.0)),
        frame_id: frame.to_owned(),
        id: frame.to_owned(),
        lifetime: Some(Duration::new(0, 0)),
        frame_locked: true,
        ..Default::default()
    };
    let rgba = Some(color(&shape.color));
    match shape.kind {
        ShapeKind::Box { size } => e.cubes.push(CubePrimitive {
            pose: Some(pose(&shape.pose)),
            size: Some(vector(size)),
            color: rgba,
        }),
        ShapeKind::Capsule { radius, length } => {
            let d = 2.0 * radius;
            let axis = shape.pose.rotation.z_axis;
            for end in [-0.5, 0.5] {
                let centre = Placement {
                    translation: shape.pose.translation + axis * (end * length),
                    ..shape.pose
                };
                e.spheres.push(SpherePrimitive {
                    pose: Some(pose(&centre)),
                    size: Some(vector(DVec3::splat(d))),
                    color: rgba,
                });
            }
            if length > 0.0 {
                e.cylinders.push(CylinderPrimitive {
                    pose: Some(pose(&shape.pose)),
                    size: Some(vector(DVec3::new(d, d, length))),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: rgba,
                });
            }
        }
    }
    e
}
