//! The components a link entity carries in the ECS.
//!
//! Every link has [`LinkName`], [`Body`], [`Joint`], [`ParentLink`], [`Member`] and
//! [`ChainSlot`]; a link whose 1-dof joint moves (revolute, prismatic) also has
//! [`JointPosition`], [`JointVelocity`] and [`JointAcceleration`], and a spherical or
//! free link has [`MultiJointState`] instead. The rest are optional and exist only
//! where a scene uses them: [`JointForce`], [`JointDamping`], [`JointSpring`],
//! [`JointArmature`], [`JointLimit`], [`EffortLimit`], [`Mimic`] (1-dof), [`MultiJointForce`],
//! [`MultiJointDamping`] (multi-dof)
//! and [`ExternalForce`] (any link). A world without damping stores no damping column
//! and runs no damping code.

use crate::ecs::Entity;
use glam::{DMat3, DVec3};

/// A link's name, unique within its articulation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LinkName(pub String);

/// A link's rigid body, in the link frame: mass, centre of mass, and the rotational
/// inertia about the centre of mass (a symmetric positive semi-definite matrix: zero
/// for a point mass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// Mass in kg, finite and > 0 (or 0 for a massless link, whose inertia is 0 too).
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

    /// The principal moments of inertia (the inertia's eigenvalues), ascending.
    pub fn principal_moments(&self) -> [f64; 3] {
        crate::articulation::sym3_eigenvalues(&self.inertia)
    }

    /// The principal moments when they break the triangle inequality `I₁ + I₂ ≥ I₃`
    /// that every real body's obey, beyond round-off (1e-9 of `I₃`, so that a thin rod
    /// or a flat plate, the equality, passes; and [`Body::round_off`]); `None` when
    /// they keep it. Such an inertia still has defined dynamics: plume simulates it,
    /// scenes note it.
    pub fn triangle_violation(&self) -> Option<[f64; 3]> {
        let [l1, l2, l3] = self.principal_moments();
        (l3 - (l1 + l2) > 1e-9 * l3 + self.round_off()).then_some([l1, l2, l3])
    }

    /// The principal moments when the smallest is negative beyond [`Body::round_off`]:
    /// an inertia no body has, with which some motions would have negative kinetic
    /// energy; `None` when the inertia is positive semi-definite.
    pub fn negative_moment(&self) -> Option<[f64; 3]> {
        let moments = self.principal_moments();
        (moments[0] < -self.round_off()).then_some(moments)
    }

    /// The size of round-off in this body's inertia: 1e-12 of what a joint sees, the
    /// inertia about the link origin `I + m·(|c|²·1 − c·cᵀ)` (of size `max|Iᵢⱼ| + m·|c|²`).
    /// The closed-form eigenvalues of a rotated singular inertia (a rod) land a few ulp
    /// of it either side of 0, and a point mass written with round-off in a file
    /// (iCub's `-5.42101e-20`) is far inside it.
    pub fn round_off(&self) -> f64 {
        let m = self.inertia;
        let largest = [m.x_axis, m.y_axis, m.z_axis]
            .iter()
            .map(|c| c.abs().max_element())
            .fold(0.0, f64::max);
        1e-12 * (largest + self.mass * self.com.length_squared())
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

/// A joint's range of motion `lower ≤ q ≤ upper` (1-dof joints; either end may be
/// infinite), enforced as a one-sided spring-damper stop.
///
/// A step that starts past an end puts a spring of `stiffness` with its rest on that
/// end, and a damper of `damping`, on the joint for that step. Under semi-implicit
/// Euler with implicit joints (the default) they are taken implicitly like
/// [`JointSpring`] and [`JointDamping`] (folded into the joint's `D` and `u`), so the
/// stop is stable at any stiffness and step, and it also engages when the predicted
/// position `q + dt·q̇` lies past the end; the other schemes take it explicitly, and a
/// stiffness they cannot resolve at their step diverges, as a joint spring would.
/// Inside the range the stop adds nothing. `None` picks the default stop: critically
/// damped with a time constant of `2·dt` for the joint's inertia `M_ii` (a [`Mimic`]
/// joint's: its leader's `M_ll`, which includes the followers, over multiplier²), taken when the
/// joint's chain is first built with the limit (`stiffness = M_ii/(2·dt)²`,
/// `damping = M_ii/dt`); [`crate::World::forward`], which takes no step, scales it for
/// dt = 1/240 s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimit {
    /// Lower end (rad or m; `-∞` for none).
    pub lower: f64,
    /// Upper end (rad or m; `+∞` for none), ≥ `lower`.
    pub upper: f64,
    /// The stop's stiffness ≥ 0 (N·m/rad or N/m); `None`: the default.
    pub stiffness: Option<f64>,
    /// The stop's damping ≥ 0 (N·m·s/rad or N·s/m); `None`: the default.
    pub damping: Option<f64>,
}

