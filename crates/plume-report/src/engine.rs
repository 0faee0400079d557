//! What steps a scene in a report: one of plume's integrators, or rapier3d-f64.

use crate::labels::integrator_label;
use plume_core::Integrator;

/// What steps a scene: one of plume's integrators, or rapier3d-f64 (plume's reference
/// engine) through [`plume_rapier::RapierWorld`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Engine {
    /// plume with this integrator (implicit joint springs and dampers on, the default).
    Plume(Integrator),
    /// rapier3d-f64: a multibody stepped at the same h, each step split into
    /// `substeps` substeps of h / `substeps` ([`plume_rapier::RapierWorld::set_substeps`]).
    Rapier {
        /// Substeps per step, ≥ 1.
        substeps: usize,
    },
}

impl Engine {
    /// rapier3d-f64 with one substep per step, as `plume compare` runs it.
    pub const RAPIER: Engine = Engine::Rapier { substeps: 1 };

    /// The integrator's label ([`integrator_label`]); `rapier-f64` for rapier with one
    /// substep, `rapier-f64-x4` with four.
    pub fn label(&self) -> String {
        match self {
            Engine::Plume(i) => integrator_label(*i),
            Engine::Rapier { substeps: 1 } => "rapier-f64".into(),
            Engine::Rapier { substeps } => format!("rapier-f64-x{substeps}"),
        }
    }
}

impl From<Integrator> for Engine {
    fn from(integrator: Integrator) -> Self {
        Engine::Plume(integrator)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels() {
        assert_eq!(Engine::Plume(Integrator::Rk4).label(), "rk4");
        assert_eq!(Engine::RAPIER.label(), "rapier-f64");
        assert_eq!(Engine::Rapier { substeps: 4 }.label(), "rapier-f64-x4");
    }
}
