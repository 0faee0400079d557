//! An articulation's state through rapier, in plume's coordinates: reading q, q̇, q̈,
//! τ, link poses and velocities, energy and momentum, and setting q, q̇ and τ (the
//! conversions are in `coords.rs`, the mapping in the parent module's doc).

use super::super::rapier::dynamics::{Multibody, MultibodyJoint};
use super::super::{to_f64, Real};
use super::coords::{
    plume_to_rapier_velocity, rapier_to_plume_qdd, rapier_to_plume_velocity, rotation_vector,
};
use super::{quat, spatial_axis, AccelFrame, Link, LinkVelocity, RapierId, RapierWorld};
use crate::RapierError;
use glam::{DMat3, DQuat, DVec3};
use plume_core::{reference, ArticulationModel, Energy, Frame, FrameSource, JointKind, Placement};

impl RapierWorld {
    /// Joint configuration q in plume's coordinates (nq entries): a 1-dof joint's
    /// angle or offset, a ball joint's quaternion `[qx, qy, qz, qw]`, a free joint's
    /// `[x, y, z, qx, qy, qz, qw]` (rapier's joint rotation and linear coordinates, which
    /// are plume's: see the mapping doc).
    pub fn q(&self, id: RapierId) -> Vec<f64> {
        let mut out = Vec::new();
        self.q_into(id, &mut out);
        out
    }

    /// [`RapierWorld::q`] written over `out` (its capacity reused).
    fn q_into(&self, id: RapierId, out: &mut Vec<f64>) {
        out.clear();
        let Some(a) = self.art(id) else {
            return;
        };
        let mb = &self.physics.multibody_joints[a.multibody];
        out.resize(a.model.nq, 0.0);
        for l in &a.links {
            let Some(i) = l.q_index else { continue };
            let joint = mb.link(l.link_id).expect("built link").joint();
            let c = joint.coords();
            match l.kind {
                JointKind::Revolute | JointKind::Prismatic => {
                    out[i] = to_f64(c[spatial_axis(l.kind)]);
                }
                JointKind::Spherical | JointKind::Free => {
                    let o = if l.kind == JointKind::Free {
                        for k in 0..3 {
                            out[i + k] = to_f64(c[k]);
                        }
                        3
                    } else {
                        0
                    };
                    let r = quat(joint.joint_rot());
                    out[i + o..i + o + 4].copy_from_slice(&[r.x, r.y, r.z, r.w]);
                }
                JointKind::Fixed => {}
            }
        }
    }

    /// A multi-dof link's joint rotation and generalized velocity, as f64.
    pub(super) fn joint_state(mb: &Multibody, l: &Link) -> AccelFrame {
        let joint = mb.link(l.link_id).expect("built link").joint();
        let a = l.assembly.expect("moving");
        let v = mb.generalized_velocity();
        let mut velocity = [0.0; 6];
        for (k, x) in velocity.iter_mut().enumerate().take(l.kind.nv()) {
            *x = to_f64(v[a + k]);
        }
        AccelFrame {
            rotation: quat(joint.joint_rot()),
            velocity,
        }
    }

    /// Joint velocities q̇ in plume's coordinates (nv entries): a ball or free joint's
    /// velocity in the child frame, converted from rapier's (parent-side joint frame;
    /// see the mapping doc).
    pub fn qd(&self, id: RapierId) -> Vec<f64> {
        let mut out = Vec::new();
        self.qd_into(id, &mut out);
        out
    }

    /// [`RapierWorld::qd`] written over `out` (its capacity reused).
    fn qd_into(&self, id: RapierId, out: &mut Vec<f64>) {
        out.clear();
        let Some(a) = self.art(id) else {
            return;
        };
        let mb = &self.physics.multibody_joints[a.multibody];
        let v = mb.generalized_velocity();
        out.resize(a.model.nv, 0.0);
        for l in &a.links {
            let (Some(i), Some(at)) = (l.v_index, l.assembly) else {
                continue;
            };
            if l.kind.is_multi() {
                let s = Self::joint_state(mb, l);
                let n = l.kind.nv();
                let plume = rapier_to_plume_velocity(l.kind, s.rotation, &s.velocity);
                out[i..i + n].copy_from_slice(&plume[..n]);
            } else {
                out[i] = to_f64(v[at]);
            }
        }
    }

