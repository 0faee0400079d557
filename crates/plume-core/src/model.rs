//! A read-only snapshot of one articulation, in parent-before-child order.
//!
//! The reference algorithms ([`crate::reference`]) and the chain builder read this,
//! never the ECS directly. It is built from the ECS on demand
//! ([`crate::World::model`]), so it is never stale when you ask for it.

use crate::components::{
    Body, EffortLimit, ExternalForce, JointArmature, JointDamping, JointForce, JointLimit,
    JointSpring, LinkName, Mimic, MultiJointDamping, MultiJointForce, ParentLink,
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
    /// The joint this one follows, if it is a mimic joint ([`Mimic`]); its `q_index`
    /// and `v_index` are then `None`: it is not a degree of freedom.
    pub mimic: Option<ModelMimic>,
}

/// A mimic joint resolved to its first leader that is no follower:
/// `q = multiplier·q_leader + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelMimic {
    /// Index of the leader's link in [`ArticulationModel::links`].
    pub leader: usize,
    /// The product of the multipliers along the way.
    pub multiplier: f64,
    /// The offset composed along the way.
    pub offset: f64,
}

impl ModelLink {
    /// The range of this joint's coordinates in q (empty for a fixed or mimic joint).
    pub fn q_range(&self) -> std::ops::Range<usize> {
        self.q_index.map_or(0..0, |i| i..i + self.joint.kind.nq())
    }

    /// The range of this joint's coordinates in q̇, q̈ and τ (empty for a fixed or mimic
    /// joint).
    pub fn v_range(&self) -> std::ops::Range<usize> {
        self.v_index.map_or(0..0, |i| i..i + self.joint.kind.nv())
    }
}

/// A snapshot of one articulation: its links parent-before-child.
#[derive(Clone, Debug, PartialEq)]
pub struct ArticulationModel {
    /// Links, each after its parent.
    pub links: Vec<ModelLink>,
    /// Length of q (configuration coordinates; mimic joints have none).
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
        let mut leaders = Vec::new();
        for &e in entities {
            let joint = *reg.get::<Joint>(e)?;
            let parent = match reg.get::<ParentLink>(e)?.0 {
                None => None,
                Some(p) => Some(links.iter().position(|l| l.entity == p)?),
            };
            let mimic = reg.get::<Mimic>(e).copied();
            leaders.push(mimic);
            let (kq, kv) = match mimic {
                Some(_) => (0, 0), // not a degree of freedom
                None => (joint.kind.nq(), joint.kind.nv()),
            };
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
                mimic: None,
            });
            nq += kq;
            nv += kv;
        }
        // Each follower's first leader that is no follower (checked acyclic when added):
        // q = m₁·(m₂·q_r + o₂) + o₁.
        for i in 0..links.len() {
            let Some(first) = leaders[i] else { continue };
            let index = |e: Entity| links.iter().position(|l| l.entity == e);
            let mut m = ModelMimic {
                leader: index(first.leader)?,
                multiplier: first.multiplier,
                offset: first.offset,
            };
            while let Some(next) = leaders[m.leader] {
                m = ModelMimic {
                    leader: index(next.leader)?,
                    multiplier: m.multiplier * next.multiplier,
                    offset: m.multiplier * next.offset + m.offset,
                };
            }
            links[i].mimic = Some(m);
        }
        Some(Self { links, nq, nv })
    }

    /// Whether some joint is a mimic joint.
    pub fn has_mimic(&self) -> bool {
        self.links.iter().any(|l| l.mimic.is_some())
    }

    /// The same tree with every mimic joint a degree of freedom of its own (indices
    /// renumbered over all moving joints): the full model whose `q` is
    /// [`Self::full_q`]. The model itself when it has no mimic joint.
    pub fn without_mimic(&self) -> ArticulationModel {
        let mut links = self.links.clone();
        let (mut nq, mut nv) = (0, 0);
        for l in &mut links {
            l.mimic = None;
            let moving = l.joint.kind.nv() > 0;
            l.q_index = moving.then_some(nq);
            l.v_index = moving.then_some(nv);
            nq += l.joint.kind.nq();
            nv += l.joint.kind.nv();
        }
        ArticulationModel { links, nq, nv }
    }

    /// The full model's configuration ([`Self::without_mimic`]) for `q`: each mimic
    /// joint at `multiplier·q_leader + offset`.
    pub fn full_q(&self, q: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(q.len());
        self.full_q_into(q, &mut out);
        out
    }

    /// [`Self::full_q`] written over `out` (its capacity reused).
    pub fn full_q_into(&self, q: &[f64], out: &mut Vec<f64>) {
        self.expand(q, |l| l.q_range(), |m, x| m.multiplier * x + m.offset, out);
    }

    /// `G·v`: the full model's velocity (or acceleration) for `v`, each mimic joint's
    /// `multiplier·v_leader`.
    pub fn full_v(&self, v: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(v.len());
        self.full_v_into(v, &mut out);
        out
    }

    /// [`Self::full_v`] written over `out` (its capacity reused).
    pub fn full_v_into(&self, v: &[f64], out: &mut Vec<f64>) {
        self.expand(v, |l| l.v_range(), |m, x| m.multiplier * x, out);
    }

    /// The full model's joint forces for `tau`: a mimic joint applies none of its own.
    pub fn full_tau(&self, tau: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(tau.len());
        self.full_tau_into(tau, &mut out);
        out
    }

    /// [`Self::full_tau`] written over `out` (its capacity reused).
    pub fn full_tau_into(&self, tau: &[f64], out: &mut Vec<f64>) {
        self.expand(tau, |l| l.v_range(), |_, _| 0.0, out);
    }

    fn expand(
        &self,
        x: &[f64],
        range: fn(&ModelLink) -> std::ops::Range<usize>,
        follow: fn(&ModelMimic, f64) -> f64,
        out: &mut Vec<f64>,
    ) {
        out.clear();
        for l in &self.links {
            match &l.mimic {
                Some(m) => out.push(follow(m, x[range(&self.links[m.leader]).start])),
                None if l.joint.kind.nv() > 0 => out.extend_from_slice(&x[range(l)]),
                None => {}
            }
        }
    }

    /// `Gᵀ·f`: a generalised force of the full model ([`Self::without_mimic`]) as the
    /// independent joints feel it (a mimic joint's share goes to its leader,
    /// times the multiplier).
    pub fn reduce_force(&self, f: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.nv];
        let mut at = 0;
        for l in &self.links {
            let n = l.joint.kind.nv();
            match (&l.mimic, l.v_index) {
                (Some(m), _) => {
                    let j = self.links[m.leader].v_index.expect("a leader is a dof");
                    out[j] += m.multiplier * f[at];
                }
                (None, Some(j)) => {
                    for k in 0..n {
                        out[j + k] += f[at + k];
                    }
                }
                (None, None) => {}
            }
            at += n;
        }
        out
    }

    /// Whether some link has an external force.
    pub fn has_external_forces(&self) -> bool {
        self.links.iter().any(|l| l.external.is_some())
    }

    /// The passive joint forces per velocity coordinate: `−c·q̇ − k·(q − rest)` per
    /// joint (springs on 1-dof joints only).
    pub fn passive_forces(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        if self.has_mimic() {
            let full = self.without_mimic();
            return self.reduce_force(&full.passive_forces(&self.full_q(q), &self.full_v(qd)));
        }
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
