//! A scene pays only for the components it uses: no column, no code.

use glam::{DMat3, DVec3};
use plume::components::{JointArmature, JointDamping, JointForce, JointSpring};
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
