//! Many articulations' state as one flat slice, copied straight between the caller and
//! the chain groups.
//!
//! [`World::q`] and [`World::set_tau`] and the like work on one articulation at a time,
//! through its ECS components: right for a controller of one robot, but for a batch of
//! thousands of copies the per-call lookups cost a third of a step. [`World::read_rows`]
//! and [`World::write_rows`] instead take a list of articulations once, map each of
//! their coordinates to its row in the chain groups ([`RowMap`], cached until the groups
//! are rebuilt), and copy the whole batch in one pass over that map.
//!
//! The groups are then ahead of the ECS, which catches up when something next reads or
//! writes it ([`World::sync`]): q, q̇ and q̈ by the usual scatter, τ from the commanded
//! values kept here ([`PendingTau`]) — the groups hold τ after [`EffortLimit`]
//! clamping, the ECS the τ that was commanded.
//!
//! [`EffortLimit`]: crate::EffortLimit

use super::World;
use crate::components::{ArticulationId, ChainSlot, JointForce, MultiJointForce};
use crate::error::StateError;
use crate::joint::lie;

/// The per-articulation quantities [`World::read_rows`] and [`World::write_rows`] move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StateField {
    /// The configuration q (nq entries per articulation).
    Q,
    /// The velocities q̇ (nv entries).
    Qd,
    /// The accelerations q̈ of the last step or [`World::forward`] (nv entries; read only).
    Qdd,
    /// The commanded joint forces τ (nv entries).
    Tau,
}

impl StateField {
    /// The name used in errors: `q`, `qd`, `qdd`, `tau`.
    pub fn name(self) -> &'static str {
        match self {
            StateField::Q => "q",
            StateField::Qd => "qd",
            StateField::Qdd => "qdd",
            StateField::Tau => "tau",
        }
    }
}

/// Where each coordinate of a list of articulations lives in the chain groups.
#[derive(Debug)]
pub(super) struct RowMap {
    /// The articulations, in the caller's order.
    ids: Vec<ArticulationId>,
    /// The chain build this map is of ([`World::chain_builds`]).
    build: u64,
    /// `(group, row)` of each configuration coordinate, articulation after articulation.
    q: Vec<(u32, u32)>,
    /// `(group, row)` of each velocity coordinate (the rows of q̇, q̈ and τ).
    v: Vec<(u32, u32)>,
    /// Flat index in `q` of each quaternion's first entry (a multi-dof joint's last four
    /// configuration coordinates).
    quaternions: Vec<usize>,
    /// Every moving link already has a joint-force component, so τ has rows to write.
    forced: bool,
    /// Each articulation's position in `ids`, by articulation index (`u32::MAX`: absent).
    position: Vec<u32>,
    /// Where each articulation's velocity coordinates start in `v` (one more entry than
    /// `ids`).
    v_start: Vec<usize>,
}

/// τ written through [`World::write_rows`] that the ECS has not yet taken: the
/// commanded values, in the layout of the cached [`RowMap`]'s velocity rows.
#[derive(Debug)]
pub(super) struct PendingTau(Vec<f64>);

impl RowMap {
    fn rows(&self, field: StateField) -> &[(u32, u32)] {
        if field == StateField::Q {
            &self.q
        } else {
            &self.v
        }
    }
}

impl World {
    /// How many values [`World::read_rows`] moves for `ids`: the sum of their nq (for
    /// `q`) or nv (for the others).
    pub fn rows_len(&self, ids: &[ArticulationId], field: StateField) -> usize {
        let count = if field == StateField::Q {
            World::nq
        } else {
            World::nv
        };
        ids.iter().map(|&id| count(self, id)).sum()
    }

