//! Building a plume articulation as a rapier multibody (the mapping is in the parent
//! module's doc).

use super::super::rapier::dynamics::{GenericJointBuilder, JointAxesMask, RigidBodyBuilder};
use super::super::rapier::math::{Pose, Rotation};
use super::super::rapier::parry::mass_properties::MassProperties;
use super::super::Real;
use super::{spatial_axis, vector, Articulation, Link, RapierId, RapierWorld};
use crate::inertia::principal_axes;
use crate::RapierError;
use glam::{DMat3, DQuat, DVec3};
use plume_core::model::ModelLink;
use plume_core::{ArticulationModel, ArticulationSpec, JointKind};

impl RapierWorld {
    /// Validate `spec` (as plume does) and build it as a new multibody on its own fixed
    /// base. On error the world may hold bodies of the failed articulation, but no
    /// articulation refers to them.
    pub fn add_articulation(&mut self, spec: &ArticulationSpec) -> Result<RapierId, RapierError> {
        let (model, q, qd) = plume_model(spec, self.gravity)?;
        check_representable(&model, spec)?;
        let physics = &mut self.physics;
        let base = physics.bodies.insert(RigidBodyBuilder::fixed());
        let mut links: Vec<Link> = Vec::with_capacity(model.links.len());
        for l in &model.links {
            let b = &l.body;
            let (moments, axes) = principal_axes(b.inertia);
            let mprops = MassProperties::with_principal_inertia_frame(
                vector(b.com),
                b.mass as Real,
                vector(moments),
                rotation(axes),
            );
            let body = physics.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .additional_mass_properties(mprops)
                    // A pendulum at rest must not be put to sleep mid-comparison.
                    .can_sleep(false),
            );
            let j = &l.joint;
            let at_j = pose(j.origin.rotation, j.origin.translation);
            let (locked, frame1, frame2) = match j.kind {
                JointKind::Fixed => (JointAxesMask::LOCKED_FIXED_AXES, at_j, Pose::IDENTITY),
                // Ball and free joints: frame1 = J, frame2 = identity, so that rapier's
                // joint rotation and linear coordinates are plume's q (`coords.rs`).
                JointKind::Spherical => {
                    (JointAxesMask::LOCKED_SPHERICAL_AXES, at_j, Pose::IDENTITY)
                }
                JointKind::Free => (JointAxesMask::empty(), at_j, Pose::IDENTITY),
                kind => {
                    let r_a = x_to(j.axis);
                    let locked = if kind == JointKind::Revolute {
                        JointAxesMask::LOCKED_REVOLUTE_AXES
                    } else {
                        JointAxesMask::LOCKED_PRISMATIC_AXES
                    };
                    (
                        locked,
                        pose(j.origin.rotation * r_a, j.origin.translation),
                        pose(r_a, DVec3::ZERO),
                    )
                }
            };
            let joint = GenericJointBuilder::new(locked)
                .local_frame1(frame1)
                .local_frame2(frame2)
                .contacts_enabled(false)
                .build();
            let (parent_body, on_base) = match l.parent {
                None => (base, true),
                Some(p) => (links[p].body, false),
            };
            physics
                .multibody_joints
                .insert(parent_body, body, joint, true)
                .ok_or_else(|| RapierError::Rejected {
                    link: l.name.clone(),
                })?;
            links.push(Link {
                body,
                parent_body,
                on_base,
                link_id: 0,
                kind: j.kind,
                axis: j.axis,
                assembly: None,
                q_index: l.q_index,
                v_index: l.v_index,
                pair_damping: None,
            });
        }
        // Mass properties now, not at the first step: the kinematics below need the
        // centres of mass.
        for link in &links {
            physics.bodies[link.body].recompute_mass_properties_from_colliders(&physics.colliders);
        }
        let rejected = || RapierError::Rejected {
            link: model.links[0].name.clone(),
        };
        let multibody = physics
            .multibody_joints
            .rigid_body_link(base)
            .ok_or_else(rejected)?
            .multibody;
        for link in &mut links {
            let id = physics
                .multibody_joints
                .rigid_body_link(link.body)
                .ok_or_else(rejected)?;
            if id.multibody != multibody {
                return Err(rejected());
            }
            link.link_id = id.id;
        }
        let mb = physics
            .multibody_joints
            .get_multibody_mut(multibody)
            .ok_or_else(rejected)?;
        // The root starts as a free 6-dof joint until the kinematics see that the base
        // is fixed; only then do the assembly ids below mean the link dofs.
        mb.forward_kinematics(&physics.bodies, true);
        if mb.ndofs() != model.nv {
            return Err(rejected());
        }
        for (link, l) in links.iter_mut().zip(&model.links) {
            if l.v_index.is_none() {
                continue;
            }
            let a = mb.link(link.link_id).ok_or_else(rejected)?.assembly_id();
            link.assembly = Some(a);
            let (native, pairs) = damping(l);
            for (k, c) in native.iter().enumerate() {
                mb.damping_mut()[a + k] = *c as Real;
            }
            link.pair_damping = pairs;
            mb.armature_mut()[a] = l.armature.unwrap_or(0.0) as Real;
            if let Some(s) = l.spring {
                let axis = spatial_axis(link.kind);
                mb.link_mut(link.link_id)
                    .ok_or_else(rejected)?
                    .joint
                    .set_spring(axis, s.stiffness as Real, s.rest as Real);
            }
        }
        let tau = model.applied_forces();
        let external = model
            .links
            .iter()
            .enumerate()
            .filter_map(|(i, l)| l.external.map(|e| (i, e)))
            .collect();
        self.articulations.push(Articulation {
            multibody,
            links,
            model,
            tau,
            external,
            forces_written: false,
            accel_frames: None,
        });
        let id = RapierId(self.articulations.len() - 1);
        self.set_state(id, &q, &qd)?;
        Ok(id)
    }
}