    /// Joint accelerations q̈ in plume's coordinates (nv entries): from the last
    /// substep of the last [`RapierWorld::step`] (rapier's `(M + h·K)⁻¹·f`, implicit in
    /// the velocity products), or the state's own q̈ after [`RapierWorld::forward`].
    ///
    /// A ball or free joint's q̈ is converted from rapier's coordinates at the state of
    /// the start of the last step (the state it was computed at, with one substep): the
    /// angular part is Rᵀ·ω̇, the linear part of a free joint Rᵀ·p̈ − ω × v (plume's v
    /// is in the child frame, which turns). Zeros before the first step.
    pub fn qdd(&self, id: RapierId) -> Vec<f64> {
        let mut out = Vec::new();
        self.qdd_into(id, &mut out);
        out
    }

    /// [`RapierWorld::qdd`] written over `out` (its capacity reused).
    fn qdd_into(&self, id: RapierId, out: &mut Vec<f64>) {
        out.clear();
        let Some(a) = self.art(id) else {
            return;
        };
        let mb = &self.physics.multibody_joints[a.multibody];
        let acc = mb.generalized_acceleration();
        out.resize(a.model.nv, 0.0);
        for (k, l) in a.links.iter().enumerate() {
            let (Some(i), Some(at)) = (l.v_index, l.assembly) else {
                continue;
            };
            if l.kind.is_multi() {
                let Some(frames) = &a.accel_frames else {
                    continue;
                };
                let n = l.kind.nv();
                let mut r = [0.0; 6];
                for (j, x) in r.iter_mut().enumerate().take(n) {
                    *x = to_f64(acc[at + j]);
                }
                let f = frames[k];
                let plume = rapier_to_plume_qdd(l.kind, f.rotation, &f.velocity, &r);
                out[i..i + n].copy_from_slice(&plume[..n]);
            } else {
                out[i] = to_f64(acc[at]);
            }
        }
    }

    /// Applied joint forces τ (nv entries).
    pub fn tau(&self, id: RapierId) -> Vec<f64> {
        self.art(id).map_or(Vec::new(), |a| a.tau.clone())
    }

