//! [`World::derivatives`]: the derivatives of forward dynamics at an articulation's
//! current state (the algorithm is in [`crate::derivatives`]).

use super::World;
use crate::components::{ArticulationId, ChainSlot};
use crate::derivatives::{derivatives_with_stops, Derivatives, Stop};
use crate::error::StateError;

impl World {
    /// `∂q̈/∂q`, `∂q̈/∂q̇` and `M⁻¹ = ∂q̈/∂τ` of an articulation at its current state,
    /// analytically ([`crate::derivatives`]): the derivatives of the q̈ that
    /// [`World::forward`] computes, with the joints' damping, springs and armature, the
    /// applied τ (after effort limits), the external forces and the joint-limit stops
    /// engaged at this state.
    ///
    /// # Errors
    /// [`StateError::Invalid`] if the mass matrix is not positive definite at this `q`.
    ///
    /// # Panics
    /// If `id` is not an articulation of this world.
    pub fn derivatives(&mut self, id: ArticulationId) -> Result<Derivatives, StateError> {
        self.sync();
        self.prepare();
        let model = self.model(id);
        let (q, qd) = (self.q(id), self.qd(id));
        let mut stops = Vec::new();
        for l in model.links.iter().filter(|l| l.limit.is_some()) {
            let (Some(v), Some(slot)) = (l.v_index, self.registry.get::<ChainSlot>(l.entity))
            else {
                continue;
            };
            let g = &self.groups[slot.group as usize];
            if let Some((stiffness, damping, rest)) =
                g.limits.stop_at(slot.v as usize, &g.state.q, &g.state.qd)
            {
                stops.push(Stop {
                    v,
                    stiffness,
                    damping,
                    rest,
                });
            }
        }
        derivatives_with_stops(
            &model,
            self.gravity,
            &q,
            &qd,
            &model.applied_forces(),
            &stops,
        )
    }
}
