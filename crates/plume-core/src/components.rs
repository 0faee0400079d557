//! The components a link entity carries in the ECS.
//!
//! Every link has [`LinkName`], [`Body`], [`Joint`], [`ParentLink`], [`Member`] and
//! [`ChainSlot`]; a link whose joint moves (revolute, prismatic) also has
//! [`JointPosition`], [`JointVelocity`] and [`JointAcceleration`]. The rest are optional
//! and exist only where a scene uses them: [`JointForce`], [`JointDamping`],
//! [`JointSpring`], [`JointArmature`]. A world without damping stores no damping column
//! and runs no damping code.

use crate::ecs::Entity;
use glam::{DMat3, DVec3};

/// A link's name, unique within its articulation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LinkName(pub String);

/// A link's rigid body, in the link frame: mass, centre of mass, and the rotational
/// inertia about the centre of mass (a symmetric positive-definite matrix).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// Mass in kg, finite and > 0.
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: DVec3,
    /// Rotational inertia about the centre of mass, in the link frame's axes.
    pub inertia: DMat3,
}

impl Body {
    /// A body from mass, centre of mass and inertia matrix about the com.
    pub fn new(mass: f64, com: DVec3, inertia: DMat3) -> Self {
        Self { mass, com, inertia }
    }

    /// A body whose inertia is given as URDF entries `[ixx, iyy, izz, ixy, ixz, iyz]`,
    /// i.e. the matrix `[[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]`.
    pub fn from_entries(mass: f64, com: DVec3, i: [f64; 6]) -> Self {
        let [ixx, iyy, izz, ixy, ixz, iyz] = i;
        let inertia = DMat3::from_cols(
            DVec3::new(ixx, ixy, ixz),
            DVec3::new(ixy, iyy, iyz),
            DVec3::new(ixz, iyz, izz),
        );
        Self { mass, com, inertia }
    }
}

/// The link this link hangs from; `None` for a root hanging from the fixed world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParentLink(pub Option<Entity>);

/// Identifies an articulation within its [`crate::World`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ArticulationId(pub(crate) u32);

impl ArticulationId {
    /// The articulation's index, in the order they were added.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The articulation a link belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Member(pub ArticulationId);

/// Joint position q (rad for revolute, m for prismatic).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointPosition(pub f64);

/// Joint velocity q̇.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointVelocity(pub f64);

/// Joint acceleration q̈ from the last forward-dynamics evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointAcceleration(pub f64);

/// Applied joint force τ (N·m for revolute, N for prismatic).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointForce(pub f64);

/// Viscous joint damping c ≥ 0: adds `−c·q̇` to the joint force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointDamping(pub f64);

/// A linear joint spring: adds `−stiffness·(q − rest)` to the joint force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointSpring {
    /// Stiffness k ≥ 0.
    pub stiffness: f64,
    /// Rest position.
    pub rest: f64,
}

/// Armature (reflected rotor inertia) ≥ 0 added to the joint's diagonal of M.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointArmature(pub f64);

/// Where a link's row lives in the flattened chain buffers (written by the world each
/// time it rebuilds the chain groups; stale after any structural change until then).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChainSlot {
    /// Index of the chain group.
    pub group: u32,
    /// Row within the group's per-link arrays.
    pub slot: u32,
}
