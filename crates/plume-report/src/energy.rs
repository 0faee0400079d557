//! The energy that a conservative scene keeps, and the unit the drift is counted in.

use glam::DVec3;
use plume_core::{reference, ArticulationModel, ArticulationSpec, Frame, JointKind};
use std::fmt;

/// Evaluates the conserved energy of one articulation along a run.
pub(crate) struct EnergyMeter {
    model: ArticulationModel,
    /// The same tree with mimic joints as joints of their own (`model` itself without
    /// them), whose joint components store energy too.
    full: ArticulationModel,
    gravity: DVec3,
}

impl EnergyMeter {
    pub fn new(model: ArticulationModel, gravity: DVec3) -> Self {
        let full = model.without_mimic();
        Self {
            model,
            full,
            gravity,
        }
    }

    /// `E = T + V_gravity + Σⱼ (½ aⱼ q̇ⱼ² + ½ kⱼ (qⱼ − restⱼ)² − τⱼ qⱼ)`: plume-core's
    /// kinetic and gravitational energy, plus what the joint components store —
    /// armature a (rotor kinetic energy), springs k, and the potential of a constant
    /// applied force τ. Without damping this is what the exact dynamics conserve.
    pub fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        reference::energy(&self.model, self.gravity, q, qd).total() + self.stored(q, qd)
    }

    /// The same energy from a recorded frame, whose kinetic and gravitational parts
    /// are already summed.
    pub fn of_frame(&self, frame: &Frame) -> f64 {
        frame.energy.total() + self.stored(&frame.q, &frame.qd)
    }

    /// `Σⱼ (½ aⱼ q̇ⱼ² + ½ kⱼ (qⱼ − restⱼ)² − τⱼ qⱼ)`: what the joint components store.
    fn stored(&self, q: &[f64], qd: &[f64]) -> f64 {
        // The τ the joints apply: clamped to their effort limits.
        let tau = self.model.full_tau(&self.model.applied_forces());
        // Every joint's own coordinates, mimic joints' included.
        let (q, qd) = (&self.model.full_q(q), &self.model.full_v(qd));
        let joints: f64 = self
            .full
            .links
            .iter()
            // 1-dof joints: a constant wrench on a multi-dof joint has no potential.
            .filter(|l| l.joint.kind.nv() == 1)
            .filter_map(|l| Some((l, l.q_index?, l.v_index?)))
            .map(|(l, i, j)| {
                let armature = l.armature.map_or(0.0, |a| 0.5 * a * qd[j] * qd[j]);
                let spring = l
                    .spring
                    .map_or(0.0, |s| 0.5 * s.stiffness * (q[i] - s.rest).powi(2));
                let force = -tau[j] * q[i];
                armature + spring + force
            })
            .sum();
        joints
    }
}

/// What the energy drift is divided by.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyUnit {
    /// The unit in J.
    pub joules: f64,
    /// How it was chosen.
    pub basis: EnergyBasis,
}

/// How an [`EnergyUnit`] was chosen.
#[derive(Clone, Debug, PartialEq)]
pub enum EnergyBasis {
    /// `m·|g|·L` of `link`: its mass, the magnitude of gravity and the distance `L`
    /// from its joint frame's origin to its centre of mass. This is the potential
    /// energy the link's own swing spans (from hanging to horizontal, for a
    /// pendulum); for the thesis cube it is 1 kg · 9.81 m/s² · 0.7071 m = 6.94 J.
    MgL {
        /// The link: the first one, in spec order, with a moving joint and
        /// `m·|g|·L > 0`.
        link: String,
    },
    /// `|E₀|`, the initial energy: used when no link has `m·|g|·L > 0` (no gravity,
    /// or every centre of mass on its joint origin).
    InitialEnergy,
    /// 1 J: used when `|E₀|` is zero as well.
    Joule,
}

impl EnergyUnit {
    /// The unit of a scene: the first link's `m·|g|·L` (see [`EnergyBasis::MgL`]),
    /// else `|E₀|`, else 1 J.
    ///
    /// One link's, not the sum over links: the issue quotes the double pendulum's
    /// drift in units of one cube, and a per-link unit keeps numbers comparable
    /// between a chain and its first link.
    pub fn for_scene(spec: &ArticulationSpec, gravity: DVec3, e0: f64) -> Self {
        let g = gravity.length();
        let link = spec
            .links
            .iter()
            .filter(|l| l.joint.kind != JointKind::Fixed)
            .map(|l| (l, l.body.mass * g * l.body.com.length()))
            .find(|&(_, mgl)| mgl > 0.0);
        match link {
            Some((l, mgl)) => Self {
                joules: mgl,
                basis: EnergyBasis::MgL {
                    link: l.name.clone(),
                },
            },
            None if e0.abs() > 0.0 => Self {
                joules: e0.abs(),
                basis: EnergyBasis::InitialEnergy,
            },
            None => Self {
                joules: 1.0,
                basis: EnergyBasis::Joule,
            },
        }
    }

    /// The unit's symbol: `m·g·L`, `|E0|` or `J`.
    pub fn symbol(&self) -> &'static str {
        match self.basis {
            EnergyBasis::MgL { .. } => "m·g·L",
            EnergyBasis::InitialEnergy => "|E0|",
            EnergyBasis::Joule => "J",
        }
    }
}

impl fmt::Display for EnergyUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.basis {
            EnergyBasis::MgL { link } => write!(
                f,
                "m·g·L = {:.4} J (link \"{link}\": mass · |g| · joint-to-com distance)",
                self.joules
            ),
            EnergyBasis::InitialEnergy => write!(f, "|E0| = {:.4} J", self.joules),
            EnergyBasis::Joule => f.write_str("J"),
        }
    }
}
