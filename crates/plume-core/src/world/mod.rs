//! The physics world: the ECS that holds every link, the chain groups built from it,
//! and the step that runs the passes and the integrator.
//!
//! Data flows one way each step:
//! 1. if the ECS structure changed since the last build, rebuild the chain groups
//!    (and write each link's [`ChainSlot`]);
//! 2. *gather*: if the ECS was written since, stream the state components (q, q̇ and
//!    the optional joint inputs) chunk by chunk out of the ECS into the chain groups;
//! 3. *integrate*: the integrator calls forward dynamics ([`crate::aba`]) on each group;
//! 4. *check*: any non-finite q̈, q̇ or q aborts the step with an error and puts the
//!    state from before the step back;
//! 5. *scatter*: stream q, q̇, q̈ back into the ECS — deferred until something reads
//!    or writes the ECS ([`World::sync`]), so that a run of steps copies once. Reads
//!    through `World` ([`World::q`] and the like) see the newest state either way.

use crate::aba::forward_dynamics;
use crate::articulation::ArticulationSpec;
use crate::chain::{
    build_groups, ChainGroup, ChainState, EffortRow, Features, LimitRow, LimitRows,
};
use crate::components::*;
use crate::ecs::{Entity, Registry};
use crate::error::{BuildError, StateError, StepAt, StepError};
use crate::integrate::{IntegrateError, Integrator, Scratch};
use crate::joint::{lie, Joint, JointKind, Placement};
use crate::model::ArticulationModel;
use crate::reference::{self, Energy};
use crate::simd::Simd;
use crate::spatial::Motion;
use glam::DVec3;
pub use rows::StateField;
use rows::{PendingTau, RowMap};
use std::collections::HashMap;
pub use systems::Limits;
use systems::{Quantity, Systems};
use threads::Threads;

mod derivatives;
mod rows;
mod systems;
mod threads;

/// A world of articulated bodies under uniform gravity.
///
/// ```
/// use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, World};
/// use glam::{DMat3, DVec3};
///
/// let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
/// let body = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), DMat3::from_diagonal(DVec3::splat(0.01)));
/// let pendulum = world
///     .add_articulation(&ArticulationSpec::new().link(LinkSpec::new("bob", body, Joint::revolute(DVec3::Z)).q(0.1)))
///     .unwrap();
/// world.step(1e-3).unwrap();
/// assert!(world.q(pendulum)[0] < 0.1); // it swings back towards the bottom
/// ```
#[derive(Debug)]
pub struct World {
    registry: Registry,
    gravity: DVec3,
    integrator: Integrator,
    implicit_joints: bool,
    limits: Limits,
    simd: Simd,
    articulations: Vec<Vec<Entity>>,
    groups: Vec<ChainGroup>,
    /// Integrator work buffers, one per group.
    scratch: Vec<Scratch>,
    features: Features,
    systems: Systems,
    /// The ECS was written since the groups last gathered from it.
    ecs_written: bool,
    /// The groups hold a newer q, q̇, q̈ than the ECS (a step or [`World::forward`]
    /// succeeded since the last write-back). The copy back waits until something
    /// reads or writes the ECS ([`World::sync`]), so a run of steps pays for it once.
    ecs_stale: bool,
    built_version: Option<u64>,
    chain_builds: u64,
    steps: u64,
    time: f64,
    /// Each limited joint's `M_ii`, which scales its default stop: taken when its chain
    /// is first built with the limit, and kept (so an unrelated rebuild does not change
    /// the stop mid-run) until the limit or the joint's armature is set again.
    limit_inertia: HashMap<Entity, f64>,
    /// Commanded joint forces clamped to their [`EffortLimit`] so far, and the first.
    effort_clamps: u64,
    first_effort_clamp: Option<EffortClamp>,
    threads: Threads,
    /// The coordinates' rows of the last list of articulations read or written
    /// together ([`World::read_rows`]).
    rows: Option<RowMap>,
    /// τ written together that the ECS has yet to take ([`World::sync`] gives it).
    pending_tau: Option<PendingTau>,
}

