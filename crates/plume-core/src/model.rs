//! A read-only snapshot of one articulation, in parent-before-child order.
//!
//! The reference algorithms ([`crate::reference`]) and the chain builder read this,
//! never the ECS directly. It is built from the ECS on demand
//! ([`crate::World::model`]), so it is never stale when you ask for it.

use crate::components::{
    Body, EffortLimit, ExternalForce, JointArmature, JointDamping, JointForce, JointLimit,
    JointSpring, LinkName, MultiJointDamping, MultiJointForce, ParentLink,
};
use crate::ecs::{Entity, Registry};
use crate::joint::Joint;

/// One link of an [`ArticulationModel`].
#[derive(Clone, Debug, PartialEq)]
pub struct ModelLink {
    /// The link's name.
    pub name: String,
    /// The link's entity in the world's ECS.
    pub entity: Entity,
    /// Index of the parent link in [`ArticulationModel::links`], `None` for the world.
    pub parent: Option<usize>,
    /// The inboard joint (axis unit length).
    pub joint: Joint,
    /// The rigid body.
    pub body: Body,
    /// Index of the joint's first configuration coordinate in q (`joint.kind.nq()`
    /// entries), `None` for a fixed joint.
    pub q_index: Option<usize>,
    /// Index of the joint's first velocity coordinate in q̇, q̈ and τ
    /// (`joint.kind.nv()` entries), `None` for a fixed joint.
    pub v_index: Option<usize>,
    /// Applied joint force per velocity coordinate, if the component exists.
    pub tau: Option<Vec<f64>>,
    /// Viscous damping per velocity coordinate, if the component exists.
    pub damping: Option<Vec<f64>>,
    /// Joint spring (1-dof joints), if the component exists.
    pub spring: Option<JointSpring>,
    /// Armature (1-dof joints), if the component exists.
    pub armature: Option<f64>,
    /// Joint limit (1-dof joints), if the component exists. The reference algorithms
    /// leave it out: a stop is a force of the step ([`crate::JointLimit`]).
    pub limit: Option<JointLimit>,
    /// Effort limit (1-dof joints), if the component exists: `tau` is what was
    /// commanded, [`ArticulationModel::applied_forces`] what the joint applies.
    pub effort: Option<f64>,
    /// External force on the link, if the component exists.
    pub external: Option<ExternalForce>,
}

impl ModelLink {
    /// The range of this joint's coordinates in q.
    pub fn q_range(&self) -> std::ops::Range<usize> {
        let i = self.q_index.unwrap_or(0);
        i..i + self.joint.kind.nq()
    }

    /// The range of this joint's coordinates in q̇, q̈ and τ.
    pub fn v_range(&self) -> std::ops::Range<usize> {
        let i = self.v_index.unwrap_or(0);
        i..i + self.joint.kind.nv()
    }
}

/// A snapshot of one articulation: its links parent-before-child.
#[derive(Clone, Debug, PartialEq)]
pub struct ArticulationModel {
    /// Links, each after its parent.
    pub links: Vec<ModelLink>,
    /// Length of q (configuration coordinates).
    pub nq: usize,
    /// Length of q̇, q̈ and τ (degrees of freedom).
    pub nv: usize,
}

impl ArticulationModel {
    /// Read the articulation whose links are `entities` (parent-before-child) from
    /// the ECS. Returns `None` if an entity lacks a required component or a parent is
    /// not listed before its child.
    pub(crate) fn from_registry(reg: &Registry, entities: &[Entity]) -> Option<Self> {
        let mut links: Vec<ModelLink> = Vec::with_capacity(entities.len());
        let (mut nq, mut nv) = (0, 0);
        for &e in entities {
            let joint = *reg.get::<Joint>(e)?;
            let parent = match reg.get::<ParentLink>(e)?.0 {
                None => None,
                Some(p) => Some(links.iter().position(|l| l.entity == p)?),
            };
            let (kq, kv) = (joint.kind.nq(), joint.kind.nv());
            let moving = kv > 0;
            let per_dof = |multi: Option<[f64; 6]>, one: Option<f64>| {
                multi.map(|m| m[..kv].to_vec()).or(one.map(|x| vec![x]))
            };
            links.push(ModelLink {
                name: reg.get::<LinkName>(e)?.0.clone(),
                entity: e,
                parent,
                joint,
                body: *reg.get::<Body>(e)?,
                q_index: moving.then_some(nq),
                v_index: moving.then_some(nv),
                tau: per_dof(
                    reg.get::<MultiJointForce>(e).map(|c| c.0),
                    reg.get::<JointForce>(e).map(|c| c.0),
                ),
                damping: per_dof(
                    reg.get::<MultiJointDamping>(e).map(|c| c.0),
                    reg.get::<JointDamping>(e).map(|c| c.0),
                ),
                spring: reg.get::<JointSpring>(e).copied(),
                armature: reg.get::<JointArmature>(e).map(|c| c.0),
                limit: reg.get::<JointLimit>(e).copied(),
                effort: reg.get::<EffortLimit>(e).map(|c| c.0),
                external: reg.get::<ExternalForce>(e).copied(),
            });
            nq += kq;
            nv += kv;
        }
        Some(Self { links, nq, nv })
    }

    /// Whether some link has an external force.
    pub fn has_external_forces(&self) -> bool {
        self.links.iter().any(|l| l.external.is_some())
    }

    /// The passive joint forces per velocity coordinate: `−c·q̇ − k·(q − rest)` per
    /// joint (springs on 1-dof joints only).
    pub fn passive_forces(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.nv];
        for l in &self.links {
            let Some(j) = l.v_index else { continue };
            if let Some(c) = &l.damping {
                for (k, c) in c.iter().enumerate() {
                    out[j + k] -= c * qd[j + k];
                }
            }
            if let (Some(s), Some(iq)) = (l.spring, l.q_index) {
                out[j] -= s.stiffness * (q[iq] - s.rest);
            }
        }
        out
    }

    /// The applied joint forces τ per velocity coordinate (0 where a joint has none),
    /// clamped to each joint's effort limit as the passes apply them.
    pub fn applied_forces(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.nv];
        for l in &self.links {
            if let (Some(j), Some(t)) = (l.v_index, &l.tau) {
                out[j..j + t.len()].copy_from_slice(t);
                if let Some(e) = l.effort {
                    out[j] = out[j].clamp(-e, e); // effort limits are on 1-dof joints
                }
            }
        }
        out
    }
}
