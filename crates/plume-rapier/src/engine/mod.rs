//! A plume articulation as a rapier multibody, in one precision.
//!
//! This module is compiled twice, once per rapier build: `crate::f64` (rapier3d-f64) and,
//! with the `f32` feature, `crate::f32` (rapier3d). The parent module supplies `rapier`
//! and `Real`; everything here is written against those two names only.
//!
//! [`RapierWorld`]'s doc says how a plume articulation maps onto rapier and why.

use super::rapier::dynamics::{IntegrationParameters, Multibody, MultibodyIndex, RigidBodyHandle};
use super::rapier::math::Vector;
use super::rapier::pipeline::PhysicsWorld;
use super::{to_f64, Real, PROBE_DT};
use crate::RapierError;
use glam::{DMat3, DQuat, DVec3};
use plume_core::{reference, ArticulationModel, ArticulationSpec, Energy, JointKind, Placement};

mod build;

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
    /// Unit joint axis in the link frame.
    axis: DVec3,
    /// Offset in the multibody's generalized vectors, for a moving joint.
    assembly: Option<usize>,
}

#[derive(Clone, Debug)]
struct Articulation {
    multibody: MultibodyIndex,
    links: Vec<Link>,
    /// Per plume dof: index into `links`.
    dofs: Vec<usize>,
    /// The articulation as plume sees it, for [`reference::energy`].
    model: ArticulationModel,
    /// Applied joint force per dof.
    tau: Vec<f64>,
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
/// - **Damping.** rapier gives every angular multibody dof a default damping of 0.1; we
///   overwrite every dof's damping with the scene's (0 where it has none).
/// - **Substeps.** rapier splits each step into `num_solver_iterations` substeps
///   (default 4). We default to one, so a rapier step of `h` is one integration step of
///   `h` like plume's; [`RapierWorld::set_substeps`] changes it.
/// - **Joint forces.** rapier has no generalized-force input, so τ enters as an equal
///   and opposite pair on child and parent: a torque pair τ·a (revolute) or a force pair
///   τ·a at one point (prismatic). A pair adds exactly τ to its own joint's generalized
///   force and nothing to any other joint's. The axis is taken in the world at the start
///   of each step, so with more than one substep it lags the motion within the step.
/// - **Velocities.** After a step, a link body's `linvel`/`angvel` are from the *start*
///   of the last substep; [`RapierWorld::link_velocities`] computes them from the
///   multibody's generalized velocities (body Jacobian × q̇) instead.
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

    /// Degrees of freedom of an articulation (0 for an unknown id).
    pub fn dof(&self, id: RapierId) -> usize {
        self.art(id).map_or(0, |a| a.dofs.len())
    }

    fn art(&self, id: RapierId) -> Option<&Articulation> {
        self.articulations.get(id.0)
    }

    fn per_dof(&self, id: RapierId, f: impl Fn(&Multibody, &Link) -> Real) -> Vec<f64> {
        let Some(a) = self.art(id) else {
            return Vec::new();
        };
        let mb = &self.physics.multibody_joints[a.multibody];
        a.dofs.iter().map(|&i| to_f64(f(mb, &a.links[i]))).collect()
    }

    /// Joint positions q in plume's dof order.
    pub fn q(&self, id: RapierId) -> Vec<f64> {
        self.per_dof(id, |mb, l| {
            let joint = mb.link(l.link_id).expect("built link").joint();
            joint.coords()[spatial_axis(l.kind)]
        })
    }

    /// Joint velocities q̇ in plume's dof order.
    pub fn qd(&self, id: RapierId) -> Vec<f64> {
        self.per_dof(id, |mb, l| {
            mb.generalized_velocity()[l.assembly.expect("moving")]
        })
    }

    /// Joint accelerations q̈ in plume's dof order: from the last substep of the last
    /// [`RapierWorld::step`] (rapier's `(M + h·K)⁻¹·f`, implicit in the velocity
    /// products), or the state's own q̈ after [`RapierWorld::forward`].
    pub fn qdd(&self, id: RapierId) -> Vec<f64> {
        self.per_dof(id, |mb, l| {
            mb.generalized_acceleration()[l.assembly.expect("moving")]
        })
    }

    /// Applied joint forces τ in dof order.
    pub fn tau(&self, id: RapierId) -> Vec<f64> {
        self.art(id).map_or(Vec::new(), |a| a.tau.clone())
    }

    fn check(&self, id: RapierId, quantity: &'static str, v: &[f64]) -> Result<(), RapierError> {
        let a = self.art(id).ok_or(RapierError::NotFound(id.0))?;
        if v.len() != a.dofs.len() {
            return Err(RapierError::Length {
                quantity,
                expected: a.dofs.len(),
                got: v.len(),
            });
        }
        if let Some(index) = v.iter().position(|x| !x.is_finite()) {
            return Err(RapierError::NonFinite {
                quantity,
                index,
                value: v[index],
            });
        }
        Ok(())
    }

    /// Set an articulation's joint positions and velocities (dof order) and update its
    /// link poses.
    pub fn set_state(&mut self, id: RapierId, q: &[f64], qd: &[f64]) -> Result<(), RapierError> {
        self.check(id, "q", q)?;
        self.check(id, "qd", qd)?;
        let q_now = self.q(id);
        let a = &self.articulations[id.0];
        let physics = &mut self.physics;
        let mb = physics
            .multibody_joints
            .get_multibody_mut(a.multibody)
            .expect("built multibody");
        let n = mb.ndofs();
        // Back to zero, then out to q: each coordinate lands on q exactly
        // (x + (−x) = 0 and 0 + q = q), which a single q − q_now would not promise.
        let mut disp = vec![0.0 as Real; n];
        for (&i, x) in a.dofs.iter().zip(&q_now) {
            disp[a.links[i].assembly.expect("moving")] = -(*x as Real);
        }
        mb.apply_displacements(&disp);
        for (&i, x) in a.dofs.iter().zip(q) {
            disp[a.links[i].assembly.expect("moving")] = *x as Real;
        }
        mb.apply_displacements(&disp);
        let mut v = mb.generalized_velocity_mut();
        for (&i, x) in a.dofs.iter().zip(qd) {
            v[a.links[i].assembly.expect("moving")] = *x as Real;
        }
        mb.forward_kinematics(&physics.bodies, true);
        mb.update_rigid_bodies(&mut physics.bodies, true);
        Ok(())
    }