/// The memory [`World::add_articulations`] makes sure of per link before it builds:
/// twice the ~1 KiB a stepped double-pendulum link costs (`tests/memory.rs`), since
/// links with more inputs and multi-dof joints cost more.
pub const BYTES_PER_LINK: usize = 2048;

/// A joint force that was clamped to its joint's [`EffortLimit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffortClamp {
    /// The link whose joint it was.
    pub link: Entity,
    /// The commanded τ.
    pub tau: f64,
    /// The limit it was clamped to (in magnitude).
    pub effort: f64,
    /// The world's time when it reached the passes.
    pub time: f64,
}

impl World {
    /// An empty world with the given gravity (m/s², world frame).
    pub fn new(gravity: DVec3) -> Self {
        Self {
            registry: Registry::new(),
            gravity,
            integrator: Integrator::default(),
            implicit_joints: true,
            limits: Limits::default(),
            simd: Simd::default_for_process(),
            articulations: Vec::new(),
            groups: Vec::new(),
            scratch: Vec::new(),
            features: Features::default(),
            systems: Systems::default(),
            ecs_written: true,
            ecs_stale: false,
            built_version: None,
            chain_builds: 0,
            steps: 0,
            time: 0.0,
            limit_inertia: HashMap::new(),
            effort_clamps: 0,
            first_effort_clamp: None,
            threads: Threads::new(threads::default_count()),
            rows: None,
            pending_tau: None,
        }
    }

    /// Gravity in the world frame.
    pub fn gravity(&self) -> DVec3 {
        self.gravity
    }

    /// Change gravity (takes effect at the next step).
    pub fn set_gravity(&mut self, gravity: DVec3) {
        self.gravity = gravity;
    }

    /// The integrator in use.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// Choose the integrator.
    pub fn set_integrator(&mut self, integrator: Integrator) {
        self.integrator = integrator;
    }

    /// Whether semi-implicit Euler takes joint springs and dampers implicitly.
    pub fn implicit_joints(&self) -> bool {
        self.implicit_joints
    }

    /// Take joint springs and dampers implicitly under semi-implicit Euler (the
    /// default, `true`: stable for any stiffness and damping at any dt) or explicitly
    /// (`false`: the plain map, unstable once `ω·dt` exceeds 2).
    pub fn set_implicit_joints(&mut self, on: bool) {
        self.implicit_joints = on;
    }

    /// The bounds every step is checked against.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// Set the bounds every step is checked against (besides finiteness): a step whose
    /// |q̇| or |q̈| exceeds them returns [`StepError::LimitExceeded`] and keeps the
    /// previous state. The check is one pass over the step's values.
    pub fn set_limits(&mut self, limits: Limits) {
        self.limits = limits;
    }

    /// The code path the passes run ([`Simd`]): by default the widest this CPU has,
    /// or `PLUME_SIMD` where that is set.
    pub fn simd(&self) -> Simd {
        self.simd
    }

    /// Run the passes on `simd`, or on the widest path this CPU has if it lacks
    /// `simd`'s instructions; returns the path taken. Results are bit for bit the same
    /// on every path but [`Simd::Baseline`] (see [`crate::simd`]); the chain buffers are
    /// rebuilt for the new lane width before the next step, which also restarts what
    /// the integrators carry between steps (dopri5's adaptive step size).
    ///
    /// ```
    /// use plume_core::{Simd, World};
    ///
    /// let mut world = World::new(glam::DVec3::new(0.0, -9.81, 0.0));
    /// // Four lanes at most, e.g. to compare with the eight-lane path in one run.
    /// let path = world.set_simd(Simd::Avx2);
    /// assert!(path <= Simd::Avx2 && path == world.simd());
    /// ```
    pub fn set_simd(&mut self, simd: Simd) -> Simd {
        let simd = simd.min(Simd::detected());
        if simd != self.simd {
            self.sync(); // the rebuild gathers the state from the ECS
            self.simd = simd;
            self.built_version = None;
        }
        simd
    }

    /// How many threads [`World::step`] and [`World::forward`] share the work over: at
    /// first `PLUME_THREADS` when it is a whole number ≥ 1, else the machine's
    /// available parallelism.
    pub fn threads(&self) -> usize {
        self.threads.count()
    }

