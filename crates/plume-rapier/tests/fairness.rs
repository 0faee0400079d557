//! The rapier defaults that would make a comparison unfair, each pinned twice: once
//! showing what rapier does on its own, once showing what `RapierWorld` does instead.

mod common;

use common::*;
use glam::{DMat3, DVec3};
use plume_core::{reference, ArticulationSpec, Body, Joint, LinkSpec, World};
use plume_rapier::f64::rapier::math::{Matrix, Vector};
use plume_rapier::f64::rapier::prelude::{
    IntegrationParameters, MassProperties, PhysicsWorld, RevoluteJointBuilder, RigidBodyBuilder,
};
use plume_rapier::RapierWorld;

/// A rapier world with one dynamic body on a fixed base through a revolute multibody
/// joint about z, built the plain rapier way.
fn raw_pendulum() -> (
    PhysicsWorld,
    plume_rapier::f64::rapier::prelude::RigidBodyHandle,
) {
    let mut w = PhysicsWorld::new();
    let base = w.bodies.insert(RigidBodyBuilder::fixed());
    let bob = w
        .bodies
        .insert(
            RigidBodyBuilder::dynamic().additional_mass_properties(MassProperties::new(
                Vector::new(0.0, -1.0, 0.0),
                2.0,
                Vector::splat(0.1),
            )),
        );
    w.multibody_joints
        .insert(base, bob, RevoluteJointBuilder::new(Vector::Z), true)
        .unwrap();
    (w, bob)
}

