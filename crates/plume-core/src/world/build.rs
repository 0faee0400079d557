//! Building a world: spawning articulations into the ECS, and looking their links,
//! names and sizes up.

use super::{World, BYTES_PER_LINK};
use crate::articulation::ArticulationSpec;
use crate::components::{
    ArticulationId, ChainSlot, EffortLimit, JointAcceleration, JointArmature, JointDamping,
    JointForce, JointPosition, JointVelocity, LinkName, Member, Mimic, MultiJointDamping,
    MultiJointForce, MultiJointState, ParentLink,
};
use crate::ecs::Entity;
use crate::error::BuildError;
use crate::joint::{Joint, JointKind};

impl World {
    /// Add `count` copies of `spec`, as [`World::add_articulation`] does one at a
    /// time, after checking that they fit in memory: a batch too large is
    /// [`BuildError::TooLarge`] (with the world unchanged), not an abort halfway through
    /// building it. The check reserves, and at once frees, [`BYTES_PER_LINK`] per link
    /// of the batch: what a link costs once stepped (its ECS components, chain rows,
    /// scratch and integrator buffers; `tests/memory.rs` measures it) with room to spare.
    pub fn add_articulations(
        &mut self,
        spec: &ArticulationSpec,
        count: usize,
    ) -> Result<Vec<ArticulationId>, BuildError> {
        spec.validate()?;
        let links = spec.links.len();
        let bytes = count
            .checked_mul(links)
            .and_then(|n| n.checked_mul(BYTES_PER_LINK));
        let mut ids = Vec::new();
        let fits = bytes.is_some_and(|b| Vec::<u8>::new().try_reserve_exact(b).is_ok())
            && ids.try_reserve_exact(count).is_ok();
        if !fits {
            return Err(BuildError::TooLarge {
                count,
                links,
                bytes: bytes.unwrap_or(usize::MAX),
            });
        }
        for _ in 0..count {
            ids.push(self.add_articulation(spec)?);
        }
        Ok(ids)
    }