    /// Step on up to `threads` threads (0: the machine's available parallelism).
    ///
    /// The unit of work is a chain group: the articulations of one shape, split into
    /// groups of about 1024 links each (at least eight articulations). A world with too
    /// little work for threads to pay (under 2048 links in all, or a single group), or a
    /// step called from a rayon worker thread, runs on the calling thread whatever this
    /// says. Results are bit for bit the same for every thread count, and so is the
    /// error a failing step reports.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads.set_count(if threads == 0 {
            threads::available()
        } else {
            threads
        });
    }

    /// How many steps and [`World::forward`] calls so far ran on more than one thread.
    pub fn parallel_steps(&self) -> u64 {
        self.threads.parallel_runs
    }

    /// Simulated time in s (the sum of the dt of every successful step).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of successful steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// How many times the flattened chain buffers have been built: once before the
    /// first step, then once after each structural change (adding an articulation,
    /// adding or removing an optional joint component) or change of [`World::set_simd`]
    /// path — never per step.
    pub fn chain_builds(&self) -> u64 {
        self.chain_builds
    }

    /// Read-only access to the ECS, for queries over the link components. Takes
    /// `&mut self` because it first writes the newest q, q̇, q̈ into their components
    /// ([`World::sync`]), so what it shows is current.
    pub fn registry(&mut self) -> &Registry {
        self.sync();
        &self.registry
    }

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
    fn place_followers(&mut self, id: ArticulationId) {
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

    /// Every component write goes through here or [`World::set_optional`], so the
    /// world knows when the groups' copy of the state is stale.
    fn insert<T: crate::ecs::Component>(&mut self, e: Entity, value: T) {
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
    fn kind(&self, e: Entity) -> JointKind {
        self.registry
            .get::<Joint>(e)
            .map_or(JointKind::Fixed, |j| j.kind)
    }

    /// The links whose joints are degrees of freedom: not fixed, and not following
    /// another ([`Mimic`]). Their coordinates are q, q̇, q̈ and τ, in this order.
    fn moving_links(&self, id: ArticulationId) -> impl Iterator<Item = Entity> + '_ {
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

    fn name_of(&self, e: Entity) -> String {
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

    /// One state array of an articulation: per moving link, `count(kind)` values
    /// from the groups (while they are ahead of the ECS: `rows` picks the array and
    /// `first` the link's first row) or from its components (`one` for 1-dof joints,
    /// `multi` for multi-dof ones).
    fn read_state(
        &self,
        id: ArticulationId,
        count: fn(JointKind) -> usize,
        rows: fn(&ChainState) -> &[f64],
        first: fn(&ChainSlot) -> u32,
        one: fn(&Registry, Entity) -> f64,
        multi: fn(&MultiJointState) -> &[f64],
    ) -> Vec<f64> {
        let mut out = Vec::new();
        for e in self.moving_links(id) {
            let n = count(self.kind(e));
            if self.ecs_stale {
                let slot = self
                    .registry
                    .get::<ChainSlot>(e)
                    .expect("a link has a slot");
                let g = &self.groups[slot.group as usize];
                let lanes = g.layout.lanes;
                let values = rows(&g.state);
                out.extend((0..n).map(|c| values[first(slot) as usize + c * lanes]));
            } else if let Some(m) = self.registry.get::<MultiJointState>(e) {
                out.extend_from_slice(&multi(m)[..n]);
            } else {
                out.push(one(&self.registry, e));
            }
        }
        out
    }

    /// Joint configuration q (nq entries, joint after joint; quaternions
    /// `[qx, qy, qz, qw]`).
    pub fn q(&self, id: ArticulationId) -> Vec<f64> {
        self.read_state(
            id,
            JointKind::nq,
            |s| &s.q,
            |s| s.q,
            |r, e| r.get::<JointPosition>(e).map_or(0.0, |c| c.0),
            |m| &m.q,
        )
    }

    /// Joint velocities q̇ (nv entries).
    pub fn qd(&self, id: ArticulationId) -> Vec<f64> {
        self.read_state(
            id,
            JointKind::nv,
            |s| &s.qd,
            |s| s.v,
            |r, e| r.get::<JointVelocity>(e).map_or(0.0, |c| c.0),
            |m| &m.qd,
        )
    }

    /// Joint accelerations q̈ from the last step or [`World::forward`] (nv entries).
    pub fn qdd(&self, id: ArticulationId) -> Vec<f64> {
        self.read_state(
            id,
            JointKind::nv,
            |s| &s.qdd,
            |s| s.v,
            |r, e| r.get::<JointAcceleration>(e).map_or(0.0, |c| c.0),
            |m| &m.qdd,
        )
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
        if let Some(tau) = self.pending_tau_of(id) {
            return tau.to_vec();
        }
        let mut out = Vec::new();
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
        out
    }

    /// Check `v` against the articulation (`nq` or `nv` entries, all finite) and
    /// split it per moving link.
    fn check_values(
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
    fn multi_state(&self, e: Entity) -> MultiJointState {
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
                self.insert(e, MultiJointForce(t));
            } else {
                self.insert(e, JointForce(tau[r.start]));
            }
        }
        Ok(())
    }

    /// Hold a force and torque on `link`, both world-frame vectors, the force acting
    /// at `point` in the link frame (`None`: the link's centre of mass), until changed
    /// or cleared. Adding the first external force to an articulation is a structural
    /// change (its chains are rebuilt at the next step); changing one is not.
    ///
    /// ```
    /// use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, World};
    /// use glam::{DMat3, DVec3};
    ///
    /// let mut world = World::new(DVec3::ZERO);
    /// let body = Body::new(2.0, DVec3::ZERO, DMat3::from_diagonal(DVec3::splat(0.1)));
    /// let id = world
    ///     .add_articulation(&ArticulationSpec::new().link(LinkSpec::new("box", body, Joint::free())))
    ///     .unwrap();
    /// let link = world.link_by_name(id, "box").unwrap();
    /// world.set_external_force(link, DVec3::new(4.0, 0.0, 0.0), DVec3::ZERO, None).unwrap();
    /// world.forward().unwrap();
    /// assert!((world.qdd(id)[0] - 2.0).abs() < 1e-12); // a = F/m
    /// ```
    pub fn set_external_force(
        &mut self,
        link: Entity,
        force: DVec3,
        torque: DVec3,
        point: Option<DVec3>,
    ) -> Result<(), StateError> {
        let Some(body) = self.registry.get::<Body>(link).copied() else {
            return Err(StateError::NotFound(format!("{link:?} is not a link")));
        };
        for (quantity, v) in [
            ("force", force),
            ("torque", torque),
            ("point", point.unwrap_or_default()),
        ] {
            if let Some(index) = v.to_array().iter().position(|x| !x.is_finite()) {
                return Err(StateError::NonFinite {
                    quantity,
                    index,
                    value: v[index],
                });
            }
        }
        let point = point.unwrap_or(body.com);
        self.insert(
            link,
            ExternalForce {
                force,
                torque,
                point,
            },
        );
        Ok(())
    }

    /// Remove every external force of the world.
    pub fn clear_external_forces(&mut self) {
        let links: Vec<Entity> = self
            .articulations
            .iter()
            .flatten()
            .copied()
            .filter(|&e| self.registry.has::<ExternalForce>(e))
            .collect();
        for e in links {
            self.set_optional::<ExternalForce>(e, None);
        }
    }

    fn moving_link(&self, link: Entity) -> Result<(), StateError> {
        if self.registry.has::<JointPosition>(link) {
            Ok(())
        } else {
            Err(StateError::NotFound(format!(
                "{link:?} is not a link with a moving 1-dof joint"
            )))
        }
    }

    fn set_optional<T: crate::ecs::Component>(&mut self, link: Entity, value: Option<T>) {
        match value {
            Some(v) => self.insert(link, v),
            None => {
                self.sync();
                self.ecs_written = true;
                self.registry.remove::<T>(link).expect("checked alive");
            }
        }
    }

    /// Set (`Some`) or remove (`None`) a link's viscous joint damping (≥ 0).
    pub fn set_damping(&mut self, link: Entity, damping: Option<f64>) -> Result<(), StateError> {
        self.moving_link(link)?;
        if let Some(c) = damping {
            non_negative("damping", c)?;
        }
        self.set_optional(link, damping.map(JointDamping));
        Ok(())
    }

    /// Set or remove a link's joint spring (stiffness ≥ 0, finite rest).
    pub fn set_spring(
        &mut self,
        link: Entity,
        spring: Option<JointSpring>,
    ) -> Result<(), StateError> {
        self.moving_link(link)?;
        if let Some(s) = spring {
            non_negative("stiffness", s.stiffness)?;
            finite("rest", s.rest)?;
        }
        self.set_optional(link, spring);
        Ok(())
    }

    /// Set or remove a link's joint limit (1-dof joints; `lower ≤ upper`, stop
    /// stiffness and damping ≥ 0; see [`JointLimit`]).
    pub fn set_limit(&mut self, link: Entity, limit: Option<JointLimit>) -> Result<(), StateError> {
        self.moving_link(link)?;
        if let Some(l) = limit {
            crate::articulation::check_limit(l)
                .map_err(|(quantity, message)| StateError::Invalid { quantity, message })?;
        }
        self.set_optional(link, limit);
        // Replacing a limit in place is no structural change: rebuild the stops anyway.
        self.limit_inertia.remove(&link);
        self.built_version = None;
        Ok(())
    }

    /// Set or remove a link's effort limit (1-dof joints; `> 0`, `+∞` for none; see
    /// [`EffortLimit`]).
    pub fn set_effort_limit(
        &mut self,
        link: Entity,
        effort: Option<f64>,
    ) -> Result<(), StateError> {
        self.moving_link(link)?;
        if effort.is_some() && self.registry.has::<Mimic>(link) {
            return Err(StateError::Invalid {
                quantity: "effort",
                message: "a mimic joint applies no τ of its own: it has no effort limit".into(),
            });
        }
        if let Some(e) = effort {
            crate::articulation::check_effort(e)
                .map_err(|(quantity, message)| StateError::Invalid { quantity, message })?;
        }
        self.set_optional(link, effort.map(EffortLimit));
        // Replacing a limit in place is no structural change: rebuild the rows anyway.
        self.built_version = None;
        Ok(())
    }

    /// How many commanded joint forces have been clamped to their [`EffortLimit`]: one
    /// per joint each time the world reads a τ beyond its limit out of the ECS. It does
    /// so before the first step after any write to the ECS (of τ or of anything else,
    /// such as `set_q`) or rebuild, so a τ set anew before every step counts once per
    /// step, and a τ held while nothing is written counts once.
    pub fn effort_clamps(&self) -> u64 {
        self.effort_clamps
    }

    /// The first joint force clamped to its [`EffortLimit`], if any was.
    pub fn first_effort_clamp(&self) -> Option<EffortClamp> {
        self.first_effort_clamp
    }

    /// Set or remove a link's armature (≥ 0).
    pub fn set_armature(&mut self, link: Entity, armature: Option<f64>) -> Result<(), StateError> {
        self.moving_link(link)?;
        if let Some(a) = armature {
            non_negative("armature", a)?;
        }
        self.set_optional(link, armature.map(JointArmature));
        if self.registry.has::<JointLimit>(link) {
            // The default stop is scaled by M_ii, which holds the armature.
            self.limit_inertia.remove(&link);
            self.built_version = None;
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

    /// Compute q̈ at the current state (into the [`JointAcceleration`] components)
    /// without advancing time.
    pub fn forward(&mut self) -> Result<(), StepError> {
        self.prepare();
        let a_base = self.base_acceleration();
        self.scratch
            .resize_with(self.groups.len(), Default::default);
        let (registry, limits) = (&self.registry, &self.limits);
        let (steps, time) = (self.steps, self.time);
        let run = |g: &mut ChainGroup, _: &mut Scratch| {
            g.save_state();
            // No step: a stop acts where the joint is past its end.
            g.limits
                .apply(&mut g.inputs, &g.state.q, &g.state.qd, 0.0, false);
            forward_dynamics(g, a_base);
            let g = std::slice::from_ref(g);
            systems::check(registry, g, &[Quantity::Qdd], limits, steps, time)
        };
        if let Err(e) = self
            .threads
            .run(&mut self.groups, &mut self.scratch, run, |_| 0)
        {
            // Only the groups: the integrators' scratch is not forward's to touch.
            self.groups.iter_mut().for_each(ChainGroup::restore_state);
            return Err(e);
        }
        self.ecs_stale = true;
        Ok(())
    }

    /// Put every group, and what its integrator carries between steps, back to
    /// where they were before a failed step.
    fn restore_state(&mut self) {
        for g in &mut self.groups {
            g.restore_state();
        }
        for scratch in &mut self.scratch {
            scratch.restore();
        }
    }

    /// How many members have gone through the passes eight and four at a time: the
    /// blocks of their groups' eight- and four-lane segments whose scratch holds
    /// computed values (tests only).
    #[cfg(test)]
    pub(crate) fn members_in_lanes(&self) -> [usize; 2] {
        let ran = |d_inv: &[f64]| d_inv.iter().any(|&d| d != 0.0);
        let (mut eight, mut four) = (0, 0);
        for g in &self.groups {
            if g.scratch.eight.links.iter().any(|s| ran(&s.d_inv.0)) {
                eight += 8 * g.segments.eight.blocks;
            }
            if g.scratch.four.links.iter().any(|s| ran(&s.d_inv.0)) {
                four += 4 * g.segments.four.blocks;
            }
        }
        [eight, four]
    }

    /// [`World::forward`] with the chain groups built for `simd` whatever the CPU
    /// has, and every segment run through the portable lane types
    /// ([`crate::aba::forward_dynamics_portable`]; `h` as for
    /// `forward_dynamics_implicit`): the lane arithmetic of every path on any CPU
    /// (tests only).
    #[cfg(test)]
    pub(crate) fn forward_portable(&mut self, simd: Simd, h: f64) {
        self.sync();
        let path = std::mem::replace(&mut self.simd, simd);
        self.built_version = None;
        self.prepare();
        let a_base = self.base_acceleration();
        for g in &mut self.groups {
            crate::aba::forward_dynamics_portable(g, a_base, h);
        }
        self.ecs_stale = true;
        // Never leave groups built for a path this CPU may lack: the next step
        // rebuilds them for the world's own path (after syncing this result).
        self.sync();
        self.simd = path;
        self.built_version = None;
    }

    /// Advance every articulation by `dt` seconds with the world's integrator.
    ///
    /// On error (a non-finite q̈, q̇ or q) nothing is written back: the world keeps the
    /// state it had before the step.
    pub fn step(&mut self, dt: f64) -> Result<(), StepError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::InvalidDt(dt));
        }
        self.prepare();
        let a_base = self.base_acceleration();
        let integrator = self.integrator;
        self.scratch
            .resize_with(self.groups.len(), Default::default);
        if integrator.is_implicit() {
            self.give_trees();
        }
        // Only a stop taken implicitly may engage on the predicted position: its force is
        // then the one at the end of the step. An explicit scheme evaluates it where the
        // joint is, so inside the range it would pull the joint towards the end.
        let implicit = self.implicit_joints;
        let predict = integrator == Integrator::SemiImplicitEuler && implicit;
        let (registry, limits) = (&self.registry, &self.limits);
        let (steps, time) = (self.steps, self.time);
        let run = |g: &mut ChainGroup, scratch: &mut Scratch| {
            g.save_state();
            scratch.save();
            g.limits
                .apply(&mut g.inputs, &g.state.q, &g.state.qd, dt, predict);
            let stepped = integrator.step(g, scratch, a_base, dt, implicit);
            g.project_mimic();
            stepped.map_err(|e| match e {
                IntegrateError::NotConverged {
                    iterations,
                    residual,
                } => StepError::NotConverged {
                    at: StepAt { step: steps, time },
                    iterations,
                    residual,
                },
                IntegrateError::StepTooSmall { h } => StepError::StepTooSmall {
                    at: StepAt { step: steps, time },
                    h,
                },
            })?;
            let quantities = [Quantity::Qdd, Quantity::Qd, Quantity::Q];
            systems::check(
                registry,
                std::slice::from_ref(g),
                &quantities,
                limits,
                steps,
                time,
            )
        };
        // A single thread integrates every group before checking any: an integrator's
        // error ranks before a check's.
        let rank = |e: &StepError| {
            u8::from(!matches!(
                e,
                StepError::NotConverged { .. } | StepError::StepTooSmall { .. }
            ))
        };
        if let Err(e) = self
            .threads
            .run(&mut self.groups, &mut self.scratch, run, rank)
        {
            self.restore_state(); // the groups' state is mid-step or the failed step's
            return Err(e);
        }
        self.ecs_stale = true;
        self.steps += 1;
        self.time += dt;
        Ok(())
    }

    /// Gravity as a fictitious acceleration of the world: `a₀ = [0; −g]`.
    fn base_acceleration(&self) -> Motion {
        Motion::new(DVec3::ZERO.into(), (-self.gravity).into())
    }

    fn prepare(&mut self) {
        if self.built_version != Some(self.registry.structure_version()) {
            self.rebuild();
        }
        // The groups hold the newest state unless the ECS has been written since they
        // gathered (and a write first syncs, so the ECS is then not behind).
        if self.ecs_written {
            debug_assert!(!self.ecs_stale, "writes sync first");
            // A gather writes only the rows whose component exists: the limited rows
            // get their own spring and damper back first, and keep the gathered ones.
            for g in &mut self.groups {
                g.limits.restore(&mut g.inputs);
            }
            self.systems
                .gather(&self.registry, &mut self.groups, self.features);
            for g in &mut self.groups {
                g.project_mimic(); // a follower's own q and q̇ are not its to set
                g.limits.capture(&g.inputs);
            }
            self.clamp_efforts();
            self.ecs_written = false;
        }
    }

    /// Clamp the commanded τ in the groups to the joints' effort limits (after τ is
    /// written into them), counting the clamps.
    fn clamp_efforts(&mut self) {
        for g in &mut self.groups {
            if let Some(c) = g.limits.clamp_efforts(&mut g.inputs) {
                self.effort_clamps += c.count;
                self.first_effort_clamp.get_or_insert(EffortClamp {
                    link: c.link,
                    tau: c.tau,
                    effort: c.effort,
                    time: self.time,
                });
            }
        }
    }

    /// Rebuild the chain groups from the ECS and record each link's slot.
    fn rebuild(&mut self) {
        let models = self.articulation_ids().map(|id| self.model(id));
        self.groups = build_groups(models, self.simd);
        self.scratch.clear();
        self.features = Features::default();
        self.cache_limit_inertias();
        let inertias = &self.limit_inertia;
        let mut limits: Vec<Vec<LimitRow>> = vec![Vec::new(); self.groups.len()];
        let mut efforts: Vec<Vec<EffortRow>> = vec![Vec::new(); self.groups.len()];
        for (gi, g) in self.groups.iter().enumerate() {
            let f = g.layout.features;
            self.features.tau |= f.tau;
            self.features.damping |= f.damping;
            self.features.spring |= f.spring;
            self.features.armature |= f.armature;
            self.features.external |= f.external;
            self.features.limit |= f.limit;
            let l = &g.layout;
            for i in 0..l.n {
                for m in 0..l.lanes {
                    let slot = ChainSlot {
                        group: gi as u32,
                        q: (l.q_at[i] * l.lanes + m) as u32,
                        v: (l.v_at[i] * l.lanes + m) as u32,
                    };
                    let e = l.entity[i * l.lanes + m];
                    if let Some(&limit) = self.registry.get::<JointLimit>(e) {
                        limits[gi].push(LimitRow {
                            q: slot.q as usize,
                            v: slot.v as usize,
                            lower: limit.lower,
                            upper: limit.upper,
                            stiffness: limit.stiffness,
                            damping: limit.damping,
                            inertia: inertias[&e],
                            base: [0.0; 3],
                            engaged: false,
                        });
                    }
                    if let Some(&EffortLimit(effort)) = self.registry.get::<EffortLimit>(e) {
                        efforts[gi].push(EffortRow {
                            v: slot.v as usize,
                            effort,
                            link: e,
                        });
                    }
                    *self.registry.get_mut::<ChainSlot>(e).expect("live link") = slot;
                }
            }
        }
        for ((g, rows), efforts) in self.groups.iter_mut().zip(limits).zip(efforts) {
            g.limits = LimitRows::new(rows, efforts, g.layout.lanes);
        }
        self.built_version = Some(self.registry.structure_version());
        self.ecs_written = true;
        self.chain_builds += 1;
    }

    /// The chain groups and their integrator scratch as a step of an implicit scheme
    /// finds them (trees given), and the base acceleration: for the Newton tests.
    #[cfg(test)]
    pub(crate) fn implicit_parts(&mut self) -> (&mut [ChainGroup], &mut [Scratch], Motion) {
        self.prepare();
        self.scratch
            .resize_with(self.groups.len(), Default::default);
        self.give_trees();
        let a_base = self.base_acceleration();
        (&mut self.groups, &mut self.scratch, a_base)
    }

    /// Give each group's scratch its members' full trees, for the implicit schemes'
    /// Jacobian (once after a rebuild: the scratch is cleared with the groups).
    fn give_trees(&mut self) {
        for (g, s) in self.groups.iter().zip(&mut self.scratch) {
            let l = &g.layout;
            if s.trees.len() == l.lanes {
                continue;
            }
            s.trees = (0..l.lanes)
                .map(|m| {
                    let links: Vec<Entity> = (0..l.n).map(|i| l.entity[i * l.lanes + m]).collect();
                    ArticulationModel::from_registry(&self.registry, &links)
                        .expect("links spawned by this world carry every required component")
                        .without_mimic()
                })
                .collect();
        }
    }

    /// Take `M_ii` (armature included) at the current configuration for each limited
    /// joint that has none yet: CRBA per articulation that needs one, O(n²), at a
    /// rebuild and never per step. The rebuild syncs first, so q is read from the ECS.
    fn cache_limit_inertias(&mut self) {
        debug_assert!(!self.ecs_stale, "a rebuild reads the ECS");
        let mut found = Vec::new();
        for id in self.articulation_ids() {
            let missing = |e: &Entity| {
                self.registry.has::<JointLimit>(*e) && !self.limit_inertia.contains_key(e)
            };
            if !self.links(id).iter().any(missing) {
                continue;
            }
            // The inertia the joint's stop moves: the reduced M's diagonal, where a leader
            // carries its followers; a follower's is its leader's over multiplier² (its
            // stop's force reaches the leader times the multiplier, and its travel is the
            // leader's times it).
            let model = self.model(id);
            let m = reference::crba(&model, &self.q(id)); // armature on the diagonal
            for l in &model.links {
                let inertia = match (l.mimic, l.v_index) {
                    (Some(f), _) => {
                        let v = model.links[f.leader].v_index.expect("a leader is a dof");
                        // Multiplier 0: the follower stands still, its stop moves nothing.
                        let k2 = f.multiplier * f.multiplier;
                        m[v][v] / if k2 > 0.0 { k2 } else { 1.0 }
                    }
                    (None, Some(v)) => m[v][v],
                    (None, None) => continue, // fixed
                };
                if l.limit.is_some() {
                    found.push((l.entity, inertia));
                }
            }
        }
        for (e, m) in found {
            self.limit_inertia.entry(e).or_insert(m);
        }
    }
}

fn finite(quantity: &'static str, v: f64) -> Result<(), StateError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(StateError::NonFinite {
            quantity,
            index: 0,
            value: v,
        })
    }
}

fn non_negative(quantity: &'static str, v: f64) -> Result<(), StateError> {
    finite(quantity, v)?;
    if v < 0.0 {
        return Err(StateError::Negative { quantity, value: v });
    }
    Ok(())
}