    /// Copy `field` of every articulation in `ids` into `out`, one articulation's
    /// coordinates after another's (`out.len()` must be [`World::rows_len`]). The same
    /// values as [`World::q`] and the like, copied from the chain groups in one pass.
    ///
    /// ```
    /// use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, StateField, World};
    /// use glam::{DMat3, DVec3};
    ///
    /// let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    /// let body = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), DMat3::from_diagonal(DVec3::splat(0.01)));
    /// let spec = ArticulationSpec::new().link(LinkSpec::new("bob", body, Joint::revolute(DVec3::Z)));
    /// let ids: Vec<_> = (0..3).map(|_| world.add_articulation(&spec).unwrap()).collect();
    /// world.write_rows(&ids, StateField::Q, &[0.1, 0.2, 0.3]).unwrap();
    /// world.step(1e-3).unwrap();
    /// let mut q = vec![0.0; 3];
    /// world.read_rows(&ids, StateField::Q, &mut q).unwrap();
    /// assert_eq!(q, [world.q(ids[0])[0], world.q(ids[1])[0], world.q(ids[2])[0]]);
    /// ```
    pub fn read_rows(
        &mut self,
        ids: &[ArticulationId],
        field: StateField,
        out: &mut [f64],
    ) -> Result<(), StateError> {
        self.map_rows(ids, field, out.len())?;
        let map = self.rows.as_ref().expect("mapped");
        if field == StateField::Tau {
            // The groups hold τ as applied: the commanded τ unless an effort limit clamps.
            let applied_is_commanded =
                map.forced && self.groups.iter().all(|g| g.limits.efforts.is_empty());
            match &self.pending_tau {
                Some(PendingTau(values)) => out.copy_from_slice(values),
                None if applied_is_commanded => {
                    for (x, &(g, k)) in out.iter_mut().zip(&map.v) {
                        *x = self.groups[g as usize].inputs.tau[k as usize];
                    }
                }
                None => {
                    let mut at = 0;
                    for &id in ids {
                        let tau = self.tau(id);
                        out[at..at + tau.len()].copy_from_slice(&tau);
                        at += tau.len();
                    }
                }
            }
            return Ok(());
        }
        let groups = &self.groups;
        let rows = map.rows(field);
        for (x, &(g, k)) in out.iter_mut().zip(rows) {
            let st = &groups[g as usize].state;
            *x = match field {
                StateField::Q => st.q[k as usize],
                StateField::Qd => st.qd[k as usize],
                _ => st.qdd[k as usize],
            };
        }
        Ok(())
    }

    /// Set `field` of every articulation in `ids` from `values`, laid out as
    /// [`World::read_rows`] lays it out: the same checks and effect as [`World::set_q`],
    /// [`World::set_qd`] and [`World::set_tau`] for each (every value finite, each
    /// quaternion of unit norm to 1e-6 and normalised; a `NonFinite` error's index is
    /// the flat index in `values`), written straight into the chain groups. The world
    /// is unchanged on error; `qdd` cannot be written.
    pub fn write_rows(
        &mut self,
        ids: &[ArticulationId],
        field: StateField,
        values: &[f64],
    ) -> Result<(), StateError> {
        if field == StateField::Qdd {
            return Err(StateError::Invalid {
                quantity: "qdd",
                message: "is computed by the step, not set".to_owned(),
            });
        }
        self.map_rows(ids, field, values.len())?;
        let quantity = field.name();
        if let Some(index) = values.iter().position(|x| !x.is_finite()) {
            return Err(StateError::NonFinite {
                quantity,
                index,
                value: values[index],
            });
        }
        let map = self.rows.as_ref().expect("mapped");
        if field == StateField::Tau && !map.forced {
            // A first τ on a link without a force component is a structural change:
            // the per-articulation path adds the components, and the next write maps
            // the rebuilt groups.
            let starts = map.v_start.clone();
            for (k, &id) in ids.iter().enumerate() {
                self.set_tau(id, &values[starts[k]..starts[k + 1]])?;
            }
            return Ok(());
        }
        // A copy only where one is kept (τ, for the ECS) or changed (quaternions).
        let mut values = std::borrow::Cow::Borrowed(values);
        if field == StateField::Q && !map.quaternions.is_empty() {
            let values = values.to_mut();
            for &at in &map.quaternions {
                lie::normalize_input(&mut values[at..at + 4]).map_err(|norm| {
                    let (g, k) = map.q[at];
                    let e = self.groups[g as usize].layout.entity_of_q_row(k as usize);
                    StateError::NotUnit {
                        quantity,
                        link: self.name_of(e),
                        index: at,
                        norm,
                    }
                })?;
            }
        }
        let map = self.rows.as_ref().expect("mapped");
        let groups = &mut self.groups;
        for (&x, &(g, k)) in values.iter().zip(map.rows(field)) {
            let g = &mut groups[g as usize];
            match field {
                StateField::Q => g.state.q[k as usize] = x,
                StateField::Qd => g.state.qd[k as usize] = x,
                _ => g.inputs.tau[k as usize] = x,
            }
        }
        if field == StateField::Tau {
            self.clamp_efforts();
            self.pending_tau = Some(PendingTau(values.into_owned()));
        } else {
            for g in &mut self.groups {
                g.project_mimic(); // a follower's q and q̇ are its leader's to set
            }
            self.forget_newton();
            self.ecs_stale = true;
        }
        Ok(())
    }