    /// Validate `spec` and spawn its links. A spec that fails validation leaves the
    /// world unchanged.
    pub fn add_articulation(
        &mut self,
        spec: &ArticulationSpec,
    ) -> Result<ArticulationId, BuildError> {
        let checked = spec.check()?;
        let mimics: Vec<(usize, usize)> = checked
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.mimic.map(|leader| (i, leader)))
            .collect();
        self.sync();
        let id = ArticulationId(self.articulations.len() as u32);
        let mut entities: Vec<Entity> = Vec::with_capacity(spec.links.len());
        for (link, c) in spec.links.iter().zip(checked) {
            let common = (
                LinkName(link.name.clone()),
                link.body,
                c.joint,
                ParentLink(c.parent.map(|p| entities[p])),
                Member(id),
                ChainSlot::default(),
            );
            // One bundle per kind of link, so that a plain link lands in its final
            // archetype at once; only the optional components move it afterwards.
            let (name, body, joint, parent, member, slot) = common;
            let e = match c.joint.kind {
                JointKind::Fixed => self
                    .registry
                    .spawn((name, body, joint, parent, member, slot)),
                JointKind::Revolute | JointKind::Prismatic => {
                    let state = (
                        JointPosition(c.q[0]),
                        JointVelocity(c.qd[0]),
                        JointAcceleration(0.0),
                    );
                    self.registry.spawn((
                        name, body, joint, parent, member, slot, state.0, state.1, state.2,
                    ))
                }
                JointKind::Spherical | JointKind::Free => {
                    let mut state = MultiJointState::default();
                    state.q[..c.q.len()].copy_from_slice(&c.q);
                    state.qd[..c.qd.len()].copy_from_slice(&c.qd);
                    self.registry
                        .spawn((name, body, joint, parent, member, slot, state))
                }
            };
            let multi = c.joint.kind.is_multi();
            let six = |v: &[f64]| {
                let mut a = [0.0; 6];
                a[..v.len()].copy_from_slice(v);
                a
            };
            match (c.tau, multi) {
                (Some(t), false) => self.insert(e, JointForce(t[0])),
                (Some(t), true) => self.insert(e, MultiJointForce(six(&t))),
                (None, _) => {}
            }
            match (c.damping, multi) {
                (Some(d), false) => self.insert(e, JointDamping(d[0])),
                (Some(d), true) => self.insert(e, MultiJointDamping(six(&d))),
                (None, _) => {}
            }
            if let Some(s) = link.spring {
                self.insert(e, s);
            }
            if let Some(a) = link.armature {
                self.insert(e, JointArmature(a));
            }
            if let Some(l) = link.limit {
                self.insert(e, l);
            }
            if let Some(effort) = link.effort {
                self.insert(e, EffortLimit(effort));
            }
            if let Some(x) = link.external {
                self.insert(e, x);
            }
            entities.push(e);
        }
        // Leaders may be listed after their followers.
        for (i, leader) in mimics {
            let m = spec.links[i].mimic.as_ref().expect("checked");
            let mimic = Mimic {
                leader: entities[leader],
                multiplier: m.multiplier,
                offset: m.offset,
            };
            self.insert(entities[i], mimic);
        }
        self.articulations.push(entities);
        self.place_followers(id);
        Ok(id)
    }

    /// Write each mimic joint's q and q̇ components where its leader puts it (the
    /// groups do so at every gather and step; this keeps the ECS right in between).
    pub(super) fn place_followers(&mut self, id: ArticulationId) {
        let links = &self.articulations[id.index()];
        if !links.iter().any(|&e| self.registry.has::<Mimic>(e)) {
            return;
        }
        let model = self.model(id);
        let (q, qd) = (model.full_q(&self.q(id)), model.full_v(&self.qd(id)));
        let full = model.without_mimic();
        for (l, f) in model.links.iter().zip(&full.links) {
            if let (Some(_), Some(iq), Some(iv)) = (l.mimic, f.q_index, f.v_index) {
                self.insert(l.entity, JointPosition(q[iq]));
                self.insert(l.entity, JointVelocity(qd[iv]));
            }
        }
    }

    /// Every component write goes through here, [`World::insert_tau`] or
    /// [`World::set_optional`], so the world knows when the groups' copy of the state
    /// is stale. A write of the state or the model also lets no kept Newton matrices
    /// start the next step.
    pub(super) fn insert<T: crate::ecs::Component>(&mut self, e: Entity, value: T) {
        self.forget_newton();
        self.insert_tau(e, value);
    }

    /// [`World::insert`] for the commanded joint forces. The matrices an implicit step
    /// may start from were formed at a q̈ that held the old τ, but they stay a start
    /// the iteration corrects (it forms them anew once they stop halving the update),
    /// so a control loop that sets τ every step keeps them.
    pub(super) fn insert_tau<T: crate::ecs::Component>(&mut self, e: Entity, value: T) {
        self.sync();
        self.ecs_written = true;
        self.registry
            .insert(e, value)
            .expect("entity spawned by this world is alive");
    }

    /// Number of articulations.
    pub fn articulation_count(&self) -> usize {
        self.articulations.len()
    }

    /// The ids of every articulation, in the order they were added.
    pub fn articulation_ids(&self) -> impl Iterator<Item = ArticulationId> + '_ {
        (0..self.articulations.len() as u32).map(ArticulationId)
    }

    /// The link entities of an articulation, parent-before-child (empty for an
    /// unknown id).
    pub fn links(&self, id: ArticulationId) -> &[Entity] {
        self.articulations
            .get(id.index())
            .map_or(&[], Vec::as_slice)
    }

    /// The entity of the link called `name`, if any.
    pub fn link_by_name(&self, id: ArticulationId, name: &str) -> Option<Entity> {
        let reg = &self.registry;
        self.links(id)
            .iter()
            .copied()
            .find(|&e| reg.get::<LinkName>(e).is_some_and(|n| n.0 == name))
    }

    /// The joint kind of a link entity of this world.
    pub(super) fn kind(&self, e: Entity) -> JointKind {
        self.registry
            .get::<Joint>(e)
            .map_or(JointKind::Fixed, |j| j.kind)
    }

    /// The links whose joints are degrees of freedom: not fixed, and not following
    /// another ([`Mimic`]). Their coordinates are q, q̇, q̈ and τ, in this order.
    pub(super) fn moving_links(&self, id: ArticulationId) -> impl Iterator<Item = Entity> + '_ {
        self.links(id)
            .iter()
            .copied()
            .filter(|&e| self.kind(e) != JointKind::Fixed && !self.registry.has::<Mimic>(e))
    }

    /// Degrees of freedom of an articulation: the length of q̇, q̈ and τ ([`World::nv`]).
    pub fn dof(&self, id: ArticulationId) -> usize {
        self.nv(id)
    }

    /// The length of an articulation's configuration q (a spherical joint has 4
    /// coordinates, a free one 7, a 1-dof one 1).
    pub fn nq(&self, id: ArticulationId) -> usize {
        self.moving_links(id).map(|e| self.kind(e).nq()).sum()
    }

    /// The length of an articulation's q̇, q̈ and τ (its degrees of freedom: a
    /// spherical joint has 3, a free one 6).
    pub fn nv(&self, id: ArticulationId) -> usize {
        self.moving_links(id).map(|e| self.kind(e).nv()).sum()
    }

    pub(super) fn name_of(&self, e: Entity) -> String {
        self.registry
            .get::<LinkName>(e)
            .map_or(String::new(), |n| n.0.clone())
    }

    /// Names of the moving joints' links, one per joint, in the order of q.
    pub fn joint_names(&self, id: ArticulationId) -> Vec<String> {
        self.moving_links(id).map(|e| self.name_of(e)).collect()
    }

    /// Names of the velocity coordinates, one per entry of q̇, q̈ and τ: a 1-dof
    /// joint's link name, or the name with a suffix per coordinate for a multi-dof
    /// joint (`pelvis.vx` … `pelvis.wz`, `hip.wx` … `hip.wz`).
    pub fn dof_names(&self, id: ArticulationId) -> Vec<String> {
        let mut out = Vec::new();
        for e in self.moving_links(id) {
            let (name, kind) = (self.name_of(e), self.kind(e));
            if kind.is_multi() {
                out.extend(kind.dof_suffixes().iter().map(|s| format!("{name}.{s}")));
            } else {
                out.push(name);
            }
        }
        out
    }

    /// Every moving joint's configuration by its link's name, in tree order, mimic
    /// joints ([`Mimic`]) included: one value for a revolute or prismatic joint, 4 for
    /// a spherical one and 7 for a free one (as in [`World::q`]). The followers are
    /// what [`World::q`] leaves out.
    ///
    /// ```
    /// use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, World};
    /// use glam::{DMat3, DVec3};
    ///
    /// let mut world = World::new(DVec3::new(0.0, 0.0, -9.81));
    /// let body = Body::new(0.1, DVec3::ZERO, DMat3::from_diagonal(DVec3::splat(1e-4)));
    /// let gripper = ArticulationSpec::new()
    ///     .link(LinkSpec::new("left", body, Joint::prismatic(DVec3::Y)).q(0.01))
    ///     .link(LinkSpec::new("right", body, Joint::prismatic(DVec3::Y)).mimic("left", -1.0, 0.0));
    /// let id = world.add_articulation(&gripper).unwrap();
    /// assert_eq!(world.q(id), vec![0.01]); // one degree of freedom
    /// world.step(1e-3).unwrap();
    /// let q = world.joint_positions(id);
    /// assert_eq!(q[1].0, "right");
    /// assert_eq!(q[1].1[0], -q[0].1[0]); // exactly
    /// ```
    pub fn joint_positions(&self, id: ArticulationId) -> Vec<(String, Vec<f64>)> {
        let model = self.model(id);
        let q = model.full_q(&self.q(id));
        let mut at = 0;
        let moving = model
            .links
            .iter()
            .filter(|l| l.joint.kind != JointKind::Fixed);
        moving
            .map(|l| {
                let n = l.joint.kind.nq();
                at += n;
                (l.name.clone(), q[at - n..at].to_vec())
            })
            .collect()
    }
}
