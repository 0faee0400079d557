//! A plume articulation as a rapier multibody, in one precision.
//!
//! This module is compiled twice, once per rapier build: `crate::f64` (rapier3d-f64) and,
//! with the `f32` feature, `crate::f32` (rapier3d). The parent module supplies `rapier`
//! and `Real`; everything here is written against those two names only.
//!
//! [`RapierWorld`]'s doc says how a plume articulation maps onto rapier and why.

use super::rapier::dynamics::{
    IntegrationParameters, Multibody, MultibodyIndex, MultibodyJoint, RigidBodyHandle,
};
use super::rapier::math::{Rotation, Vector};
use super::rapier::pipeline::PhysicsWorld;
use super::{to_f64, Real, PROBE_DT};
use crate::RapierError;
use glam::{DQuat, DVec3};
use plume_core::components::ExternalForce;
use plume_core::{ArticulationModel, ArticulationSpec, JointKind};
// Only linked from a doc comment here (`Articulation::model`).
#[cfg(doc)]
use plume_core::reference;

mod build;
mod coords;
mod forces;
mod state;

/// Identifies an articulation within a [`RapierWorld`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RapierId(usize);

impl RapierId {
    /// The articulation's index, in the order they were added.
    pub fn index(self) -> usize {
        self.0
    }
}

/// One link's velocity in the world frame, as rapier's multibody has it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkVelocity {
    /// Angular velocity ω, world frame.
    pub angular: DVec3,
    /// Velocity of the link's centre of mass, world frame.
    pub linear_com: DVec3,
}

/// A link of a built articulation.
#[derive(Clone, Debug)]
struct Link {
    body: RigidBodyHandle,
    /// The parent's body (the base for a root link).
    parent_body: RigidBodyHandle,
    /// The parent is the fixed base (forces on it do nothing).
    on_base: bool,
    /// Index of this link in the multibody.
    link_id: usize,
    kind: JointKind,
    /// Unit joint axis in the link frame (1-dof joints).
    axis: DVec3,
    /// Offset of the joint's first dof in the multibody's generalized vectors, for a
    /// moving joint.
    assembly: Option<usize>,
    /// The joint's first entry in plume's q, for a moving joint.
    q_index: Option<usize>,
    /// The joint's first entry in plume's q̇, q̈ and τ, for a moving joint.
    v_index: Option<usize>,
    /// Damping per velocity coordinate (plume's order) applied as force pairs instead
    /// of rapier's own damping: a ball or free joint whose damping differs between the
    /// axes of a triple (see the mapping doc).
    pair_damping: Option<Vec<f64>>,
}

/// What rapier's q̈ of a multi-dof joint is converted with: its joint rotation and
/// generalized velocity at the state the q̈ was computed at.
#[derive(Clone, Copy, Debug)]
struct AccelFrame {
    rotation: DQuat,
    velocity: [f64; 6],
}

#[derive(Clone, Debug)]
struct Articulation {
    multibody: MultibodyIndex,
    links: Vec<Link>,
    /// The articulation as plume sees it, for [`reference::energy`].
    model: ArticulationModel,
    /// Applied joint force per velocity coordinate.
    tau: Vec<f64>,
    /// External forces held on links: (index into `links`, force).
    external: Vec<(usize, ExternalForce)>,
    /// Forces were written onto the bodies at the last step (so they must be cleared
    /// even if none are due now).
    forces_written: bool,
    /// Per link, the state rapier's last q̈ was computed at (multi-dof joints only use
    /// it); `None` before the first step.
    accel_frames: Option<Vec<AccelFrame>>,
}

impl Articulation {
    fn has_multi(&self) -> bool {
        self.links.iter().any(|l| l.kind.is_multi())
    }
}

