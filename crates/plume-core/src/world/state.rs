//! An articulation's state through the world: reading q, q̇, q̈, τ (from the chain
//! groups while they are ahead of the ECS) and writing q, q̇, τ.

use super::World;
use crate::chain::ChainState;
use crate::components::{
    ArticulationId, ChainSlot, JointAcceleration, JointForce, JointPosition, JointVelocity,
    MultiJointForce, MultiJointState,
};
use crate::ecs::{Entity, Registry};
use crate::error::StateError;
use crate::frame::{Frame, FrameSource};
use crate::joint::{lie, JointKind, Placement};
use crate::model::ArticulationModel;
use crate::reference::{self, Energy};
use glam::DVec3;

/// Where one state array (q, q̇ or q̈) of a link lives: `count(kind)` values, in the
/// groups' array `rows` from row `first`, or in a 1-dof link's component (`one`) or a
/// multi-dof link's state (`multi`).
pub(super) struct StateArray {
    count: fn(JointKind) -> usize,
    rows: fn(&ChainState) -> &[f64],
    first: fn(&ChainSlot) -> u32,
    one: fn(&Registry, Entity) -> f64,
    multi: fn(&MultiJointState) -> &[f64],
}

impl StateArray {
    const Q: Self = Self {
        count: JointKind::nq,
        rows: |s| &s.q,
        first: |s| s.q,
        one: |r, e| r.get::<JointPosition>(e).map_or(0.0, |c| c.0),
        multi: |m| &m.q,
    };
    const QD: Self = Self {
        count: JointKind::nv,
        rows: |s| &s.qd,
        first: |s| s.v,
        one: |r, e| r.get::<JointVelocity>(e).map_or(0.0, |c| c.0),
        multi: |m| &m.qd,
    };
    const QDD: Self = Self {
        count: JointKind::nv,
        rows: |s| &s.qdd,
        first: |s| s.v,
        one: |r, e| r.get::<JointAcceleration>(e).map_or(0.0, |c| c.0),
        multi: |m| &m.qdd,
    };
}

impl World {
    /// One state array of an articulation over `out`: per moving link,
    /// `count(kind)` values from the groups while they are ahead of the ECS, else from
    /// its components.
    pub(super) fn read_state(&self, id: ArticulationId, array: &StateArray, out: &mut Vec<f64>) {
        out.clear();
        for e in self.moving_links(id) {
            let n = (array.count)(self.kind(e));
            if self.ecs_stale {
                let slot = self
                    .registry
                    .get::<ChainSlot>(e)
                    .expect("a link has a slot");
                let g = &self.groups[slot.group as usize];
                let lanes = g.layout.lanes;
                let values = (array.rows)(&g.state);
                let first = (array.first)(slot) as usize;
                out.extend((0..n).map(|c| values[first + c * lanes]));
            } else if let Some(m) = self.registry.get::<MultiJointState>(e) {
                out.extend_from_slice(&(array.multi)(m)[..n]);
            } else {
                out.push((array.one)(&self.registry, e));
            }
        }
    }

    /// Joint configuration q (nq entries, joint after joint; quaternions
    /// `[qx, qy, qz, qw]`).
    pub fn q(&self, id: ArticulationId) -> Vec<f64> {
        let mut out = Vec::new();
        self.q_into(id, &mut out);
        out
    }

    /// [`World::q`] written over `out` (its capacity reused).
    pub(crate) fn q_into(&self, id: ArticulationId, out: &mut Vec<f64>) {
        self.read_state(id, &StateArray::Q, out);
    }

    /// Joint velocities q̇ (nv entries).
    pub fn qd(&self, id: ArticulationId) -> Vec<f64> {
        let mut out = Vec::new();
        self.qd_into(id, &mut out);
        out
    }

    /// [`World::qd`] written over `out` (its capacity reused).
    pub(crate) fn qd_into(&self, id: ArticulationId, out: &mut Vec<f64>) {
        self.read_state(id, &StateArray::QD, out);
    }

    /// Joint accelerations q̈ from the last step or [`World::forward`] (nv entries).
    pub fn qdd(&self, id: ArticulationId) -> Vec<f64> {
        let mut out = Vec::new();
        self.qdd_into(id, &mut out);
        out
    }

    /// [`World::qdd`] written over `out` (its capacity reused).
    pub(crate) fn qdd_into(&self, id: ArticulationId, out: &mut Vec<f64>) {
        self.read_state(id, &StateArray::QDD, out);
    }

    /// Write the groups' q, q̇, q̈ back into the ECS components if they are ahead of
    /// it. Every `World` method that reads or writes the ECS does this first
    /// ([`World::registry`] included), so calling it is never needed for correctness;
    /// it only moves the copy's cost to a moment of the caller's choosing.
    pub fn sync(&mut self) {
        self.flush_tau();
        if self.ecs_stale {
            self.systems.scatter_state(&mut self.registry, &self.groups);
            self.ecs_stale = false;
        }
    }

    /// Commanded joint forces τ (nv entries; 0 where a joint has no force component):
    /// what was set, before an [`EffortLimit`] clamps what the joint applies.
    pub fn tau(&self, id: ArticulationId) -> Vec<f64> {
        let mut out = Vec::new();
        self.tau_into(id, &mut out);
        out
    }

    /// [`World::tau`] written over `out` (its capacity reused).
    pub(crate) fn tau_into(&self, id: ArticulationId, out: &mut Vec<f64>) {
        out.clear();
        if let Some(tau) = self.pending_tau_of(id) {
            out.extend_from_slice(tau);
            return;
        }
        for e in self.moving_links(id) {
            let nv = self.kind(e).nv();
            if let Some(t) = self.registry.get::<MultiJointForce>(e) {
                out.extend_from_slice(&t.0[..nv]);
            } else if nv > 1 {
                out.extend(std::iter::repeat_n(0.0, nv));
            } else {
                out.push(self.registry.get::<JointForce>(e).map_or(0.0, |c| c.0));
            }
        }
    }

