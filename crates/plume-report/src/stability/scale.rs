//! The energy a scene has to exchange: the unit of the stability report's energy gains.

use glam::DVec3;
use plume_core::{reference, ArticulationSpec, BuildError, World};
use std::fmt;

/// The energy scale `E_s` of a scene, in J: what its parts can trade between them.
///
/// `E_s = Σᵢ mᵢ·|g|·dᵢ + T₀ + Σⱼ ½·kⱼ·(q₀ⱼ − restⱼ)² + Σⱼ |τⱼ|·(1 rad or 1 m)`, where
/// `dᵢ` is the length of the path from the root joint to link i's centre of mass
/// (joint offsets along the chain plus the link's own joint-to-com distance). The
/// first term is the potential energy the whole articulation spans when it swings
/// from hanging to horizontal — unlike [`crate::EnergyUnit`]'s single-link `m·g·L`,
/// it grows with the chain, so a 1000-link rope and a double pendulum are judged
/// against their own energy, not their first link's. Then the initial kinetic energy
/// (with armature), the initial spring energy, and the work of each constant joint
/// force over one unit of its coordinate. 1 J if all of them are zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyScale {
    /// `E_s`, J (the sum of the parts below, or 1 J if that is zero).
    pub joules: f64,
    /// `Σᵢ mᵢ·|g|·dᵢ`, J.
    pub gravity: f64,
    /// `T₀`, J.
    pub kinetic: f64,
    /// `Σⱼ ½·kⱼ·(q₀ⱼ − restⱼ)²`, J.
    pub spring: f64,
    /// `Σⱼ |τⱼ|` × 1 rad or 1 m, J.
    pub force: f64,
}

impl EnergyScale {
    /// The scale of `spec` under `gravity`.
    pub fn of(spec: &ArticulationSpec, gravity: DVec3) -> Result<Self, BuildError> {
        spec.validate()?;
        let parents: Vec<Option<usize>> = spec
            .links
            .iter()
            .map(|l| {
                let p = l.parent.as_ref()?;
                spec.links.iter().position(|o| &o.name == p)
            })
            .collect();
        let g = gravity.length();
        let mut reach = vec![0.0; spec.links.len()];
        let mut grav = 0.0;
        for (i, l) in spec.links.iter().enumerate() {
            // Parent-before-child: the parent's path length to its frame is known.
            let to_frame = match parents[i] {
                None => 0.0,
                Some(p) => reach[p] + l.joint.origin.translation.length(),
            };
            reach[i] = to_frame;
            grav += l.body.mass * g * (to_frame + l.body.com.length());
        }
        let mut world = World::new(gravity);
        let id = world.add_articulation(spec)?;
        let (q, qd) = (world.q(id), world.qd(id));
        let model = world.model(id);
        let mut kinetic = reference::energy(&model, gravity, &q, &qd).kinetic;
        // The joint components of every joint, mimic joints' included.
        let (q, qd) = (model.full_q(&q), model.full_v(&qd));
        let model = model.without_mimic();
        let (mut spring, mut force) = (0.0, 0.0);
        for l in &model.links {
            let (Some(i), Some(j)) = (l.q_index, l.v_index) else {
                continue;
            };
            kinetic += l.armature.map_or(0.0, |a| 0.5 * a * qd[j] * qd[j]);
            spring += l
                .spring
                .map_or(0.0, |s| 0.5 * s.stiffness * (q[i] - s.rest).powi(2));
            force += l.tau.iter().flatten().map(|t| t.abs()).sum::<f64>();
        }
        let sum = grav + kinetic + spring + force;
        Ok(Self {
            joules: if sum > 0.0 { sum } else { 1.0 },
            gravity: grav,
            kinetic,
            spring,
            force,
        })
    }
}

impl fmt::Display for EnergyScale {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "E_s = {:.4} J", self.joules)?;
        let parts: Vec<String> = [
            ("gravity", self.gravity),
            ("kinetic", self.kinetic),
            ("springs", self.spring),
            ("forces", self.force),
        ]
        .iter()
        .filter(|(_, v)| *v > 0.0)
        .map(|(name, v)| format!("{name} {v:.4}"))
        .collect();
        if !parts.is_empty() {
            write!(f, " ({})", parts.join(" + "))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;
    use plume_core::{Body, Joint, LinkSpec};
    use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};

    #[test]
    fn the_thesis_double_pendulum_spans_four_cubes() {
        let cube = Body::new(
            1.0,
            DVec3::new(0.0, -FRAC_1_SQRT_2, 0.0),
            DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
        );
        let elbow = Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -SQRT_2, 0.0), DVec3::ZERO);
        let spec = ArticulationSpec::new()
            .link(LinkSpec::new("upper", cube, Joint::revolute(DVec3::Z)).q(0.5))
            .link(LinkSpec::new("lower", cube, elbow).parent("upper"));
        let s = EnergyScale::of(&spec, DVec3::new(0.0, -9.81, 0.0)).unwrap();
        // d = 0.7071 and 1.4142 + 0.7071: 4·0.7071 cube heights of 9.81 J each.
        let expected = 9.81 * 4.0 * FRAC_1_SQRT_2;
        // Sums of a few f64 products: round-off only.
        assert!((s.gravity - expected).abs() < 1e-12, "{s}");
        assert_eq!((s.kinetic, s.spring, s.force), (0.0, 0.0, 0.0));
        assert_eq!(s.joules, s.gravity);
    }
}
