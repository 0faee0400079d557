//! One articulation's state at one instant, the same type whichever engine stepped it:
//! what a trace, a comparison and a stability report read.
//!
//! An engine tells a [`Recorder`] its joint state ([`FrameSource`]); the recorder holds
//! the articulation's static description ([`ArticulationModel`], built once) and
//! derives the rest — energy, momentum, link poses — by one formula for every engine,
//! in one O(n) sweep over the links. Recording reuses the frame's vectors, so after the
//! first frame it allocates nothing.
//!
//! ```
//! use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, Recorder, World};
//! use glam::{DMat3, DVec3};
//!
//! let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
//! let body = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), DMat3::from_diagonal(DVec3::splat(0.01)));
//! let spec = ArticulationSpec::new().link(LinkSpec::new("bob", body, Joint::revolute(DVec3::Z)).q(0.5));
//! let id = world.add_articulation(&spec).unwrap();
//! let mut recorder = Recorder::new(&world, id);
//! let e0 = recorder.record(&world).energy.total();
//! for _ in 0..100 {
//!     world.step(1e-3).unwrap();
//!     let frame = recorder.record(&world);
//!     assert!((frame.energy.total() - e0).abs() < 1e-2 * e0.abs()); // it swings, keeping its energy to 1 %
//! }
//! let frame = recorder.frame();
//! assert_eq!((frame.q.len(), frame.link_poses.len()), (1, 1));
//! assert!(frame.energy.kinetic > 0.0);
//! ```

use crate::joint::Placement;
use crate::model::ArticulationModel;
use crate::reference::Energy;
use glam::DVec3;
use std::fmt::Debug;

/// Total momentum of an articulation, world frame, about the world origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Momentum {
    /// Linear momentum `Σ mᵢ·ċᵢ`, kg·m/s.
    pub linear: DVec3,
    /// Angular momentum `Σ (cᵢ × mᵢ·ċᵢ + Iᵢ·ωᵢ)`, kg·m²/s.
    pub angular: DVec3,
}

/// One articulation's state at one instant, in plume's coordinates. `clone_from`
/// reuses the target's vectors.
#[derive(Debug, Default, PartialEq)]
pub struct Frame {
    /// Simulated time, s.
    pub t: f64,
    /// Joint configuration q (nq entries; quaternions `[qx, qy, qz, qw]`).
    pub q: Vec<f64>,
    /// Joint velocities q̇ (nv entries).
    pub qd: Vec<f64>,
    /// Joint accelerations q̈ (nv entries): the engine's, from its last step.
    pub qdd: Vec<f64>,
    /// Commanded joint forces τ (nv entries).
    pub tau: Vec<f64>,
    /// Kinetic and gravitational potential energy at (q, q̇) (as
    /// [`reference::energy`](crate::reference::energy)).
    pub energy: Energy,
    /// Momentum at (q, q̇) (as [`reference::momentum`](crate::reference::momentum)).
    pub momentum: Momentum,
    /// World pose of every link frame, parent-before-child (mimic joints' links
    /// included): the engine's own if it keeps them, else forward kinematics at q.
    pub link_poses: Vec<Placement>,
}

impl Clone for Frame {
    fn clone(&self) -> Self {
        let mut out = Frame::default();
        out.clone_from(self);
        out
    }

    fn clone_from(&mut self, source: &Self) {
        self.t = source.t;
        self.q.clone_from(&source.q);
        self.qd.clone_from(&source.qd);
        self.qdd.clone_from(&source.qdd);
        self.tau.clone_from(&source.tau);
        self.energy = source.energy;
        self.momentum = source.momentum;
        self.link_poses.clone_from(&source.link_poses);
    }
}

/// An engine whose articulations a [`Recorder`] reads.
pub trait FrameSource {
    /// How the engine names an articulation.
    type Id: Copy + PartialEq + Debug;

    /// Simulated time, s.
    fn time(&self) -> f64;

    /// Gravity, m/s².
    fn gravity(&self) -> DVec3;

    /// The static description of articulation `id` (names, parents, joints, bodies).
    ///
    /// # Panics
    /// If the engine has no articulation `id`.
    fn model(&self, id: Self::Id) -> ArticulationModel;

    /// Write q, q̇, q̈ and τ of articulation `id`, in plume's coordinates, over the
    /// frame's vectors of the same names (replacing their contents; their capacity is
    /// reused). Nothing else of the frame is read or written.
    fn read_joints(&self, id: Self::Id, frame: &mut Frame);

    /// Write the world pose of every link over `out` and return `true` if the engine
    /// keeps link poses of its own; return `false` (the default) to have the recorder
    /// take forward kinematics at q.
    fn read_link_poses(&self, _id: Self::Id, _out: &mut Vec<Placement>) -> bool {
        false
    }
}