/// Several plume articulations as rapier multibodies under one gravity, stepped with
/// rapier's own pipeline.
///
/// How a plume articulation maps onto rapier — the parts that decide whether the two
/// engines simulate the *same* system:
/// - **Bodies.** A fixed base body per articulation at the world origin (one multibody
///   per articulation: rapier factors each multibody's mass matrix densely, so
///   articulations sharing a base would be solved as one big system), and one dynamic
///   body per link with explicit mass properties and no collider. rapier only folds
///   "additional" mass properties into a body during a step, so a body's mass, centre of
///   mass and inertia would read zero until then — and the multibody's kinematics
///   (`shift02`, `shift23`, the body Jacobians) use the centre of mass. We recompute
///   them at build time, and we diagonalise the inertia ourselves (rapier's own
///   `MassProperties::with_inertia_matrix` mis-diagonalises small inertias).
/// - **Joint frames.** A rapier multibody joint moves about / along the x axis of its
///   frame: child pose = parent · frame1 · Rot(x, q) · frame2⁻¹. plume's child frame is
///   J · Rot(a, q) = J · Rₐ · Rot(x, q) · Rₐ⁻¹ for any rotation Rₐ taking x to a, so
///   frame1 = J·Rₐ, frame2 = Rₐ. Then every rapier body frame *is* the plume link frame,
///   and q means the same in both.
/// - **Ball and free joints.** A ball joint is rapier's joint with the three linear
///   axes locked, a free joint one with none locked, both with frame1 = J and
///   frame2 = identity: child pose = parent · J · Trans(p) · R, which is plume's
///   (Pinocchio's) J · (R, p). So the configuration is the same numbers: rapier's joint
///   rotation R is plume's quaternion `[qx, qy, qz, qw]` (its sign kept), its linear
///   coordinates are plume's `x, y, z` (the child origin in J). The velocities are the
///   same vectors in another frame: rapier's dofs are `[ṗ; ω]` in J's axes (the
///   child origin's velocity and the child's angular velocity, both relative to the
///   parent), plume's `[v; ω_c]` in the child frame, so `v = Rᵀ·ṗ`, `ω_c = Rᵀ·ω`; and
///   plume's q̈ is `ω̇_c = Rᵀ·ω̇`, `v̇ = Rᵀ·p̈ − ω_c × v` (plume's v turns with the
///   child). [`RapierWorld::q`], [`RapierWorld::qd`], [`RapierWorld::qdd`] and
///   [`RapierWorld::set_state`] convert; q has nq entries, q̇, q̈ and τ have nv.
/// - **Floating bases.** A free root is that free joint from the articulation's fixed
///   base, not rapier's own floating multibody (a dynamic root body), because rapier's
///   root link reads its linear dofs as the centre of mass's velocity but integrates
///   them into the body origin, which is wrong once the root turns with its centre of
///   mass off the origin (pinned in `tests/fairness.rs`), and a one-link multibody
///   (one free body) cannot be made that way at all. The base adds no dof.
/// - **Damping.** rapier gives every angular multibody dof a default damping of 0.1; we
///   overwrite every dof's damping with the scene's (0 where it has none). On a ball or
///   free joint rapier damps its own coordinates, in J's axes: `−c·ω` there is plume's
///   `−c·ω_c` when the three angular (or linear) coefficients are equal, and those use
///   rapier's damping (implicit, like plume's under semi-implicit Euler). A triple with
///   different coefficients is applied as the force pair `−diag(c)·q̇` (child frame)
///   instead, evaluated at the start of each step, so it is explicit in rapier.
/// - **Substeps.** rapier splits each step into `num_solver_iterations` substeps
///   (default 4). We default to one, so a rapier step of `h` is one integration step of
///   `h` like plume's; [`RapierWorld::set_substeps`] changes it.
/// - **Joint forces.** rapier has no generalized-force input, so τ enters as an equal
///   and opposite pair on child and parent: a torque pair τ·a (revolute), a force pair
///   τ·a at one point (prismatic), a torque pair R_c·τ (ball: R_c the child's world
///   rotation, τ being the torque in the child frame), or a force pair R_c·τ_lin at the
///   child origin plus a torque pair R_c·τ_ang (free: plume's τ is the wrench at the
///   child origin in the child frame). A pair adds exactly τ to its own joint's
///   generalized force and nothing to any other joint's; on a root joint only the child
///   half acts. Axes are taken in the world at the start of each step, so with more than
///   one substep they lag the motion within the step.
/// - **External forces.** A link's [`ExternalForce`] (world force at a point in the
///   link frame, world torque) goes onto its body each step as that force at the
///   point's world position (rapier turns it into force and torque about the centre of
///   mass) plus the torque, at the start of the step, as plume takes it.
/// - **Massless links** are massless rapier bodies (mass and inertia 0); rapier's
///   multibody only needs the whole mass matrix to be invertible, as plume does.
/// - **Velocities.** After a step, a link body's `linvel`/`angvel` are from the *start*
///   of the last substep; [`RapierWorld::link_velocities`] computes them from the
///   multibody's generalized velocities (body Jacobian × q̇) instead.
///
/// What still differs by design on ball and free joints: rapier moves the position and
/// rotation of a free joint separately (`p ← p + h·ṗ`, `R ← exp(h·ω)·R`), plume by the
/// SE(3) exponential of the body velocity; the rotations agree, the positions differ by
/// `½h²·ω × ṗ` a step. With rapier's implicit gyroscopic terms this makes trajectories
/// separate at O(h) (`tests/floating.rs`), while q̈ from one state agrees to round-off.
///
/// ```
/// use glam::{DMat3, DVec3};
/// use plume_core::{ArticulationSpec, Body, Joint, LinkSpec};
/// use plume_rapier::RapierWorld;
///
/// let body = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), DMat3::from_diagonal(DVec3::splat(0.01)));
/// let spec = ArticulationSpec::new().link(LinkSpec::new("bob", body, Joint::revolute(DVec3::Z)).q(0.1));
/// let (mut world, id) = RapierWorld::from_spec(&spec, DVec3::new(0.0, -9.81, 0.0), 1e-3).unwrap();
/// world.step();
/// assert!(world.q(id)[0] < 0.1); // it swings back towards the bottom
/// ```
pub struct RapierWorld {
    physics: PhysicsWorld,
    gravity: DVec3,
    articulations: Vec<Articulation>,
    steps: u64,
    time: f64,
}

