//! Joint models: for each kind of joint, its transform as a function of `q` and its
//! motion subspace `S`.
//!
//! A joint sits at a frame J, fixed in the parent link (its [`Placement`]). URDF
//! semantics: a revolute child frame is `J·Rot(axis, q)`, a prismatic one
//! `J·Trans(q·axis)`; at `q = 0` the child link frame equals J.
//!
//! Multi-dof joints follow Pinocchio's `JointModelSpherical` and
//! `JointModelFreeFlyer`, so that states move between the two unchanged:
//! - `spherical`: `q = [qx, qy, qz, qw]`, a unit quaternion (x, y, z, w order); the
//!   child frame is `J·Rot(q)`; `q̇ = ω`, the child's angular velocity relative to its
//!   parent in the child frame (3 dof).
//! - `free`: `q = [x, y, z, qx, qy, qz, qw]`, the child origin in J and its
//!   orientation; `q̇ = [vx, vy, vz, ωx, ωy, ωz]`, the child's velocity relative to its
//!   parent in the child frame, linear first (6 dof).
//!
//! So `q` has [`JointKind::nq`] entries and `q̇`, `q̈`, `τ` have [`JointKind::nv`];
//! configurations are advanced with [`lie::integrate`] (`q ⊕ δ`), never by adding.
//!
//! Two forms live here. The *general* form ([`Joint::transform`],
//! [`Joint::motion_subspace`]) works for any axis and serves the reference algorithms.
//! The *z-aligned* form (`z_aligned`, internal) serves the fast passes: the chain
//! builder re-bases every link frame so that its joint axis is +z, which makes `S` a
//! unit column, the joint rotation a 12-multiply product and `D = Sᵀ·Iᴬ·S` a single
//! entry.

pub mod lie;
pub(crate) mod multi;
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
    /// A ball joint: three rotational degrees of freedom (q is a unit quaternion).
    Spherical,
    /// A free (floating) joint: six degrees of freedom (q is a position and a unit
    /// quaternion).
    Free,
}

impl JointKind {
    /// Degrees of freedom of this kind: the length of its q̇, q̈ and τ (0, 1, 3 or 6).
    #[inline]
    pub fn nv(self) -> usize {
        match self {
            JointKind::Fixed => 0,
            JointKind::Revolute | JointKind::Prismatic => 1,
            JointKind::Spherical => 3,
            JointKind::Free => 6,
        }
    }

    /// The length of this kind's configuration q (0, 1, 4 or 7).
    #[inline]
    pub fn nq(self) -> usize {
        match self {
            JointKind::Spherical => 4,
            JointKind::Free => 7,
            kind => kind.nv(),
        }
    }

    /// Degrees of freedom ([`JointKind::nv`]).
    #[inline]
    pub fn dof(self) -> usize {
        self.nv()
    }

    /// More than one degree of freedom (spherical, free).
    #[inline]
    pub fn is_multi(self) -> bool {
        self.nv() > 1
    }

    /// The joint's neutral configuration: zeros, with the quaternion at identity.
    pub fn neutral(self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq()];
        if self.is_multi() {
            q[self.nq() - 1] = 1.0;
        }
        q
    }

    /// The names of the velocity coordinates, appended to the link's name with a dot
    /// (`pelvis.vx`); empty for 1-dof joints (the coordinate is the joint itself).
    pub fn dof_suffixes(self) -> &'static [&'static str] {
        match self {
            JointKind::Spherical => &["wx", "wy", "wz"],
            JointKind::Free => &["vx", "vy", "vz", "wx", "wy", "wz"],
            _ => &[],
        }
    }

    /// The lowercase name used in scene files and messages.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
            JointKind::Spherical => "spherical",
            JointKind::Free => "free",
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
    /// Revolute, prismatic, fixed, spherical or free.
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

    /// A ball joint (3 dof) at the parent's origin.
    pub fn spherical() -> Self {
        Self {
            kind: JointKind::Spherical,
            axis: DVec3::Z,
            origin: Placement::IDENTITY,
        }
    }

    /// A free joint (6 dof): the child moves freely relative to the joint frame.
    pub fn free() -> Self {
        Self {
            kind: JointKind::Free,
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
    /// at joint configuration `q` ([`JointKind::nq`] entries, unit quaternions).
    pub fn transform(&self, q: &[f64]) -> Transform {
        let o = &self.origin;
        let (rotation, translation) = match self.kind {
            JointKind::Revolute => (
                o.rotation * DMat3::from_axis_angle(self.axis, q[0]),
                o.translation,
            ),
            JointKind::Prismatic => (o.rotation, o.translation + o.rotation * (self.axis * q[0])),
            JointKind::Fixed => (o.rotation, o.translation),
            JointKind::Spherical => (o.rotation * lie::rotation(&q[..4]), o.translation),
            JointKind::Free => (
                o.rotation * lie::rotation(&q[3..7]),
                o.translation + o.rotation * DVec3::new(q[0], q[1], q[2]),
            ),
        };
        Transform::from_pose(rotation, translation)
    }

    /// General form: the motion subspace `S` in the child link frame, one column per
    /// degree of freedom (none for fixed).
    pub fn motion_subspace(&self) -> Vec<Motion> {
        let unit =
            |i: usize| DVec3::from_array(std::array::from_fn(|k| f64::from(u8::from(k == i))));
        let angular = |i| Motion::new(unit(i).into(), DVec3::ZERO.into());
        let linear = |i| Motion::new(DVec3::ZERO.into(), unit(i).into());
        match self.kind {
            JointKind::Revolute => vec![Motion::new(self.axis.into(), DVec3::ZERO.into())],
            JointKind::Prismatic => vec![Motion::new(DVec3::ZERO.into(), self.axis.into())],
            JointKind::Fixed => Vec::new(),
            JointKind::Spherical => (0..3).map(angular).collect(),
            JointKind::Free => (0..3).map(linear).chain((0..3).map(angular)).collect(),
        }
    }

    /// `S·q̇` without building `S`: the child link's velocity relative to its parent at
    /// joint velocities `qd` ([`JointKind::nv`] entries), in the child link frame, as
    /// `(angular, linear)` with linear the velocity of the child frame's origin.
    pub fn relative_velocity(&self, qd: &[f64]) -> (DVec3, DVec3) {
        let v3 = |i: usize| DVec3::new(qd[i], qd[i + 1], qd[i + 2]);
        match self.kind {
            JointKind::Revolute => (self.axis * qd[0], DVec3::ZERO),
            JointKind::Prismatic => (DVec3::ZERO, self.axis * qd[0]),
            JointKind::Fixed => (DVec3::ZERO, DVec3::ZERO),
            JointKind::Spherical => (v3(0), DVec3::ZERO),
            JointKind::Free => (v3(3), v3(0)),
        }
    }
}