/// Records frames of one articulation of one engine.
#[derive(Clone, Debug)]
pub struct Recorder<S: FrameSource> {
    id: S::Id,
    model: ArticulationModel,
    /// `model` with every mimic joint a joint of its own ([`ArticulationModel::without_mimic`]).
    full: ArticulationModel,
    frame: Frame,
    /// The full model's q and q̇.
    full_q: Vec<f64>,
    full_qd: Vec<f64>,
    /// Forward kinematics at q and the links' velocities (for energy and momentum,
    /// whatever poses the engine has).
    poses: Vec<Placement>,
    velocities: Vec<(DVec3, DVec3)>,
}

impl<S: FrameSource> Recorder<S> {
    /// A recorder of articulation `id` of `source`; reads its description once.
    ///
    /// # Panics
    /// If `source` has no articulation `id`.
    pub fn new(source: &S, id: S::Id) -> Self {
        let model = source.model(id);
        let full = model.without_mimic();
        Self {
            id,
            model,
            full,
            frame: Frame::default(),
            full_q: Vec::new(),
            full_qd: Vec::new(),
            poses: Vec::new(),
            velocities: Vec::new(),
        }
    }

    /// The articulation recorded.
    pub fn id(&self) -> S::Id {
        self.id
    }

    /// Its static description, in the engine's coordinates.
    pub fn model(&self) -> &ArticulationModel {
        &self.model
    }

    /// The same tree with every mimic joint a joint of its own (the model itself when it
    /// has none): the tree [`Frame::link_poses`] and a trace's joints follow.
    pub fn full_model(&self) -> &ArticulationModel {
        &self.full
    }

    /// The last frame recorded (a default frame before the first).
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// Read `source`'s state into the frame, derive energy, momentum and poses, and
    /// return it.
    pub fn record(&mut self, source: &S) -> &Frame {
        let f = &mut self.frame;
        f.t = source.time();
        source.read_joints(self.id, f);
        self.model.full_q_into(&f.q, &mut self.full_q);
        self.model.full_v_into(&f.qd, &mut self.full_qd);
        (f.energy, f.momentum) = sweep(
            &self.full,
            source.gravity(),
            &self.full_q,
            &self.full_qd,
            &mut self.poses,
            &mut self.velocities,
        );
        if !source.read_link_poses(self.id, &mut f.link_poses) {
            f.link_poses.clone_from(&self.poses);
        }
        &self.frame
    }
}

/// Forward kinematics and velocities in world coordinates, link after link
/// (parent-before-child), of a model without mimic joints at `(q, qd)`, into `poses`
/// and `velocities` (each link's world angular velocity and its origin's); with every link's energy and momentum summed on the way:
/// - pose: `Rᵢ = R_λ·R_J`, `pᵢ = p_λ + R_λ·p_J` (the joint transform at qᵢ);
/// - velocity: `ωᵢ = ω_λ + Rᵢ·ω_J`, `ṗᵢ = ṗ_λ + ω_λ × (pᵢ − p_λ) + Rᵢ·v_J` with
///   `(ω_J, v_J) = S·q̇ᵢ` in the link frame;
/// - at the centre of mass `cᵢ = pᵢ + Rᵢ·com`, `ċᵢ = ṗᵢ + ωᵢ × Rᵢ·com`:
///   `T = ½ m|ċ|² + ½ ω̂ᵀ·I_c·ω̂` (`ω̂ = Rᵢᵀ·ωᵢ`), `V = −m g·c`,
///   `L = m ċ`, `H = c × m ċ + Rᵢ·I_c·ω̂`.
fn sweep(
    model: &ArticulationModel,
    gravity: DVec3,
    q: &[f64],
    qd: &[f64],
    poses: &mut Vec<Placement>,
    velocities: &mut Vec<(DVec3, DVec3)>,
) -> (Energy, Momentum) {
    debug_assert!(!model.has_mimic());
    poses.clear();
    velocities.clear();
    let mut energy = Energy::default();
    let mut momentum = Momentum::default();
    for l in &model.links {
        let (r_j, p_j) = l.joint.transform(&q[l.q_range()]).pose();
        let (w_j, v_j) = l.joint.relative_velocity(&qd[l.v_range()]);
        let (parent, (w_p, v_p)) = match l.parent {
            None => (Placement::IDENTITY, (DVec3::ZERO, DVec3::ZERO)),
            Some(p) => (poses[p], velocities[p]),
        };
        let rotation = parent.rotation * r_j;
        let translation = parent.translation + parent.rotation * p_j;
        let w = w_p + rotation * w_j;
        let v = v_p + w_p.cross(translation - parent.translation) + rotation * v_j;
        poses.push(Placement {
            rotation,
            translation,
        });
        velocities.push((w, v));

        let b = &l.body;
        let com = rotation * b.com;
        let (c, c_dot) = (translation + com, v + w.cross(com));
        let w_local = rotation.transpose() * w;
        let spin = b.inertia * w_local;
        energy.kinetic += 0.5 * b.mass * c_dot.length_squared() + 0.5 * w_local.dot(spin);
        energy.potential -= b.mass * gravity.dot(c);
        let linear = b.mass * c_dot;
        momentum.linear += linear;
        momentum.angular += c.cross(linear) + rotation * spin;
    }
    (energy, momentum)
}
