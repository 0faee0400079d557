//! Forward kinematics and energy.

use super::dense;
use super::dynamics::DenseLinks;
use super::ArticulationModel;
use crate::joint::Placement;
use glam::DVec3;

/// Kinetic and potential energy of an articulation, in J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// `½ Σ vᵢᵀ Iᵢ vᵢ` (equal to `½ q̇ᵀ M q̇`, plus nothing for armature).
    pub kinetic: f64,
    /// `−Σ mᵢ g·cᵢ` with `cᵢ` the world com of link i (zero at the world origin).
    pub potential: f64,
}

impl Energy {
    /// Kinetic plus potential.
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// The world pose of every link frame at `q`: `pose_i = pose_parent · J_i · joint(q_i)`.
pub fn forward_kinematics(model: &ArticulationModel, q: &[f64]) -> Vec<Placement> {
    if model.has_mimic() {
        return forward_kinematics(&model.without_mimic(), &model.full_q(q));
    }
    let mut out: Vec<Placement> = Vec::with_capacity(model.links.len());
    for l in &model.links {
        let (r_local, p_local) = l.joint.transform(&q[l.q_range()]).pose();
        let pose = match l.parent {
            None => Placement {
                rotation: r_local,
                translation: p_local,
            },
            Some(p) => {
                let pp = out[p];
                Placement {
                    rotation: pp.rotation * r_local,
                    translation: pp.translation + pp.rotation * p_local,
                }
            }
        };
        out.push(pose);
    }
    out
}

/// The world position of every link's centre of mass at `q`.
pub fn com_positions(model: &ArticulationModel, q: &[f64]) -> Vec<DVec3> {
    forward_kinematics(model, q)
        .iter()
        .zip(&model.links)
        .map(|(pose, l)| pose.translation + pose.rotation * l.body.com)
        .collect()
}

/// Every link's spatial velocity in its own frame, `vᵢ = X_up·v_λ + Sᵢ q̇ᵢ`
/// (`[ω; v]`, angular first).
pub fn link_velocities(model: &ArticulationModel, q: &[f64], qd: &[f64]) -> Vec<dense::Vec6> {
    if model.has_mimic() {
        let full = model.without_mimic();
        return link_velocities(&full, &model.full_q(q), &model.full_v(qd));
    }
    let d = DenseLinks::new(model, q);
    let mut v: Vec<dense::Vec6> = Vec::with_capacity(model.links.len());
    for (i, l) in model.links.iter().enumerate() {
        let vp = l.parent.map_or([0.0; 6], |p| v[p]);
        let vj = d.s_times(i, &qd[l.v_range()]);
        v.push(dense::add(&dense::mul_vec(&d.x_up[i], &vp), &vj));
    }
    v
}

/// Kinetic and potential energy at `(q, qd)` under `gravity`.
pub fn energy(model: &ArticulationModel, gravity: DVec3, q: &[f64], qd: &[f64]) -> Energy {
    if model.has_mimic() {
        let full = model.without_mimic();
        return energy(&full, gravity, &model.full_q(q), &model.full_v(qd));
    }
    let d = DenseLinks::new(model, q);
    let kinetic = link_velocities(model, q, qd)
        .iter()
        .zip(&d.inertia)
        .map(|(v, i)| 0.5 * dense::dot(v, &dense::mul_vec(i, v)))
        .sum();
    let potential = com_positions(model, q)
        .iter()
        .zip(&model.links)
        .map(|(c, l)| -l.body.mass * gravity.dot(*c))
        .sum();
    Energy { kinetic, potential }
}

/// Total momentum of an articulation in world coordinates about the world origin:
/// `(linear, angular)`, in kg·m/s and kg·m²/s.
pub fn momentum(model: &ArticulationModel, q: &[f64], qd: &[f64]) -> (DVec3, DVec3) {
    if model.has_mimic() {
        return momentum(&model.without_mimic(), &model.full_q(q), &model.full_v(qd));
    }
    let d = DenseLinks::new(model, q);
    let poses = forward_kinematics(model, q);
    let mut linear = DVec3::ZERO;
    let mut angular = DVec3::ZERO;
    for ((v, i), pose) in link_velocities(model, q, qd)
        .iter()
        .zip(&d.inertia)
        .zip(&poses)
    {
        // h = I·v in the link frame, [angular about the link origin; linear].
        let h = dense::mul_vec(i, v);
        let lin = pose.rotation * DVec3::new(h[3], h[4], h[5]);
        let ang = pose.rotation * DVec3::new(h[0], h[1], h[2]);
        linear += lin;
        angular += ang + pose.translation.cross(lin);
    }
    (linear, angular)
}
