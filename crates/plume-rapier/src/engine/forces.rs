//! The forces written onto the link bodies at the start of each step: joint forces τ
//! as equal and opposite pairs, damping pairs, and external forces (the mapping is in
//! the parent module's doc).

use super::coords::rapier_to_plume_velocity;
use super::{vector, Articulation, RapierWorld};
use glam::DVec3;
use plume_core::JointKind;

impl Articulation {
    /// Whether force pairs or external forces must be written this step.
    fn needs_forces(&self) -> bool {
        self.tau.iter().any(|&t| t != 0.0)
            || !self.external.is_empty()
            || self.links.iter().any(|l| l.pair_damping.is_some())
    }
}

impl RapierWorld {
    /// Write τ, pair damping and external forces onto the link bodies as forces and
    /// torques (see the mapping doc), in the world at the start of the step.
    pub(super) fn apply_forces(&mut self) {
        let physics = &mut self.physics;
        let bodies = &mut physics.bodies;
        for a in &mut self.articulations {
            let due = a.needs_forces();
            if !due && !a.forces_written {
                continue;
            }
            for l in &a.links {
                bodies[l.body].reset_forces(false);
                bodies[l.body].reset_torques(false);
            }
            a.forces_written = due;
            if !due {
                continue;
            }
            let mb = &physics.multibody_joints[a.multibody];
            for l in &a.links {
                let Some(iv) = l.v_index else { continue };
                let n = l.kind.nv();
                let mut t = [0.0; 6];
                t[..n].copy_from_slice(&a.tau[iv..iv + n]);
                if let Some(c) = &l.pair_damping {
                    let s = Self::joint_state(mb, l);
                    let v = rapier_to_plume_velocity(l.kind, s.rotation, &s.velocity);
                    for k in 0..n {
                        t[k] -= c[k] * v[k];
                    }
                }
                if t.iter().all(|&x| x == 0.0) {
                    continue;
                }
                let child = &bodies[l.body];
                let pose = *child.position();
                let rot = |v: DVec3| pose.rotation * vector(v);
                match l.kind {
                    JointKind::Revolute => {
                        let torque = rot(l.axis * t[0]);
                        bodies[l.body].add_torque(torque, true);
                        if !l.on_base {
                            bodies[l.parent_body].add_torque(-torque, true);
                        }
                    }
                    JointKind::Prismatic => {
                        // Both forces at the child's centre of mass: the pair does work
                        // only through the joint's own sliding velocity.
                        let point = child.center_of_mass();
                        let force = rot(l.axis * t[0]);
                        bodies[l.body].add_force(force, true);
                        if !l.on_base {
                            bodies[l.parent_body].add_force_at_point(-force, point, true);
                        }
                    }
                    JointKind::Spherical => {
                        let torque = rot(DVec3::new(t[0], t[1], t[2]));
                        bodies[l.body].add_torque(torque, true);
                        if !l.on_base {
                            bodies[l.parent_body].add_torque(-torque, true);
                        }
                    }
                    JointKind::Free => {
                        // The force acts at the child frame's origin (plume's τ is the
                        // wrench there, in the child frame), the reaction at the same
                        // point of the parent.
                        let point = pose.translation;
                        let force = rot(DVec3::new(t[0], t[1], t[2]));
                        let torque = rot(DVec3::new(t[3], t[4], t[5]));
                        bodies[l.body].add_force_at_point(force, point, true);
                        bodies[l.body].add_torque(torque, true);
                        if !l.on_base {
                            bodies[l.parent_body].add_force_at_point(-force, point, true);
                            bodies[l.parent_body].add_torque(-torque, true);
                        }
                    }
                    JointKind::Fixed => {}
                }
            }
            for (i, e) in &a.external {
                let body = &mut bodies[a.links[*i].body];
                let point = body.position() * vector(e.point);
                body.add_force_at_point(vector(e.force), point, true);
                body.add_torque(vector(e.torque), true);
            }
        }
    }
}
