//! Stepping: forward dynamics at the current state, the step with its checks and
//! roll-back, and the chain rebuild a structural change asks for.

use super::systems::Quantity;
use super::{EffortClamp, World};
use crate::aba::forward_dynamics;
use crate::chain::{build_groups, ChainGroup, EffortRow, Features, LimitRow, LimitRows};
use crate::components::{ChainSlot, EffortLimit, JointLimit};
use crate::ecs::Entity;
use crate::error::{StepAt, StepError};
use crate::integrate::{IntegrateError, Integrator, Scratch};
use crate::model::ArticulationModel;
use crate::reference::{self};
#[cfg(test)]
use crate::simd::Simd;
use crate::spatial::Motion;
use glam::DVec3;

impl World {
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
            super::systems::check(registry, g, &[Quantity::Qdd], limits, steps, time)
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
    pub(super) fn restore_state(&mut self) {
        for g in &mut self.groups {
            g.restore_state();
        }
        for scratch in &mut self.scratch {
            scratch.restore();
        }
    }

    /// How many times the implicit schemes formed their Newton matrices since the last
    /// rebuild (tests only).
    #[cfg(test)]
    pub(crate) fn newton_forms(&self) -> u64 {
        self.scratch.iter().map(|s| s.forms).sum()
    }

    /// Build the groups, and have them solve their mimic couplings with the mimic pass
    /// even where they are pairs of siblings (tests only). Returns how many pairs that
    /// dropped.
    #[cfg(test)]
    pub(crate) fn without_pairs(&mut self) -> usize {
        self.prepare();
        let mut dropped = 0;
        for g in &mut self.groups {
            dropped += g.layout.pairs.len();
            g.layout.pairs.clear();
            g.layout.pair_fixes.clear();
        }
        dropped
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
    /// state it had before the step, and goes on as if the step had not been tried.
    ///
    /// The implicit schemes start a step's Newton iteration from the matrices their
    /// last step converged with (same dt, scheme and degrees of freedom), which saves
    /// forming them anew (O(n³)) on most steps. Either start iterates to the same
    /// Newton tolerance (updates below 1e-12·(1 + |q̇|); one from matrices not formed
    /// in that iteration counts only when it is at most half the update before it, so
    /// they are seen to contract), and the result depends on that history at the
    /// level of that tolerance. A write of the state or the model
    /// (anything but τ: q, q̇, gravity, the integrator, joint damping, springs,
    /// armature, joint and effort limits, external forces; not [`World::set_limits`],
    /// whose bounds only check results) drops the kept matrices, so a world set to a
    /// state steps exactly as one just built in it.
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
            super::systems::check(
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
    pub(super) fn base_acceleration(&self) -> Motion {
        Motion::new(DVec3::ZERO.into(), (-self.gravity).into())
    }

    pub(super) fn prepare(&mut self) {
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
    pub(super) fn clamp_efforts(&mut self) {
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
    pub(super) fn rebuild(&mut self) {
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
    pub(super) fn give_trees(&mut self) {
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
    pub(super) fn cache_limit_inertias(&mut self) {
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