#[test]
fn rapier_damps_every_angular_dof_by_0_1_unless_told_otherwise() {
    let (w, bob) = raw_pendulum();
    let link = w.multibody_joints.rigid_body_link(bob).unwrap();
    // Before the first kinematics pass the fixed root still counts as a free joint
    // (6 dofs, angular ones damped too); the pendulum's own dof is the last.
    let damping = w.multibody_joints[link.multibody].damping();
    assert_eq!(damping[damping.len() - 1], 0.1);

    // Ours: the scene's damping, 0 where it has none.
    let spec = thesis_pendulum(2, 0.5);
    let spec = ArticulationSpec {
        links: vec![spec.links[0].clone().damping(0.25), spec.links[1].clone()],
    };
    let (w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    assert_eq!(w.multibody(id).damping().as_slice(), &[0.25, 0.0]);
}

#[test]
fn rapier_damping_is_implicit_so_its_qdd_is_scaled_by_m_over_m_plus_h_c() {
    // Expected difference: rapier solves (M + h·c) q̈ = f − c·q̇, plume's explicit
    // damping gives M q̈ = f − c·q̇. For one dof, q̈_rapier = q̈_plume · M / (M + h·c).
    let c = 0.4;
    let spec = ArticulationSpec::new().link(
        LinkSpec::new("bob", cube(), Joint::revolute(DVec3::Z))
            .q(0.6)
            .qd(1.5)
            .damping(c),
    );
    let mut pw = World::new(G);
    let pid = pw.add_articulation(&spec).unwrap();
    pw.forward().unwrap();
    let m = reference::crba(&pw.model(pid), &pw.q(pid))[0][0];
    let (mut w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    w.step();
    let want = pw.qdd(pid)[0] * m / (m + DT * c);
    // Round-off of one step (|q̈| ≈ 8).
    assert!(
        (w.qdd(id)[0] - want).abs() < 1e-13,
        "{} vs {want}",
        w.qdd(id)[0]
    );
    // And forward() (a vanishing step) gives plume's explicit q̈.
    let (mut w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    w.forward();
    assert!((w.qdd(id)[0] - pw.qdd(pid)[0]).abs() < 1e-11);
}

#[test]
fn rapier_splits_a_step_into_four_substeps_unless_told_otherwise() {
    assert_eq!(IntegrationParameters::default().num_solver_iterations, 4);
    let spec = thesis_pendulum(2, DEG45);
    let (w, _) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    assert_eq!(w.substeps(), 1);

    // With n substeps, a step of h is n integration steps of h/n: the same trajectory
    // as n steps of h/n with one substep each, to round-off.
    let (mut four, a) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    four.set_substeps(4);
    let (mut quarter, b) = RapierWorld::from_spec(&spec, G, DT / 4.0).unwrap();
    for _ in 0..60 {
        four.step();
        for _ in 0..4 {
            quarter.step();
        }
    }
    let d = max_abs_diff(&four.q(a), &quarter.q(b));
    // 240 integration steps of round-off on a regular orbit.
    assert!(d < 1e-12, "max |Δq| = {d:e}");
    // And it is a different map from one substep of h (first order: Δq ~ h·|q̇|·t).
    let (mut one, c) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    for _ in 0..60 {
        one.step();
    }
    assert!(max_abs_diff(&four.q(a), &one.q(c)) > 1e-3);
}

/// plume's reference link velocities at (q, q̇), in the world frame: ω and the
/// centre-of-mass velocity.
fn reference_velocities(spec: &ArticulationSpec, q: &[f64], qd: &[f64]) -> Vec<(DVec3, DVec3)> {
    let mut pw = World::new(G);
    let id = pw.add_articulation(spec).unwrap();
    let model = pw.model(id);
    let poses = reference::forward_kinematics(&model, q);
    reference::link_velocities(&model, q, qd)
        .iter()
        .zip(&poses)
        .zip(&model.links)
        .map(|((v, pose), l)| {
            let w = DVec3::new(v[0], v[1], v[2]);
            let v_o = DVec3::new(v[3], v[4], v[5]);
            (
                pose.rotation * w,
                pose.rotation * (v_o + w.cross(l.body.com)),
            )
        })
        .collect()
}

#[test]
fn body_velocities_lag_one_substep_jacobian_velocities_do_not() {
    let spec = thesis_pendulum(2, DEG45);
    let spec = ArticulationSpec {
        links: spec.links.into_iter().map(|l| l.qd(1.0)).collect(),
    };
    let (mut w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    let (q0, qd0) = (w.q(id), w.qd(id));
    w.step();
    let before = reference_velocities(&spec, &q0, &qd0);
    let after = reference_velocities(&spec, &w.q(id), &w.qd(id));
    for ((mine, h), (b, a)) in w
        .link_velocities(id)
        .iter()
        .zip(w.link_bodies(id))
        .zip(before.iter().zip(&after))
    {
        // Jacobian × q̇ is the end-of-step velocity (round-off of two formulas).
        assert!((mine.angular - a.0).length() < 1e-12);
        assert!((mine.linear_com - a.1).length() < 1e-12);
        // The body's own velocities are the start-of-substep ones…
        let rb = &w.physics().bodies[h];
        let (angvel, linvel) = (rb.angvel(), rb.linvel());
        let angvel = DVec3::new(angvel.x, angvel.y, angvel.z);
        let linvel = DVec3::new(linvel.x, linvel.y, linvel.z);
        assert!((angvel - b.0).length() < 1e-12);
        assert!((linvel - b.1).length() < 1e-12);
        // …which differ from the end-of-step ones by about h·|q̈| ≈ 0.1.
        assert!((linvel - a.1).length() > 1e-2);
    }
}

#[test]
fn rapier_mass_properties_read_zero_until_the_first_step_unless_recomputed() {
    let (mut w, bob) = raw_pendulum();
    assert_eq!(w.bodies[bob].mass(), 0.0);
    w.step();
    assert_eq!(w.bodies[bob].mass(), 2.0);

    // Ours are there from the start, on every fixture body (all kinds of inertia).
    for (name, fx) in aba_fixtures() {
        let spec = fx.scene.spec();
        let (w, id) = RapierWorld::from_spec(&spec, fx.scene.gravity.into(), DT).unwrap();
        for (h, l) in w.link_bodies(id).iter().zip(&spec.links) {
            let mp = &w.physics().bodies[*h].mass_properties().local_mprops;
            // rapier stores 1/m: the round trip costs an ulp.
            assert!(
                (mp.mass() - l.body.mass).abs() <= 1e-15 * l.body.mass,
                "{name}"
            );
            let com = DVec3::new(mp.local_com.x, mp.local_com.y, mp.local_com.z);
            assert!(
                (com - l.body.com).length() <= 1e-15 * l.body.com.length(),
                "{name}"
            );
            let got = DMat3::from_cols_array(&mp.reconstruct_inertia_matrix().to_cols_array());
            let err = max_entry(got - l.body.inertia) / max_entry(l.body.inertia);
            // Round-off of a Jacobi diagonalisation and a quaternion round trip.
            assert!(err <= 1e-13, "{name}: inertia off by {err:e} relative");
        }
    }
}

fn max_entry(m: DMat3) -> f64 {
    m.to_cols_array().iter().fold(0.0f64, |e, x| e.max(x.abs()))
}

#[test]
fn rapier_with_inertia_matrix_mis_diagonalises_small_inertias() {
    // Why `RapierWorld` diagonalises inertias itself: parry's eigensolver uses an
    // absolute 1e-20 threshold on squared cross products, so a body with entries of
    // ~1e-6 kg·m² gets an arbitrary principal axis and a wrong inertia. This pins the
    // upstream behaviour of rapier 0.36 / parry 0.31; if it starts failing, parry has
    // fixed it (and the workaround could go).
    let r = DMat3::from_rotation_z(0.3) * DMat3::from_rotation_x(1.1);
    let inertia = r * DMat3::from_diagonal(DVec3::new(3.0, 1.0, 2.5) * 1e-6) * r.transpose();
    let m = Matrix::from_cols_array(&inertia.to_cols_array());
    let mp = MassProperties::with_inertia_matrix(Vector::ZERO, 0.01, m);
    let got = DMat3::from_cols_array(&mp.reconstruct_inertia_matrix().to_cols_array());
    let err = max_entry(got - inertia) / max_entry(inertia);
    assert!(
        err > 1e-3,
        "parry now diagonalises small inertias correctly ({err:e})"
    );

    // Ours, through a whole build:
    let body = Body::new(0.01, DVec3::new(0.0, -0.1, 0.0), inertia);
    let spec = ArticulationSpec::new()
        .link(LinkSpec::new("small", body, Joint::revolute(DVec3::X)).q(0.3));
    let (w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    let h = w.link_bodies(id)[0];
    let mp = &w.physics().bodies[h].mass_properties().local_mprops;
    let got = DMat3::from_cols_array(&mp.reconstruct_inertia_matrix().to_cols_array());
    assert!(max_entry(got - inertia) / max_entry(inertia) < 1e-13);
}

#[test]
fn rapier_own_floating_root_moves_its_origin_with_its_centre_of_mass_velocity() {
    // rapier floats a multibody by making its root body dynamic: the root link gets a
    // 6-dof joint whose linear dofs rapier's Jacobian reads as the root's centre-of-mass
    // velocity (the root has no `shift23`), while the joint adds them to the body
    // origin's position. With the centre of mass off the origin the two disagree as
    // soon as the root turns. (A one-link multibody cannot be made that way at all.)
    let c = Vector::new(0.5, 0.0, 0.0);
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::ZERO;
    w.integration_parameters = IntegrationParameters {
        dt: 1e-3,
        num_solver_iterations: 1,
        ..IntegrationParameters::default()
    };
    let body = |m: f64, com: Vector| {
        RigidBodyBuilder::dynamic()
            .additional_mass_properties(MassProperties::new(com, m, Vector::splat(0.1 * m)))
            .can_sleep(false)
    };
    let root = w.bodies.insert(body(1.0, c));
    let tip = w.bodies.insert(body(1e-6, Vector::new(0.0, -0.1, 0.0)));
    w.multibody_joints
        .insert(root, tip, RevoluteJointBuilder::new(Vector::Z), true)
        .unwrap();
    for h in [root, tip] {
        w.bodies[h].recompute_mass_properties_from_colliders(&w.colliders);
    }
    let link = w.multibody_joints.rigid_body_link(root).unwrap().multibody;
    let mb = w.multibody_joints.get_multibody_mut(link).unwrap();
    mb.forward_kinematics(&w.bodies, true);
    assert_eq!(mb.ndofs(), 7, "a free root and the hinge");
    // Spin about z, linear dofs 0: "the centre of mass at rest".
    mb.generalized_velocity_mut()[5] = 2.0;
    mb.forward_kinematics(&w.bodies, true);
    mb.update_rigid_bodies(&mut w.bodies, true);
    let com = |w: &PhysicsWorld| {
        let p = w.bodies[root].position();
        let x = *p * c;
        DVec3::new(x.x, x.y, x.z)
    };
    let before = com(&w);
    w.step();
    // The body turned about its origin, so its centre of mass moved by h·|ω|·|c| =
    // 1e-3 m in a step during which rapier held its velocity at 0.
    let moved = (com(&w) - before).length();
    assert!((moved - 1e-3).abs() < 1e-6, "{moved:e}");
    let v = w.multibody_joints[link].generalized_velocity();
    // (The 1e-6 kg tip's coupling is all that changes it, far below moved/h = 1 m/s.)
    assert!(v.rows(0, 3).amax() < 1e-6, "{v:?}");

    // Ours: a free joint from a fixed base, whose Jacobian takes the shift from the
    // joint to the centre of mass into account. Spinning the same way with the centre
    // of mass at rest (origin velocity −ω × c in the body frame), the centre of mass
    // stays put to O(h²·|ω|²·|c|) = 2e-6 m.
    let spec = ArticulationSpec::new().link(
        LinkSpec::new(
            "root",
            Body::new(
                1.0,
                DVec3::new(0.5, 0.0, 0.0),
                DMat3::from_diagonal(DVec3::splat(0.1)),
            ),
            Joint::free(),
        )
        .qd([0.0, -1.0, 0.0, 0.0, 0.0, 2.0]),
    );
    let (mut ours, id) = RapierWorld::from_spec(&spec, DVec3::ZERO, 1e-3).unwrap();
    let com = |w: &RapierWorld| {
        let p = w.link_poses(id)[0];
        p.translation + p.rotation * DVec3::new(0.5, 0.0, 0.0)
    };
    assert!(ours.link_velocities(id)[0].linear_com.length() < 1e-15);
    let before = com(&ours);
    ours.step();
    let moved = (com(&ours) - before).length();
    assert!(moved < 2.1e-6, "{moved:e}");
}