impl std::fmt::Debug for RapierWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierWorld")
            .field("gravity", &self.gravity)
            .field("h", &self.h())
            .field("substeps", &self.substeps())
            .field("articulations", &self.articulations.len())
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl RapierWorld {
    /// An empty world: gravity `gravity` (m/s², world frame), step `h` (s), one
    /// substep per step, no CCD.
    pub fn new(gravity: DVec3, h: f64) -> Result<Self, RapierError> {
        if let Some(&g) = gravity.to_array().iter().find(|g| !g.is_finite()) {
            return Err(RapierError::InvalidSetting {
                quantity: "gravity",
                value: g,
            });
        }
        check_time("h", h)?;
        let mut physics = PhysicsWorld::new();
        physics.gravity = vector(gravity);
        physics.integration_parameters = IntegrationParameters {
            dt: h as Real,
            num_solver_iterations: 1,
            // No colliders, so nothing to sweep: CCD only costs time.
            max_ccd_substeps: 0,
            ..IntegrationParameters::default()
        };
        Ok(Self {
            physics,
            gravity,
            articulations: Vec::new(),
            steps: 0,
            time: 0.0,
        })
    }

    /// A world holding the one articulation `spec` (see [`RapierWorld::new`]).
    pub fn from_spec(
        spec: &ArticulationSpec,
        gravity: DVec3,
        h: f64,
    ) -> Result<(Self, RapierId), RapierError> {
        let mut world = Self::new(gravity, h)?;
        let id = world.add_articulation(spec)?;
        Ok((world, id))
    }

    /// Number of articulations.
    pub fn articulation_count(&self) -> usize {
        self.articulations.len()
    }

    /// The ids of every articulation, in the order they were added.
    pub fn articulation_ids(&self) -> impl Iterator<Item = RapierId> + '_ {
        (0..self.articulations.len()).map(RapierId)
    }

    /// The step length h passed to rapier, s.
    pub fn h(&self) -> f64 {
        to_f64(self.physics.integration_parameters.dt)
    }

    /// Make every following step `h` long (s): for a last, shorter step that ends a
    /// run exactly at its horizon. An `h` that is not finite and > 0 (also in f32) is
    /// an error and changes nothing.
    ///
    /// ```
    /// use glam::DVec3;
    /// use plume_rapier::RapierWorld;
    ///
    /// let mut world = RapierWorld::new(DVec3::ZERO, 1.0 / 60.0).unwrap();
    /// world.step();
    /// world.set_h(0.5 / 60.0).unwrap();
    /// world.step();
    /// assert!((world.time() - 1.5 / 60.0).abs() < 1e-15);
    /// assert!(world.set_h(0.0).is_err());
    /// ```
    pub fn set_h(&mut self, h: f64) -> Result<(), RapierError> {
        check_time("h", h)?;
        self.physics.integration_parameters.dt = h as Real;
        Ok(())
    }

    /// Substeps per step (rapier's `num_solver_iterations`); each integrates `h / n`.
    pub fn substeps(&self) -> usize {
        self.physics.integration_parameters.num_solver_iterations
    }

    /// Split each step into `n ≥ 1` substeps of `h / n` (rapier's default is 4; this
    /// world's is 1).
    pub fn set_substeps(&mut self, n: usize) {
        self.physics.integration_parameters.num_solver_iterations = n.max(1);
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Gravity, m/s².
    pub fn gravity(&self) -> DVec3 {
        self.gravity
    }

    /// The underlying rapier world, read-only (for inspection and tests).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.physics
    }

    /// The rapier multibody of an articulation.
    ///
    /// # Panics
    /// If `id` is not an articulation of this world.
    pub fn multibody(&self, id: RapierId) -> &Multibody {
        &self.physics.multibody_joints[self.articulations[id.0].multibody]
    }

    /// The rapier body of every link of an articulation, parent-before-child (as in
    /// its spec).
    pub fn link_bodies(&self, id: RapierId) -> Vec<RigidBodyHandle> {
        self.art(id)
            .map_or(Vec::new(), |a| a.links.iter().map(|l| l.body).collect())
    }

    /// The articulation as plume models it (what [`RapierWorld::energy`] evaluates).
    pub fn model(&self, id: RapierId) -> Option<&ArticulationModel> {
        self.art(id).map(|a| &a.model)
    }

    /// Degrees of freedom of an articulation: the length of q̇, q̈ and τ (0 for an
    /// unknown id).
    pub fn dof(&self, id: RapierId) -> usize {
        self.nv(id)
    }

    /// The length of an articulation's q (a ball joint has 4 coordinates, a free one 7;
    /// 0 for an unknown id).
    pub fn nq(&self, id: RapierId) -> usize {
        self.art(id).map_or(0, |a| a.model.nq)
    }

    /// The length of an articulation's q̇, q̈ and τ (0 for an unknown id).
    pub fn nv(&self, id: RapierId) -> usize {
        self.art(id).map_or(0, |a| a.model.nv)
    }

    fn art(&self, id: RapierId) -> Option<&Articulation> {
        self.articulations.get(id.0)
    }

    /// Advance every articulation by one rapier step of `h` (in
    /// [`RapierWorld::substeps`] substeps).
    pub fn step(&mut self) {
        self.apply_forces();
        self.capture_accel_frames();
        self.physics.step();
        self.steps += 1;
        self.time += self.h();
    }

    /// Keep the state each multi-dof joint's q̈ will be computed at (see
    /// [`RapierWorld::qdd`]).
    fn capture_accel_frames(&mut self) {
        let mbs = &self.physics.multibody_joints;
        for a in self.articulations.iter_mut().filter(|a| a.has_multi()) {
            let mb = &mbs[a.multibody];
            let frames = a.accel_frames.get_or_insert_with(|| {
                let unused = AccelFrame {
                    rotation: DQuat::IDENTITY,
                    velocity: [0.0; 6],
                };
                vec![unused; a.links.len()]
            });
            for (f, l) in frames.iter_mut().zip(&a.links) {
                if l.kind.is_multi() {
                    *f = Self::joint_state(mb, l);
                }
            }
        }
    }

    /// Compute q̈ at the current state of every articulation (read it with
    /// [`RapierWorld::qdd`]) without advancing time.
    ///
    /// rapier computes q̈ only inside a step, so this takes one probe step of 1e-12 s
    /// (1e-9 s in f32) with one substep — short enough that rapier's implicit terms are
    /// negligible, so this is the continuous-time q̈ = M⁻¹(τ − C q̇ − g) — then puts
    /// every joint (coordinates, rotation) and velocity back exactly as they were.
    pub fn forward(&mut self) {
        let saved: Vec<_> = self
            .articulations
            .iter()
            .map(|a| {
                let mb = &self.physics.multibody_joints[a.multibody];
                let joints: Vec<MultibodyJoint> = mb.links().map(|l| *l.joint()).collect();
                (joints, mb.generalized_velocity().clone_owned())
            })
            .collect();
        let params = self.physics.integration_parameters;
        self.physics.integration_parameters.dt = PROBE_DT as Real;
        self.physics.integration_parameters.num_solver_iterations = 1;
        self.apply_forces();
        self.capture_accel_frames();
        self.physics.step();
        self.physics.integration_parameters = params;
        let physics = &mut self.physics;
        for (a, (joints, v)) in self.articulations.iter().zip(saved) {
            let mb = physics
                .multibody_joints
                .get_multibody_mut(a.multibody)
                .expect("built multibody");
            for (i, j) in joints.into_iter().enumerate() {
                mb.link_mut(i).expect("same links").joint = j;
            }
            mb.generalized_velocity_mut().copy_from(&v);
            mb.forward_kinematics(&physics.bodies, true);
            mb.update_rigid_bodies(&mut physics.bodies, true);
        }
    }
}

fn check_time(quantity: &'static str, value: f64) -> Result<(), RapierError> {
    if value.is_finite() && value > 0.0 && (value as Real) > 0.0 {
        Ok(())
    } else {
        Err(RapierError::InvalidSetting { quantity, value })
    }
}

/// The index of a joint's free axis in rapier's 6-vector layout (lin x..z, ang x..z).
fn spatial_axis(kind: JointKind) -> usize {
    match kind {
        JointKind::Prismatic => 0,
        _ => 3,
    }
}

fn vector(v: DVec3) -> Vector {
    Vector::new(v.x as Real, v.y as Real, v.z as Real)
}

/// A rapier rotation as an f64 quaternion.
fn quat(r: Rotation) -> DQuat {
    DQuat::from_xyzw(to_f64(r.x), to_f64(r.y), to_f64(r.z), to_f64(r.w))
}
