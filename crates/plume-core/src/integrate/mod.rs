//! Time integrators: each advances a chain group's state by one step `dt`, calling
//! forward dynamics as often as its scheme needs. They live side by side here, one
//! small module each, and none allocates per step.

mod semi_implicit_euler;

use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// The integration scheme a [`crate::World`] steps with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Integrator {
    /// Semi-implicit (symplectic) Euler, the default:
    /// `q̇ ← q̇ + dt·q̈(q, q̇)`, then `q ← q + dt·q̇` with the new q̇.
    /// One forward-dynamics evaluation per step; first order; energy is not exactly
    /// conserved on non-separable systems such as the double pendulum.
    #[default]
    SemiImplicitEuler,
}

impl Integrator {
    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::SemiImplicitEuler => "semi-implicit-euler",
        }
    }

    /// Advance `group` by `dt`. On return `state.qdd` holds q̈ at the start of the step.
    pub(crate) fn step(self, group: &mut ChainGroup, a_base: Motion, dt: f64) {
        match self {
            Integrator::SemiImplicitEuler => semi_implicit_euler::step(group, a_base, dt),
        }
    }
}