    /// Check `v` against the articulation (`nq` or `nv` entries, all finite) and
    /// split it per moving link.
    pub(super) fn check_values(
        &self,
        id: ArticulationId,
        quantity: &'static str,
        v: &[f64],
        count: fn(JointKind) -> usize,
    ) -> Result<Vec<(Entity, std::ops::Range<usize>)>, StateError> {
        if id.index() >= self.articulations.len() {
            return Err(StateError::NotFound(format!(
                "no articulation {}",
                id.index()
            )));
        }
        let mut links = Vec::new();
        let mut at = 0;
        for e in self.moving_links(id) {
            let n = count(self.kind(e));
            links.push((e, at..at + n));
            at += n;
        }
        if v.len() != at {
            return Err(StateError::Length {
                quantity,
                expected: at,
                got: v.len(),
            });
        }
        if let Some(index) = v.iter().position(|x| !x.is_finite()) {
            return Err(StateError::NonFinite {
                quantity,
                index,
                value: v[index],
            });
        }
        Ok(links)
    }

    /// The multi-dof state of `e`, for an update.
    pub(super) fn multi_state(&self, e: Entity) -> MultiJointState {
        self.registry
            .get::<MultiJointState>(e)
            .copied()
            .unwrap_or_default()
    }

    /// Set the joint configuration (nq entries). Each quaternion must have unit norm
    /// to 1e-6 and is normalised; the world is unchanged on error.
    pub fn set_q(&mut self, id: ArticulationId, q: &[f64]) -> Result<(), StateError> {
        let links = self.check_values(id, "q", q, JointKind::nq)?;
        let mut values = q.to_vec();
        for (e, r) in &links {
            if self.kind(*e).is_multi() {
                let quat = &mut values[r.end - 4..r.end];
                lie::normalize_input(quat).map_err(|norm| StateError::NotUnit {
                    quantity: "q",
                    link: self.name_of(*e),
                    index: r.end - 4,
                    norm,
                })?;
            }
        }
        for (e, r) in links {
            if self.kind(e).is_multi() {
                let mut m = self.multi_state(e);
                m.q[..r.len()].copy_from_slice(&values[r]);
                self.insert(e, m);
            } else {
                self.insert(e, JointPosition(values[r.start]));
            }
        }
        self.place_followers(id);
        Ok(())
    }

    /// Set joint velocities (nv entries).
    pub fn set_qd(&mut self, id: ArticulationId, qd: &[f64]) -> Result<(), StateError> {
        for (e, r) in self.check_values(id, "qd", qd, JointKind::nv)? {
            if self.kind(e).is_multi() {
                let mut m = self.multi_state(e);
                m.qd[..r.len()].copy_from_slice(&qd[r]);
                self.insert(e, m);
            } else {
                self.insert(e, JointVelocity(qd[r.start]));
            }
        }
        self.place_followers(id);
        Ok(())
    }

    /// Set applied joint forces (nv entries). Joints without a force component get
    /// one (a structural change: the chains are rebuilt at the next step).
    pub fn set_tau(&mut self, id: ArticulationId, tau: &[f64]) -> Result<(), StateError> {
        for (e, r) in self.check_values(id, "tau", tau, JointKind::nv)? {
            if self.kind(e).is_multi() {
                let mut t = [0.0; 6];
                t[..r.len()].copy_from_slice(&tau[r]);
                self.insert_tau(e, MultiJointForce(t));
            } else {
                self.insert_tau(e, JointForce(tau[r.start]));
            }
        }
        Ok(())
    }

    /// A snapshot of an articulation, for the reference algorithms.
    ///
    /// # Panics
    /// If `id` is not an articulation of this world.
    pub fn model(&self, id: ArticulationId) -> ArticulationModel {
        ArticulationModel::from_registry(&self.registry, &self.articulations[id.index()])
            .expect("links spawned by this world carry every required component")
    }

    /// Kinetic and potential energy of an articulation at its current state.
    pub fn energy(&self, id: ArticulationId) -> Energy {
        reference::energy(&self.model(id), self.gravity, &self.q(id), &self.qd(id))
    }

    /// Total linear and angular momentum of an articulation at its current state, in
    /// world coordinates about the world origin: `(linear, angular)`. Constant in
    /// time without gravity, joint forces on a root joint bolted to the world, or
    /// external forces.
    pub fn momentum(&self, id: ArticulationId) -> (DVec3, DVec3) {
        reference::momentum(&self.model(id), &self.q(id), &self.qd(id))
    }

    /// World poses of every link frame of an articulation (parent-before-child).
    pub fn link_poses(&self, id: ArticulationId) -> Vec<Placement> {
        reference::forward_kinematics(&self.model(id), &self.q(id))
    }
}

impl FrameSource for World {
    type Id = ArticulationId;

    fn time(&self) -> f64 {
        self.time
    }

    fn gravity(&self) -> DVec3 {
        self.gravity
    }

    fn model(&self, id: ArticulationId) -> ArticulationModel {
        World::model(self, id)
    }

    fn read_joints(&self, id: ArticulationId, frame: &mut Frame) {
        self.q_into(id, &mut frame.q);
        self.qd_into(id, &mut frame.qd);
        self.qdd_into(id, &mut frame.qdd);
        self.tau_into(id, &mut frame.tau);
    }
}