    /// Bring the groups up to date and make sure the cached [`RowMap`] is that of `ids`
    /// for the groups as built, checking that `len` values fit them. With the map
    /// cached (a batch read or written every step) this costs a comparison of `ids`.
    fn map_rows(
        &mut self,
        ids: &[ArticulationId],
        field: StateField,
        len: usize,
    ) -> Result<(), StateError> {
        self.prepare();
        let current = self
            .rows
            .as_ref()
            .is_some_and(|m| m.build == self.chain_builds && m.ids == ids);
        if !current {
            if let Some(id) = ids.iter().find(|id| id.index() >= self.articulations.len()) {
                return Err(StateError::NotFound(format!(
                    "no articulation {}",
                    id.index()
                )));
            }
            self.flush_tau(); // the pending values are laid out by the old map
            self.rows = Some(self.build_row_map(ids));
        }
        let expected = self.rows.as_ref().expect("mapped").rows(field).len();
        if len != expected {
            return Err(StateError::Length {
                quantity: field.name(),
                expected,
                got: len,
            });
        }
        Ok(())
    }

    fn build_row_map(&self, ids: &[ArticulationId]) -> RowMap {
        let mut map = RowMap {
            ids: ids.to_vec(),
            build: self.chain_builds,
            q: Vec::new(),
            v: Vec::new(),
            quaternions: Vec::new(),
            forced: true,
            position: vec![u32::MAX; self.articulations.len()],
            v_start: vec![0],
        };
        for (k, &id) in ids.iter().enumerate() {
            map.position[id.index()] = k as u32;
            for e in self.moving_links(id) {
                let kind = self.kind(e);
                let slot = *self
                    .registry
                    .get::<ChainSlot>(e)
                    .expect("a link has a slot");
                let lanes = self.groups[slot.group as usize].layout.lanes as u32;
                let rows = |first: u32, n: usize| (0..n as u32).map(move |c| first + c * lanes);
                map.q
                    .extend(rows(slot.q, kind.nq()).map(|r| (slot.group, r)));
                map.v
                    .extend(rows(slot.v, kind.nv()).map(|r| (slot.group, r)));
                if kind.is_multi() && kind.nq() >= 4 {
                    map.quaternions.push(map.q.len() - 4);
                }
                let forced = if kind.nv() > 1 {
                    self.registry.has::<MultiJointForce>(e)
                } else {
                    self.registry.has::<JointForce>(e)
                };
                map.forced &= forced;
            }
            map.v_start.push(map.v.len());
        }
        map
    }

    /// The commanded τ of `id` while a [`World::write_rows`] of τ is ahead of the ECS.
    pub(super) fn pending_tau_of(&self, id: ArticulationId) -> Option<&[f64]> {
        let (map, PendingTau(values)) = (self.rows.as_ref()?, self.pending_tau.as_ref()?);
        let k = *map.position.get(id.index())? as usize;
        (k != u32::MAX as usize).then(|| &values[map.v_start[k]..map.v_start[k + 1]])
    }

    /// Give the ECS the τ last written through [`World::write_rows`], if it has not
    /// taken it yet. The groups already hold it, so this leaves them as they are.
    pub(super) fn flush_tau(&mut self) {
        let Some(PendingTau(values)) = self.pending_tau.take() else {
            return;
        };
        let map = self.rows.as_ref().expect("pending τ has a map");
        let mut writes = Vec::with_capacity(map.v.len());
        for &id in &map.ids {
            writes.extend(self.moving_links(id).map(|e| (e, self.kind(e).nv())));
        }
        let mut at = 0;
        for (e, nv) in writes {
            let written = if nv == 1 {
                self.registry.insert(e, JointForce(values[at])).map(drop)
            } else {
                let mut t = [0.0; 6];
                t[..nv].copy_from_slice(&values[at..at + nv]);
                self.registry.insert(e, MultiJointForce(t)).map(drop)
            };
            written.expect("entity spawned by this world is alive");
            at += nv;
        }
    }
}
