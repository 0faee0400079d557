//! A read-only snapshot of one articulation, in parent-before-child order.
//!
//! The reference algorithms ([`crate::reference`]) and the chain builder read this,
//! never the ECS directly. It is built from the ECS on demand
//! ([`crate::World::model`]), so it is never stale when you ask for it.

use crate::components::{
    Body, JointArmature, JointDamping, JointForce, JointSpring, LinkName, ParentLink,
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
    /// Index of this joint's degree of freedom in q, or `None` for a fixed joint.
    pub dof: Option<usize>,
    /// Applied joint force, if the component exists.
    pub tau: Option<f64>,
    /// Viscous damping, if the component exists.
    pub damping: Option<f64>,
    /// Joint spring, if the component exists.
    pub spring: Option<JointSpring>,
    /// Armature, if the component exists.
    pub armature: Option<f64>,
}

/// A snapshot of one articulation: its links parent-before-child.
#[derive(Clone, Debug, PartialEq)]
pub struct ArticulationModel {
    /// Links, each after its parent.
    pub links: Vec<ModelLink>,
    /// Number of degrees of freedom (moving joints).
    pub dof: usize,
}

impl ArticulationModel {
    /// Read the articulation whose links are `entities` (parent-before-child) from
    /// the ECS. Returns `None` if an entity lacks a required component or a parent is
    /// not listed before its child.
    pub(crate) fn from_registry(reg: &Registry, entities: &[Entity]) -> Option<Self> {
        let mut links: Vec<ModelLink> = Vec::with_capacity(entities.len());
        let mut dof = 0;
        for &e in entities {
            let joint = *reg.get::<Joint>(e)?;
            let parent = match reg.get::<ParentLink>(e)?.0 {
                None => None,
                Some(p) => Some(links.iter().position(|l| l.entity == p)?),
            };
            let has_dof = joint.kind.dof() == 1;
            links.push(ModelLink {
                name: reg.get::<LinkName>(e)?.0.clone(),
                entity: e,
                parent,
                joint,
                body: *reg.get::<Body>(e)?,
                dof: has_dof.then_some(dof),
                tau: reg.get::<JointForce>(e).map(|c| c.0),
                damping: reg.get::<JointDamping>(e).map(|c| c.0),
                spring: reg.get::<JointSpring>(e).copied(),
                armature: reg.get::<JointArmature>(e).map(|c| c.0),
            });
            dof += usize::from(has_dof);
        }
        Some(Self { links, dof })
    }

    /// The passive joint forces in dof order: `−c·q̇ − k·(q − rest)` per joint.
    pub fn passive_forces(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.dof];
        for l in &self.links {
            let Some(j) = l.dof else { continue };
            if let Some(c) = l.damping {
                out[j] -= c * qd[j];
            }
            if let Some(s) = l.spring {
                out[j] -= s.stiffness * (q[j] - s.rest);
            }
        }
        out
    }

    /// The applied joint forces τ in dof order (0 where a joint has none).
    pub fn applied_forces(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.dof];
        for l in &self.links {
            if let (Some(j), Some(t)) = (l.dof, l.tau) {
                out[j] = t;
            }
        }
        out
    }
}