impl JointLimit {
    /// The range `lower..=upper` with the default stop.
    pub fn new(lower: f64, upper: f64) -> Self {
        Self {
            lower,
            upper,
            stiffness: None,
            damping: None,
        }
    }

    /// The same range with the stop's stiffness and damping given.
    #[must_use]
    pub fn with_stop(self, stiffness: Option<f64>, damping: Option<f64>) -> Self {
        Self {
            stiffness,
            damping,
            ..self
        }
    }
}

/// The largest joint force a 1-dof joint's actuator applies: the applied τ is
/// clamped to `−effort ≤ τ ≤ effort` (`effort > 0`, or `+∞` for no limit) before the
/// passes read it. The [`JointForce`] component keeps what was commanded; the world
/// counts the clamps ([`crate::World::effort_clamps`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffortLimit(pub f64);

/// A mimic joint: this 1-dof joint follows `leader`, a 1-dof joint of the same unit in
/// its articulation, as `q = multiplier·q_leader + offset` (so `q̇ = multiplier·q̇_leader`
/// and `q̈ = multiplier·q̈_leader`). A follower is not a degree of freedom: `q`, `q̇`, `q̈`
/// and `τ` of [`crate::World`] hold the other joints only, and the passes solve the
/// exact reduced dynamics `Gᵀ·M·G·q̈ = Gᵀ·(τ − h)` (`G` the constant map from the
/// independent joints to all of them; see `aba::mimic`). A follower of a follower
/// follows the first leader that is no follower.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mimic {
    /// The joint followed (its link entity).
    pub leader: Entity,
    /// `q = multiplier·q_leader + offset`.
    pub multiplier: f64,
    /// `q = multiplier·q_leader + offset` (rad or m).
    pub offset: f64,
}

/// Armature (reflected rotor inertia) ≥ 0 added to the joint's diagonal of M.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointArmature(pub f64);

/// The state of a spherical or free joint: `q` holds [`crate::JointKind::nq`]
/// entries (the rest 0), `qd` and `qdd` [`crate::JointKind::nv`] (see
/// [`crate::joint`] for the coordinates).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MultiJointState {
    /// Configuration: `[qx, qy, qz, qw]` or `[x, y, z, qx, qy, qz, qw]`.
    pub q: [f64; 7],
    /// Velocity: `[ωx, ωy, ωz]` or `[vx, vy, vz, ωx, ωy, ωz]`, child frame.
    pub qd: [f64; 6],
    /// Acceleration from the last forward-dynamics evaluation, as `qd`.
    pub qdd: [f64; 6],
}

/// Applied joint wrench of a spherical or free joint, in its velocity coordinates
/// (torque `[τx, τy, τz]`, or force then torque `[fx, fy, fz, τx, τy, τz]`, child
/// frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MultiJointForce(pub [f64; 6]);

/// Viscous damping per velocity coordinate of a spherical or free joint (each ≥ 0):
/// adds `−cᵢ·q̇ᵢ` to the joint wrench.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MultiJointDamping(pub [f64; 6]);

/// A force and torque on a link, held fixed in the world frame: `force` (N) acts at
/// `point` (the link frame), `torque` (N·m) is added as is. Both are world-frame
/// vectors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExternalForce {
    /// Force in world coordinates.
    pub force: DVec3,
    /// Torque in world coordinates.
    pub torque: DVec3,
    /// Where the force acts, in the link frame.
    pub point: DVec3,
}

impl ExternalForce {
    /// The wrench about the link frame's origin in link coordinates, `[n; f]` with
    /// `f = Eᵀ·force`, `n = Eᵀ·torque + point × f`, for a link whose world rotation is
    /// `rotation` (its columns the link axes in the world).
    pub fn in_link_frame(&self, rotation: DMat3) -> (DVec3, DVec3) {
        let f = rotation.transpose() * self.force;
        let n = rotation.transpose() * self.torque + self.point.cross(f);
        (n, f)
    }
}

/// Where a link's row lives in the flattened chain buffers (written by the world each
/// time it rebuilds the chain groups; stale after any structural change until then).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChainSlot {
    /// Index of the chain group.
    pub group: u32,
    /// Row of the joint's first configuration coordinate in the group's `q` array
    /// (coordinate `j` is `lanes·j` rows further).
    pub q: u32,
    /// Row of its first velocity coordinate in the `q̇`, `q̈`, `τ` arrays.
    pub v: u32,
}
