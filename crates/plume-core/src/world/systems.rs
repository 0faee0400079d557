//! The systems that move state between the ECS and the chain groups each step.
//!
//! Each is a cached query ([`QueryState`]) streamed chunk by chunk: *gather* copies q,
//! q̇ and the optional joint inputs into the groups' rows (found through each link's
//! [`ChainSlot`]); *scatter* copies q, q̇, q̈ back (when the world syncs). An optional
//! input whose component no link carries is not even queried.

use crate::chain::{ChainGroup, Features};
use crate::components::*;
use crate::ecs::{QueryState, Registry};
use crate::error::StepError;

/// The cached queries of the per-step systems.
#[derive(Debug, Default)]
pub(super) struct Systems {
    state: QueryState<(
        &'static ChainSlot,
        &'static JointPosition,
        &'static JointVelocity,
    )>,
    tau: QueryState<(&'static ChainSlot, &'static JointForce)>,
    damping: QueryState<(&'static ChainSlot, &'static JointDamping)>,
    spring: QueryState<(&'static ChainSlot, &'static JointSpring)>,
    armature: QueryState<(&'static ChainSlot, &'static JointArmature)>,
    write_state: QueryState<(
        &'static ChainSlot,
        &'static mut JointPosition,
        &'static mut JointVelocity,
        &'static mut JointAcceleration,
    )>,
}

/// Copy one input component into its row of every group.
fn gather_input<T: crate::ecs::Component>(
    query: &mut QueryState<(&'static ChainSlot, &'static T)>,
    reg: &Registry,
    groups: &mut [ChainGroup],
    mut write: impl FnMut(&mut ChainGroup, usize, &T),
) {
    query.for_each(reg, |_, (slots, values)| {
        for (s, v) in slots.iter().zip(values) {
            write(&mut groups[s.group as usize], s.slot as usize, v);
        }
    });
}

impl Systems {
    /// ECS → groups: q, q̇ and each optional input present in `features`.
    pub fn gather(&mut self, reg: &Registry, groups: &mut [ChainGroup], features: Features) {
        self.state.for_each(reg, |_, (slots, q, qd)| {
            for ((s, q), qd) in slots.iter().zip(q).zip(qd) {
                let st = &mut groups[s.group as usize].state;
                st.q[s.slot as usize] = q.0;
                st.qd[s.slot as usize] = qd.0;
            }
        });
        if features.tau {
            gather_input(&mut self.tau, reg, groups, |g, k, t| g.inputs.tau[k] = t.0);
        }
        if features.damping {
            gather_input(&mut self.damping, reg, groups, |g, k, c| {
                g.inputs.damping[k] = c.0
            });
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
    }

    /// Groups → ECS: q, q̇, q̈.
    pub fn scatter_state(&mut self, reg: &mut Registry, groups: &[ChainGroup]) {
        self.write_state
            .for_each_mut(reg, |_, (slots, q, qd, qdd)| {
                for (((s, q), qd), qdd) in slots.iter().zip(q).zip(qd).zip(qdd) {
                    let st = &groups[s.group as usize].state;
                    q.0 = st.q[s.slot as usize];
                    qd.0 = st.qd[s.slot as usize];
                    qdd.0 = st.qdd[s.slot as usize];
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
    let name = |g: &ChainGroup, k: usize| {
        let e = g.layout.entity[k];
        reg.get::<LinkName>(e)
            .map_or(String::new(), |n| n.0.clone())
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
            let quantity = quantity.name();
            if let Some(k) = ChainGroup::first_non_finite(values) {
                let link = name(g, k);
                return Err(StepError::NonFinite {
                    step,
                    time,
                    link,
                    quantity,
                    value: values[k],
                });
            }
            if limit.is_finite() {
                if let Some(k) = values.iter().position(|v| v.abs() > limit) {
                    let (link, value) = (name(g, k), values[k]);
                    return Err(StepError::LimitExceeded {
                        step,
                        time,
                        link,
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
