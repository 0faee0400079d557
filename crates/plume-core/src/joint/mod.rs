//! Joint models: for each kind of joint, its transform as a function of `q` and its
//! motion subspace `S`.
//!
//! A joint sits at a frame J, fixed in the parent link (its [`Placement`]). URDF
//! semantics: a revolute child frame is `J·Rot(axis, q)`, a prismatic one
//! `J·Trans(q·axis)`; at `q = 0` the child link frame equals J.
//!
//! Two forms live here. The *general* form ([`Joint::transform`],
//! [`Joint::motion_subspace`]) works for any axis and serves the reference algorithms.
//! The *z-aligned* form (`z_aligned`, internal) serves the fast passes: the chain
//! builder re-bases every link frame so that its joint axis is +z, which makes `S` a
//! unit column, the joint rotation a 12-multiply product and `D = Sᵀ·Iᴬ·S` a single
//! entry.

pub(crate) mod z_aligned;

use crate::spatial::{Motion, Transform};
use glam::{DMat3, DVec3};

/// The kind of a link's inboard joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// One rotational degree of freedom about the axis.
    Revolute,
    /// One translational degree of freedom along the axis.
    Prismatic,
    /// No degree of freedom: the link is welded to its parent.
    Fixed,
}

impl JointKind {
    /// Degrees of freedom of this kind (0 or 1).
    #[inline]
    pub fn dof(self) -> usize {
        match self {
            JointKind::Fixed => 0,
            _ => 1,
        }
    }

    /// The lowercase name used in scene files and messages.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
}

/// A rigid placement of one frame in another: the child frame's axes as the columns of
/// `rotation`, its origin at `translation` (both in the parent frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Rotation whose columns are the placed frame's axes in the outer frame.
    pub rotation: DMat3,
    /// Origin of the placed frame in the outer frame.
    pub translation: DVec3,
}

impl Default for Placement {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Placement {
    /// The identity placement.
    pub const IDENTITY: Self = Self {
        rotation: DMat3::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// URDF's `<origin xyz rpy>`: rpy are fixed-axis roll (X), pitch (Y), yaw (Z), so
    /// `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn from_xyz_rpy(xyz: DVec3, rpy: DVec3) -> Self {
        let rotation = DMat3::from_rotation_z(rpy.z)
            * DMat3::from_rotation_y(rpy.y)
            * DMat3::from_rotation_x(rpy.x);
        Self {
            rotation,
            translation: xyz,
        }
    }

    /// The Plücker transform from the outer frame into the placed frame.
    #[inline]
    pub fn to_transform(&self) -> Transform {
        Transform::from_pose(self.rotation, self.translation)
    }
}

/// A link's inboard joint: kind, axis (in the joint frame J) and the placement of J in
/// the parent link's frame (the world frame for a root link).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    /// Revolute, prismatic or fixed.
    pub kind: JointKind,
    /// Unit axis in the joint frame (ignored for fixed joints).
    pub axis: DVec3,
    /// Placement of the joint frame J in the parent link frame.
    pub origin: Placement,
}

impl Joint {
    /// A revolute joint about `axis` at the parent's origin (set the placement with
    /// [`Joint::at`]). The axis is normalised when the articulation is built.
    pub fn revolute(axis: DVec3) -> Self {
        Self {
            kind: JointKind::Revolute,
            axis,
            origin: Placement::IDENTITY,
        }
    }

    /// A prismatic joint along `axis`.
    pub fn prismatic(axis: DVec3) -> Self {
        Self {
            kind: JointKind::Prismatic,
            axis,
            origin: Placement::IDENTITY,
        }
    }

    /// A fixed joint (no degree of freedom).
    pub fn fixed() -> Self {
        Self {
            kind: JointKind::Fixed,
            axis: DVec3::Z,
            origin: Placement::IDENTITY,
        }
    }

    /// The same joint with its frame J at `xyz` (parent frame), rotated by URDF `rpy`.
    #[must_use]
    pub fn at(mut self, xyz: DVec3, rpy: DVec3) -> Self {
        self.origin = Placement::from_xyz_rpy(xyz, rpy);
        self
    }

    /// General form: the transform from the parent link frame to the child link frame
    /// at joint position `q`.
    pub fn transform(&self, q: f64) -> Transform {
        let (rotation, translation) = match self.kind {
            JointKind::Revolute => (
                self.origin.rotation * DMat3::from_axis_angle(self.axis, q),
                self.origin.translation,
            ),
            JointKind::Prismatic => (
                self.origin.rotation,
                self.origin.translation + self.origin.rotation * (self.axis * q),
            ),
            JointKind::Fixed => (self.origin.rotation, self.origin.translation),
        };
        Transform::from_pose(rotation, translation)
    }

    /// General form: the motion subspace `S` in the child link frame (zero for fixed).
    pub fn motion_subspace(&self) -> Motion {
        match self.kind {
            JointKind::Revolute => Motion::new(self.axis.into(), DVec3::ZERO.into()),
            JointKind::Prismatic => Motion::new(DVec3::ZERO.into(), self.axis.into()),
            JointKind::Fixed => Motion::ZERO,
        }
    }
}
