//! A scene pays only for the components it uses: no column, no code.

use glam::{DMat3, DVec3};
use plume::components::{
    ExternalForce, JointArmature, JointDamping, JointForce, JointSpring, MultiJointDamping,
    MultiJointForce, MultiJointState,
};
use plume::{ArticulationSpec, Body, Joint, LinkSpec, World};

fn pendulum(damped: bool) -> (World, plume::ArticulationId) {
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let body = Body::new(
        1.0,
        DVec3::new(0.0, -1.0, 0.0),
        DMat3::from_diagonal(DVec3::splat(0.1)),
    );
    let mut link = LinkSpec::new("bob", body, Joint::revolute(DVec3::Z)).q(0.5);
    if damped {
        link = link.damping(0.3);
    }
    let id = world
        .add_articulation(&ArticulationSpec::new().link(link))
        .unwrap();
    (world, id)
}

#[test]
fn a_plain_pendulum_world_stores_no_optional_columns() {
    let (mut world, _) = pendulum(false);
    world.step(0.01).unwrap();
    let reg = world.registry();
    assert!(!reg.has_column::<JointDamping>());
    assert!(!reg.has_column::<JointSpring>());
    assert!(!reg.has_column::<JointArmature>());
    assert!(!reg.has_column::<JointForce>());
    // Nor the multi-dof joints' state and inputs, nor external forces.
    assert!(!reg.has_column::<MultiJointState>());
    assert!(!reg.has_column::<MultiJointForce>());
    assert!(!reg.has_column::<MultiJointDamping>());
    assert!(!reg.has_column::<ExternalForce>());
}

/// A free body under gravity, started tumbling.
fn free_body() -> (World, plume::ArticulationId) {
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let body = Body::new(
        2.0,
        DVec3::new(0.1, 0.0, 0.0),
        DMat3::from_diagonal(DVec3::new(0.1, 0.2, 0.3)),
    );
    let link = LinkSpec::new("box", body, Joint::free()).qd([0.0, 0.0, 0.0, 1.0, 2.0, 0.5]);
    let id = world
        .add_articulation(&ArticulationSpec::new().link(link))
        .unwrap();
    (world, id)
}

#[test]
fn a_free_body_stores_its_state_and_no_optional_inputs() {
    let (mut world, _) = free_body();
    world.step(0.01).unwrap();
    let reg = world.registry();
    assert_eq!(reg.count_with::<MultiJointState>(), 1);
    assert!(!reg.has_column::<MultiJointForce>());
    assert!(!reg.has_column::<MultiJointDamping>());
    assert!(!reg.has_column::<ExternalForce>());
}

#[test]
fn an_external_force_is_a_column_while_it_is_set() {
    let (mut plain, id) = free_body();
    let (mut pushed, jd) = free_body();
    let link = pushed.links(jd)[0];
    pushed
        .set_external_force(link, DVec3::new(0.0, 30.0, 0.0), DVec3::ZERO, None)
        .unwrap();
    assert_eq!(pushed.registry().count_with::<ExternalForce>(), 1);
    for _ in 0..10 {
        plain.step(0.01).unwrap();
        pushed.step(0.01).unwrap();
    }
    assert_ne!(plain.q(id), pushed.q(jd));
    // Cleared: the component goes, the chain is rebuilt without the external-force
    // loop, and the motion is the plain one to the bit.
    let builds = pushed.chain_builds();
    pushed.clear_external_forces();
    assert_eq!(pushed.registry().count_with::<ExternalForce>(), 0);
    pushed.set_q(jd, &plain.q(id)).unwrap();
    pushed.set_qd(jd, &plain.qd(id)).unwrap();
    plain.step(0.01).unwrap();
    pushed.step(0.01).unwrap();
    assert_eq!(pushed.chain_builds(), builds + 1);
    assert_eq!(plain.q(id), pushed.q(jd));
    assert_eq!(plain.qd(id), pushed.qd(jd));
}

#[test]
fn adding_damping_adds_a_column_and_changes_the_motion() {
    let (mut plain, id) = pendulum(false);
    let (mut damped, jd) = pendulum(true);
    assert!(damped.registry().has_column::<JointDamping>());
    assert_eq!(damped.registry().count_with::<JointDamping>(), 1);
    for _ in 0..100 {
        plain.step(0.01).unwrap();
        damped.step(0.01).unwrap();
    }
    assert_ne!(plain.q(id), damped.q(jd));
    // Removing it again at run time: the chain is rebuilt and the motion is plain again.
    let link = damped.links(jd)[0];
    damped.set_damping(link, None).unwrap();
    damped.set_q(jd, &plain.q(id)).unwrap();
    damped.set_qd(jd, &plain.qd(id)).unwrap();
    plain.step(0.01).unwrap();
    damped.step(0.01).unwrap();
    assert_eq!(plain.q(id), damped.q(jd));
    assert_eq!(damped.registry().count_with::<JointDamping>(), 0);
}

#[test]
fn chains_are_rebuilt_only_on_structural_change() {
    let (mut world, id) = pendulum(false);
    assert_eq!(world.chain_builds(), 0);
    for _ in 0..100 {
        world.step(0.01).unwrap();
    }
    assert_eq!(world.chain_builds(), 1);
    // Writing state is not structural.
    world.set_q(id, &[0.2]).unwrap();
    world.set_qd(id, &[0.1]).unwrap();
    world.step(0.01).unwrap();
    assert_eq!(world.chain_builds(), 1);
    // Adding a force component is; changing its value afterwards is not.
    world.set_tau(id, &[0.5]).unwrap();
    world.step(0.01).unwrap();
    world.set_tau(id, &[0.7]).unwrap();
    world.step(0.01).unwrap();
    assert_eq!(world.chain_builds(), 2);
    assert_eq!(world.tau(id), vec![0.7]);
}