/// Validate with plume and take its model (axes normalised, coordinates numbered) and
/// initial state (neutral where the spec gives none, quaternions normalised).
fn plume_model(
    spec: &ArticulationSpec,
    gravity: DVec3,
) -> Result<(ArticulationModel, Vec<f64>, Vec<f64>), RapierError> {
    let mut world = plume_core::World::new(gravity);
    let id = world.add_articulation(spec)?;
    Ok((world.model(id), world.q(id), world.qd(id)))
}

/// rapier's damping for a joint, per dof in rapier's order, and the damping left to
/// force pairs (plume's order), if any.
///
/// rapier damps its own velocity coordinates, which for a ball or free joint are in the
/// parent-side frame (`coords.rs`): `−c·ω` there is plume's `−c·ω_c` in the child frame
/// exactly when c is the same for the three axes (`R·(c·I)·Rᵀ = c·I`), and likewise for
/// a free joint's three linear axes. A triple whose coefficients differ is damped by
/// `−diag(c)·q̇` in the child frame as a force pair instead, evaluated at the start of
/// each step (explicit, where rapier's own damping is implicit).
fn damping(l: &ModelLink) -> (Vec<f64>, Option<Vec<f64>>) {
    let n = l.joint.kind.nv();
    let c = l.damping.clone().unwrap_or_else(|| vec![0.0; n]);
    if !l.joint.kind.is_multi() {
        return (c, None);
    }
    let (mut native, mut pairs) = (c.clone(), c);
    for (n, p) in native.chunks_mut(3).zip(pairs.chunks_mut(3)) {
        if n.iter().all(|&x| x == n[0]) {
            p.fill(0.0);
        } else {
            n.fill(0.0);
        }
    }
    let any_pairs = pairs.iter().any(|&x| x != 0.0);
    (native, any_pairs.then_some(pairs))
}

/// Every number rapier will store must survive the conversion to `Real` (a no-op in
/// f64; in f32, magnitudes beyond 3.4e38 or masses that round to 0 fail).
fn check_representable(
    model: &ArticulationModel,
    spec: &ArticulationSpec,
) -> Result<(), RapierError> {
    for (l, s) in model.links.iter().zip(&spec.links) {
        if let Some(m) = &l.mimic {
            return Err(RapierError::Unsupported {
                link: l.name.clone(),
                reason: format!(
                    "mimic: rapier's multibodies have no mimic joints (this one follows \"{}\")",
                    model.links[m.leader].name
                ),
            });
        }
        let o = &l.joint.origin;
        let mut values = vec![("mass", l.body.mass)];
        values.extend(s.q.iter().map(|&x| ("q", x)));
        values.extend(s.qd.iter().map(|&x| ("qd", x)));
        values.extend(l.body.com.to_array().map(|x| ("com", x)));
        values.extend(l.body.inertia.to_cols_array().map(|x| ("inertia", x)));
        values.extend(o.translation.to_array().map(|x| ("joint.origin", x)));
        values.extend(l.tau.iter().flatten().map(|&x| ("tau", x)));
        values.extend(l.damping.iter().flatten().map(|&x| ("damping", x)));
        values.extend(l.armature.map(|x| ("armature", x)));
        values.extend(l.spring.map(|x| ("stiffness", x.stiffness)));
        values.extend(l.spring.map(|x| ("rest", x.rest)));
        if let Some(e) = &l.external {
            values.extend(e.force.to_array().map(|x| ("external.force", x)));
            values.extend(e.torque.to_array().map(|x| ("external.torque", x)));
            values.extend(e.point.to_array().map(|x| ("external.point", x)));
        }
        // parry stores a principal moment's inverse and takes 1/0 as 0, i.e. a zero
        // moment (a point mass, a rod) becomes an *infinite* one in rapier, and its
        // multibody solver then inverts a singular matrix: refuse what it cannot hold.
        let [smallest, ..] = l.body.principal_moments();
        if l.body.mass > 0.0 && smallest <= l.body.round_off() {
            return Err(RapierError::Unsupported {
                link: l.name.clone(),
                reason: format!(
                    "inertia: a principal moment is {smallest:e}; rapier reads a zero moment as \
                     infinite (plume simulates it)"
                ),
            });
        }
        for (field, x) in values {
            let r = x as Real;
            // A massless link (mass 0 exactly, as plume allows) is a massless body in
            // rapier too; a positive mass that rounds to 0 in f32 would be one only there.
            if !r.is_finite() || (field == "mass" && x > 0.0 && r == 0.0) {
                return Err(RapierError::Unsupported {
                    link: l.name.clone(),
                    reason: format!("{field} = {x} is outside rapier's range"),
                });
            }
        }
    }
    Ok(())
}

/// A rotation taking +x to the unit vector `a` (any twist about `a` will do).
fn x_to(a: DVec3) -> DMat3 {
    let u = a.any_orthonormal_vector();
    DMat3::from_cols(a, u, a.cross(u))
}

fn rotation(m: DMat3) -> Rotation {
    let q = DQuat::from_mat3(&m).normalize();
    Rotation::from_xyzw(q.x as Real, q.y as Real, q.z as Real, q.w as Real)
}

fn pose(r: DMat3, t: DVec3) -> Pose {
    Pose::from_parts(vector(t), rotation(r))
}