    fn check(
        &self,
        id: RapierId,
        quantity: &'static str,
        v: &[f64],
        expected: usize,
    ) -> Result<(), RapierError> {
        self.art(id).ok_or(RapierError::NotFound(id.0))?;
        if v.len() != expected {
            return Err(RapierError::Length {
                quantity,
                expected,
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

    /// Set an articulation's q (nq entries) and q̇ (nv entries), in plume's coordinates,
    /// and update its link poses.
    ///
    /// 1-dof joints land on q exactly. A ball or free joint's quaternion must have unit
    /// norm to 1e-6 (as plume asks) and is normalised; rapier keeps a rotation only as
    /// its own joint rotation, reached from the identity through `exp(θ)`, so its q
    /// reads back within a few ulp, with the sign it was given. Its q̇ is converted to
    /// rapier's frame at that rotation, and reads back to round-off.
    pub fn set_state(&mut self, id: RapierId, q: &[f64], qd: &[f64]) -> Result<(), RapierError> {
        let (nq, nv) = (self.nq(id), self.nv(id));
        self.check(id, "q", q, nq)?;
        self.check(id, "qd", qd, nv)?;
        let a = &self.articulations[id.0];
        for (l, m) in a.links.iter().zip(&a.model.links) {
            if !l.kind.is_multi() {
                continue;
            }
            let i = l.q_index.expect("moving") + if l.kind == JointKind::Free { 3 } else { 0 };
            let norm = DQuat::from_slice(&q[i..i + 4]).length();
            if (norm - 1.0).abs() > 1e-6 {
                return Err(RapierError::NotUnit {
                    link: m.name.clone(),
                    norm,
                });
            }
        }
        let q_now = self.q(id);
        let a = &self.articulations[id.0];
        let physics = &mut self.physics;
        let mb = physics
            .multibody_joints
            .get_multibody_mut(a.multibody)
            .expect("built multibody");
        let n = mb.ndofs();
        // 1-dof joints: back to zero, then out to q, so each coordinate lands on q
        // exactly (x + (−x) = 0 and 0 + q = q), which a single q − q_now would not
        // promise.
        let mut disp = vec![0.0 as Real; n];
        let one_dof = || a.links.iter().filter(|l| l.kind.nv() == 1);
        for l in one_dof() {
            disp[l.assembly.expect("moving")] = -(q_now[l.q_index.expect("moving")] as Real);
        }
        mb.apply_displacements(&disp);
        for l in one_dof() {
            disp[l.assembly.expect("moving")] = q[l.q_index.expect("moving")] as Real;
        }
        mb.apply_displacements(&disp);
        {
            let mut v = mb.generalized_velocity_mut();
            for l in one_dof() {
                v[l.assembly.expect("moving")] = qd[l.v_index.expect("moving")] as Real;
            }
        }
        // Ball and free joints: a fresh joint (identity rotation, zero coordinates)
        // displaced by [x, y, z] and the rotation vector of the quaternion.
        for l in a.links.iter().filter(|l| l.kind.is_multi()) {
            let (iq, iv) = (l.q_index.expect("moving"), l.v_index.expect("moving"));
            let free = l.kind == JointKind::Free;
            let o = if free { 3 } else { 0 };
            let target = DQuat::from_slice(&q[iq + o..iq + o + 4]).normalize();
            let theta = rotation_vector(target);
            let mut d = [0.0 as Real; 6];
            if free {
                for k in 0..3 {
                    d[k] = q[iq + k] as Real;
                }
            }
            for k in 0..3 {
                d[o + k] = theta[k] as Real;
            }
            let link = mb.link_mut(l.link_id).expect("built link");
            let old = link.joint;
            link.joint = MultibodyJoint::new(old.data, old.kinematic);
            link.joint.apply_displacement(&d);
            let r = quat(link.joint.joint_rot());
            let vr = plume_to_rapier_velocity(l.kind, r, &qd[iv..iv + l.kind.nv()]);
            let at = l.assembly.expect("moving");
            let mut v = mb.generalized_velocity_mut();
            for (k, x) in vr.iter().enumerate().take(l.kind.nv()) {
                v[at + k] = *x as Real;
            }
        }
        mb.forward_kinematics(&physics.bodies, true);
        mb.update_rigid_bodies(&mut physics.bodies, true);
        Ok(())
    }

    /// Set an articulation's applied joint forces τ (nv entries, plume's coordinates:
    /// a ball joint's torque and a free joint's force and torque in the child frame).
    pub fn set_tau(&mut self, id: RapierId, tau: &[f64]) -> Result<(), RapierError> {
        self.check(id, "tau", tau, self.nv(id))?;
        self.articulations[id.0].tau = tau.to_vec();
        Ok(())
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
        let mut out = Vec::new();
        self.link_poses_into(id, &mut out);
        out
    }

    /// [`RapierWorld::link_poses`] written over `out` (its capacity reused).
    fn link_poses_into(&self, id: RapierId, out: &mut Vec<Placement>) {
        out.clear();
        let Some(a) = self.art(id) else {
            return;
        };
        out.extend(a.links.iter().map(|l| {
            let p = self.physics.bodies[l.body].position();
            let r = p.rotation;
            let q = DQuat::from_xyzw(to_f64(r.x), to_f64(r.y), to_f64(r.z), to_f64(r.w));
            let t = p.translation;
            Placement {
                rotation: DMat3::from_quat(q),
                translation: DVec3::new(to_f64(t.x), to_f64(t.y), to_f64(t.z)),
            }
        }));
    }

    /// Kinetic and potential energy of an articulation at rapier's q, q̇, evaluated with
    /// plume's [`reference::energy`] so that both engines are measured by one formula.
    pub fn energy(&self, id: RapierId) -> Energy {
        self.art(id).map_or(Energy::default(), |a| {
            reference::energy(&a.model, self.gravity, &self.q(id), &self.qd(id))
        })
    }

    /// Total linear and angular momentum of an articulation at rapier's q, q̇ (world
    /// frame, about the world origin), by plume's [`reference::momentum`].
    pub fn momentum(&self, id: RapierId) -> (DVec3, DVec3) {
        self.art(id).map_or((DVec3::ZERO, DVec3::ZERO), |a| {
            reference::momentum(&a.model, &self.q(id), &self.qd(id))
        })
    }
}

/// A rapier articulation read as plume reads its own: q, q̇, q̈, τ in plume's coordinates
/// and the link poses of rapier's bodies, with energy and momentum by plume's formula.
impl FrameSource for RapierWorld {
    type Id = RapierId;

    fn time(&self) -> f64 {
        RapierWorld::time(self)
    }

    fn gravity(&self) -> DVec3 {
        self.gravity
    }

    fn model(&self, id: RapierId) -> ArticulationModel {
        RapierWorld::model(self, id)
            .expect("an articulation of this world")
            .clone()
    }

    fn read_joints(&self, id: RapierId, frame: &mut Frame) {
        self.q_into(id, &mut frame.q);
        self.qd_into(id, &mut frame.qd);
        self.qdd_into(id, &mut frame.qdd);
        frame.tau.clear();
        if let Some(a) = self.art(id) {
            frame.tau.extend_from_slice(&a.tau);
        }
    }

    fn read_link_poses(&self, id: RapierId, out: &mut Vec<Placement>) -> bool {
        self.link_poses_into(id, out);
        true
    }
}