    /// Set an articulation's applied joint forces (dof order).
    pub fn set_tau(&mut self, id: RapierId, tau: &[f64]) -> Result<(), RapierError> {
        self.check(id, "tau", tau)?;
        self.articulations[id.0].tau = tau.to_vec();
        Ok(())
    }

    /// Advance every articulation by one rapier step of `h` (in
    /// [`RapierWorld::substeps`] substeps).
    pub fn step(&mut self) {
        self.apply_joint_forces();
        self.physics.step();
        self.steps += 1;
        self.time += self.h();
    }

    /// Compute q̈ at the current state of every articulation (read it with
    /// [`RapierWorld::qdd`]) without advancing time.
    ///
    /// rapier computes q̈ only inside a step, so this takes one probe step of 1e-12 s
    /// (1e-9 s in f32) with one substep — short enough that rapier's implicit terms are
    /// negligible, so this is the continuous-time q̈ = M⁻¹(τ − C q̇ − g) — then puts q
    /// and q̇ back exactly.
    pub fn forward(&mut self) {
        let saved: Vec<_> = (0..self.articulations.len())
            .map(|i| (self.q(RapierId(i)), self.qd(RapierId(i))))
            .collect();
        let params = self.physics.integration_parameters;
        self.physics.integration_parameters.dt = PROBE_DT as Real;
        self.physics.integration_parameters.num_solver_iterations = 1;
        self.apply_joint_forces();
        self.physics.step();
        self.physics.integration_parameters = params;
        for (i, (q, qd)) in saved.iter().enumerate() {
            self.set_state(RapierId(i), q, qd)
                .expect("the saved state has the right length and is finite");
        }
    }

    /// Write τ as force pairs on the link bodies (see the module doc).
    fn apply_joint_forces(&mut self) {
        let bodies = &mut self.physics.bodies;
        for a in &self.articulations {
            if a.tau.iter().all(|&t| t == 0.0) {
                continue;
            }
            for l in &a.links {
                bodies[l.body].reset_forces(false);
                bodies[l.body].reset_torques(false);
            }
            for (&i, &t) in a.dofs.iter().zip(&a.tau) {
                let l = &a.links[i];
                let child = &bodies[l.body];
                let axis = child.position().rotation * vector(l.axis);
                let t = t as Real;
                match l.kind {
                    JointKind::Revolute => {
                        bodies[l.body].add_torque(axis * t, true);
                        if !l.on_base {
                            bodies[l.parent_body].add_torque(-axis * t, true);
                        }
                    }
                    JointKind::Prismatic => {
                        // Both forces at the child's centre of mass: the pair does work
                        // only through the joint's own sliding velocity.
                        let point = child.center_of_mass();
                        bodies[l.body].add_force(axis * t, true);
                        if !l.on_base {
                            bodies[l.parent_body].add_force_at_point(-axis * t, point, true);
                        }
                    }
                    // Refused when built (`check_supported`).
                    JointKind::Fixed | JointKind::Spherical | JointKind::Free => {}
                }
            }
        }
    }

    /// Every link's world velocity from the multibody's generalized velocities: body
    /// Jacobian (at the current q) × q̇. A link body's own `linvel`/`angvel` are from
    /// the start of the last substep and lag this by h·q̈.
    pub fn link_velocities(&self, id: RapierId) -> Vec<LinkVelocity> {
        let Some(a) = self.art(id) else {
            return Vec::new();
        };
        let mb = &self.physics.multibody_joints[a.multibody];
        let v = mb.generalized_velocity();
        a.links
            .iter()
            .map(|l| {
                let j = mb.body_jacobian(l.link_id);
                let row = |r: usize| to_f64((0..v.len()).map(|c| j[(r, c)] * v[c]).sum::<Real>());
                LinkVelocity {
                    linear_com: DVec3::new(row(0), row(1), row(2)),
                    angular: DVec3::new(row(3), row(4), row(5)),
                }
            })
            .collect()
    }

    /// World poses of every link frame (parent-before-child), from the rapier bodies.
    pub fn link_poses(&self, id: RapierId) -> Vec<Placement> {
        let Some(a) = self.art(id) else {
            return Vec::new();
        };
        a.links
            .iter()
            .map(|l| {
                let p = self.physics.bodies[l.body].position();
                let r = p.rotation;
                let q = DQuat::from_xyzw(to_f64(r.x), to_f64(r.y), to_f64(r.z), to_f64(r.w));
                let t = p.translation;
                Placement {
                    rotation: DMat3::from_quat(q),
                    translation: DVec3::new(to_f64(t.x), to_f64(t.y), to_f64(t.z)),
                }
            })
            .collect()
    }

    /// Kinetic and potential energy of an articulation at rapier's q, q̇, evaluated with
    /// plume's [`reference::energy`] so that both engines are measured by one formula.
    pub fn energy(&self, id: RapierId) -> Energy {
        self.art(id).map_or(Energy::default(), |a| {
            reference::energy(&a.model, self.gravity, &self.q(id), &self.qd(id))
        })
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
