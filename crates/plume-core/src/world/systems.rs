//! The systems that move state between the ECS and the chain groups each step.
//!
//! Each is a cached query ([`QueryState`]) streamed chunk by chunk: *gather* copies q,
//! q̇ and the optional joint inputs into the groups' rows (found through each link's
//! [`ChainSlot`]); *scatter* copies q, q̇, q̈ back (when the world syncs). An optional
//! input whose component no link carries is not even queried.

use crate::chain::{ChainGroup, Features, EXTERNAL};
use crate::components::*;
use crate::ecs::{QueryState, Registry};
use crate::error::{StepAt, StepError};
use crate::joint::Joint;

/// The cached queries of the per-step systems.
#[derive(Debug, Default)]
pub(super) struct Systems {
    state: QueryState<(
        &'static ChainSlot,
        &'static JointPosition,
        &'static JointVelocity,
    )>,
    multi_state: QueryState<(&'static ChainSlot, &'static Joint, &'static MultiJointState)>,
    tau: QueryState<(&'static ChainSlot, &'static JointForce)>,
    multi_tau: QueryState<(&'static ChainSlot, &'static Joint, &'static MultiJointForce)>,
    damping: QueryState<(&'static ChainSlot, &'static JointDamping)>,
    multi_damping: QueryState<(
        &'static ChainSlot,
        &'static Joint,
        &'static MultiJointDamping,
    )>,
    spring: QueryState<(&'static ChainSlot, &'static JointSpring)>,
    armature: QueryState<(&'static ChainSlot, &'static JointArmature)>,
    external: QueryState<(&'static ChainSlot, &'static ExternalForce)>,
    write_state: QueryState<(
        &'static ChainSlot,
        &'static mut JointPosition,
        &'static mut JointVelocity,
        &'static mut JointAcceleration,
    )>,
    write_multi: QueryState<(
        &'static ChainSlot,
        &'static Joint,
        &'static mut MultiJointState,
    )>,
}

/// Copy one input component into its velocity row of every group.
fn gather_input<T: crate::ecs::Component>(
    query: &mut QueryState<(&'static ChainSlot, &'static T)>,
    reg: &Registry,
    groups: &mut [ChainGroup],
    mut write: impl FnMut(&mut ChainGroup, usize, &T),
) {
    query.for_each(reg, |_, (slots, values)| {
        for (s, v) in slots.iter().zip(values) {
            write(&mut groups[s.group as usize], s.v as usize, v);
        }
    });
}

/// Copy one multi-dof input component's `nv` entries into their rows.
fn gather_multi<T: crate::ecs::Component>(
    query: &mut QueryState<(&'static ChainSlot, &'static Joint, &'static T)>,
    reg: &Registry,
    groups: &mut [ChainGroup],
    values: impl Fn(&T) -> &[f64; 6],
    rows: impl Fn(&mut ChainGroup) -> &mut Vec<f64>,
) {
    query.for_each(reg, |_, (slots, joints, items)| {
        for ((s, j), item) in slots.iter().zip(joints).zip(items) {
            let g = &mut groups[s.group as usize];
            let lanes = g.layout.lanes;
            let out = rows(g);
            for (c, &x) in values(item)[..j.kind.nv()].iter().enumerate() {
                out[s.v as usize + c * lanes] = x;
            }
        }
    });
}

impl Systems {
    /// ECS → groups: q, q̇ and each optional input present in `features`.
    pub fn gather(&mut self, reg: &Registry, groups: &mut [ChainGroup], features: Features) {
        self.state.for_each(reg, |_, (slots, q, qd)| {
            for ((s, q), qd) in slots.iter().zip(q).zip(qd) {
                let st = &mut groups[s.group as usize].state;
                st.q[s.q as usize] = q.0;
                st.qd[s.v as usize] = qd.0;
            }
        });
        self.multi_state
            .for_each(reg, |_, (slots, joints, states)| {
                for ((s, j), m) in slots.iter().zip(joints).zip(states) {
                    let g = &mut groups[s.group as usize];
                    let lanes = g.layout.lanes;
                    for (c, &x) in m.q[..j.kind.nq()].iter().enumerate() {
                        g.state.q[s.q as usize + c * lanes] = x;
                    }
                    for (c, &x) in m.qd[..j.kind.nv()].iter().enumerate() {
                        g.state.qd[s.v as usize + c * lanes] = x;
                    }
                }
            });
        if features.tau {
            gather_input(&mut self.tau, reg, groups, |g, k, t| g.inputs.tau[k] = t.0);
            gather_multi(
                &mut self.multi_tau,
                reg,
                groups,
                |t| &t.0,
                |g| &mut g.inputs.tau,
            );
        }
        if features.damping {
            gather_input(&mut self.damping, reg, groups, |g, k, c| {
                g.inputs.damping[k] = c.0
            });
            gather_multi(
                &mut self.multi_damping,
                reg,
                groups,
                |c| &c.0,
                |g| &mut g.inputs.damping,
            );
        }
        if features.spring {
            gather_input(&mut self.spring, reg, groups, |g, k, s| {
                g.inputs.stiffness[k] = s.stiffness;
                g.inputs.rest[k] = s.rest;
            });
        }
        if features.armature {
            gather_input(&mut self.armature, reg, groups, |g, k, a| {
                g.inputs.armature[k] = a.0
            });
        }
        if features.external {
            self.external.for_each(reg, |_, (slots, forces)| {
                for (s, f) in slots.iter().zip(forces) {
                    let g = &mut groups[s.group as usize];
                    let lanes = g.layout.lanes;
                    let (coord, m) = (s.q as usize / lanes, s.q as usize % lanes);
                    let i = g.layout.q_link[coord];
                    // The point in the re-based frame the passes work in.
                    let point = g.layout.rebase[i * lanes + m].transpose() * f.point;
                    let values = [f.force.to_array(), f.torque.to_array(), point.to_array()];
                    for (c, &x) in values.iter().flatten().enumerate() {
                        g.inputs.external[(i * EXTERNAL + c) * lanes + m] = x;
                    }
                }
            });
        }
    }

    /// Groups → ECS: q, q̇, q̈.
    pub fn scatter_state(&mut self, reg: &mut Registry, groups: &[ChainGroup]) {
        self.write_state
            .for_each_mut(reg, |_, (slots, q, qd, qdd)| {
                for (((s, q), qd), qdd) in slots.iter().zip(q).zip(qd).zip(qdd) {
                    let st = &groups[s.group as usize].state;
                    q.0 = st.q[s.q as usize];
                    qd.0 = st.qd[s.v as usize];
                    qdd.0 = st.qdd[s.v as usize];
                }
            });
        self.write_multi
            .for_each_mut(reg, |_, (slots, joints, states)| {
                for ((s, j), m) in slots.iter().zip(joints).zip(states) {
                    let g = &groups[s.group as usize];
                    let lanes = g.layout.lanes;
                    for c in 0..j.kind.nq() {
                        m.q[c] = g.state.q[s.q as usize + c * lanes];
                    }
                    for c in 0..j.kind.nv() {
                        m.qd[c] = g.state.qd[s.v as usize + c * lanes];
                        m.qdd[c] = g.state.qdd[s.v as usize + c * lanes];
                    }
                }
            });
    }
}

/// Bounds a step's result must respect, beyond being finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest allowed |q̇| (rad/s or m/s); `f64::INFINITY` for none.
    pub max_qd: f64,
    /// Largest allowed |q̈| (rad/s² or m/s²); `f64::INFINITY` for none.
    pub max_qdd: f64,
}

impl Limits {
    /// The bounds plume's tools start with (`plume run`, a Python `World` or `Batch`):
    /// |q̈| ≤ 10⁶ rad/s² or m/s², |q̇| unbounded. They stop a run whose input is absurd
    /// (a τ of 10³⁰⁰ N·m) at its first step instead of carrying q ≈ 10²⁹⁶ on; a light
    /// link driven at full effort can pass them too (the robot tests' random states
    /// reach ~3·10⁶), so lift them for that. A Rust [`crate::World`] starts with
    /// [`Limits::default`].
    pub const TOOLS: Limits = Limits {
        max_qd: f64::INFINITY,
        max_qdd: 1e6,
    };
}

impl Default for Limits {
    /// No bounds beyond finiteness.
    fn default() -> Self {
        Self {
            max_qd: f64::INFINITY,
            max_qdd: f64::INFINITY,
        }
    }
}

/// Whether every named state array of `g` is finite, in one sweep.
fn all_finite(g: &ChainGroup, quantities: &[Quantity]) -> bool {
    quantities
        .iter()
        .all(|q| ChainGroup::first_non_finite(q.values(g)).is_none())
}

/// A state array that [`check`] inspects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Quantity {
    Qdd,
    Qd,
    Q,
}

impl Quantity {
    fn values(self, g: &ChainGroup) -> &[f64] {
        match self {
            Quantity::Qdd => &g.state.qdd,
            Quantity::Qd => &g.state.qd,
            Quantity::Q => &g.state.q,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Quantity::Qdd => "qdd",
            Quantity::Qd => "qd",
            Quantity::Q => "q",
        }
    }
}

/// The first non-finite value among the given state arrays, or the first beyond its
/// limit, as an error naming its link.
pub(super) fn check(
    reg: &Registry,
    groups: &[ChainGroup],
    quantities: &[Quantity],
    limits: &Limits,
    step: u64,
    time: f64,
) -> Result<(), StepError> {
    let name = |g: &ChainGroup, quantity: Quantity, k: usize| {
        let e = if quantity == Quantity::Q {
            g.layout.entity_of_q_row(k)
        } else {
            g.layout.entity_of_v_row(k)
        };
        let link = reg
            .get::<LinkName>(e)
            .map_or(String::new(), |n| n.0.clone());
        let member = reg.get::<Member>(e).expect("a link is a member").0.index();
        (link, member)
    };
    // The common case first: every value finite and no limit set (v·0 is NaN exactly
    // for a non-finite v). Only a failure, or a limit, looks further.
    let unlimited = !(limits.max_qd.is_finite() || limits.max_qdd.is_finite());
    if unlimited && groups.iter().all(|g| all_finite(g, quantities)) {
        return Ok(());
    }
    for g in groups {
        for &quantity in quantities {
            let values = quantity.values(g);
            let limit = match quantity {
                Quantity::Qdd => limits.max_qdd,
                Quantity::Qd => limits.max_qd,
                Quantity::Q => f64::INFINITY,
            };
            let which = quantity;
            let quantity = quantity.name();
            if let Some(k) = ChainGroup::first_non_finite(values) {
                let (link, articulation) = name(g, which, k);
                return Err(StepError::NonFinite {
                    at: StepAt { step, time },
                    link,
                    articulation,
                    quantity,
                    value: values[k],
                });
            }
            if limit.is_finite() {
                if let Some(k) = values.iter().position(|v| v.abs() > limit) {
                    let ((link, articulation), value) = (name(g, which, k), values[k]);
                    return Err(StepError::LimitExceeded {
                        at: StepAt { step, time },
                        link,
                        articulation,
                        quantity,
                        value,
                        limit,
                    });
                }
            }
        }
    }
    Ok(())
}
