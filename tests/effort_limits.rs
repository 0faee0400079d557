//! Effort limits: the applied τ of a joint is clamped to ±effort before the passes read
//! it, so a joint commanded beyond its limit moves exactly as one commanded at the limit,
//! a joint commanded inside it moves exactly as without a limit, and the world counts
//! the clamps so that a run can say it clamped.

use glam::{DMat3, DVec3};
use plume::{ArticulationId, ArticulationSpec, Body, Joint, LinkSpec, StateError, World};

const DT: f64 = 1.0 / 240.0;
const STEPS: usize = 480;

/// A double pendulum about z under gravity along −y, with `tau` on its joints and an
/// effort limit on the first where `effort` is given.
fn double(tau: [f64; 2], effort: Option<f64>) -> (World, ArticulationId) {
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let body = Body::new(
        1.0,
        DVec3::new(0.0, -0.5, 0.0),
        DMat3::from_diagonal(DVec3::splat(0.02)),
    );
    let mut upper = LinkSpec::new("upper", body, Joint::revolute(DVec3::Z))
        .q(0.3)
        .tau(tau[0]);
    if let Some(e) = effort {
        upper = upper.effort(e);
    }
    let lower = LinkSpec::new(
        "lower",
        body,
        Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -1.0, 0.0), DVec3::ZERO),
    )
    .parent("upper")
    .q(-0.2)
    .tau(tau[1]);
    let id = world
        .add_articulation(&ArticulationSpec::new().link(upper).link(lower))
        .unwrap();
    (world, id)
}

fn trajectory(world: &mut World, id: ArticulationId) -> Vec<f64> {
    let mut out = Vec::new();
    for _ in 0..STEPS {
        world.step(DT).unwrap();
        out.extend(world.q(id));
        out.extend(world.qd(id));
    }
    out
}

#[test]
fn a_tau_beyond_the_limit_moves_the_joint_exactly_as_the_limit_does() {
    for (commanded, limit) in [(10.0, 2.0), (-10.0, -2.0)] {
        let (mut clamped, id) = double([commanded, -0.3], Some(2.0));
        let (mut at_limit, id_at) = double([limit, -0.3], None);
        // The same passes on the same inputs: equal bit for bit, not just close.
        assert_eq!(
            trajectory(&mut clamped, id),
            trajectory(&mut at_limit, id_at),
            "τ = {commanded}"
        );
        // Said once: the τ was set once and held.
        assert_eq!(clamped.effort_clamps(), 1);
        let first = clamped.first_effort_clamp().expect("a clamp");
        assert_eq!(first.link, clamped.link_by_name(id, "upper").unwrap());
        assert_eq!((first.tau, first.effort, first.time), (commanded, 2.0, 0.0));
        // The commanded τ is what the world reports; the applied one is clamped.
        assert_eq!(clamped.tau(id), [commanded, -0.3]);
        assert_eq!(at_limit.effort_clamps(), 0);
    }
}

#[test]
fn a_tau_inside_the_limit_is_applied_unchanged() {
    let (mut limited, id) = double([1.5, -0.3], Some(2.0));
    let (mut free, id_free) = double([1.5, -0.3], None);
    assert_eq!(trajectory(&mut limited, id), trajectory(&mut free, id_free));
    assert_eq!(limited.effort_clamps(), 0);
    assert_eq!(limited.first_effort_clamp(), None);
    // An infinite limit is no limit.
    let (mut unbounded, id_inf) = double([30.0, -0.3], Some(f64::INFINITY));
    let (mut free, id_free) = double([30.0, -0.3], None);
    assert_eq!(
        trajectory(&mut unbounded, id_inf),
        trajectory(&mut free, id_free)
    );
    assert_eq!(unbounded.effort_clamps(), 0);
}

#[test]
fn a_tau_set_every_step_is_clamped_and_counted_every_step_until_the_limit_goes() {
    let (mut world, id) = double([0.0, 0.0], Some(2.0));
    let (mut reference, id_ref) = double([0.0, 0.0], None);
    let upper = world.link_by_name(id, "upper").unwrap();
    for step in 0..10 {
        // A controller asking for more than the actuator gives on every other step.
        let tau = if step % 2 == 0 { 5.0 } else { 1.0 };
        world.set_tau(id, &[tau, 0.1]).unwrap();
        reference.set_tau(id_ref, &[tau.min(2.0), 0.1]).unwrap();
        world.step(DT).unwrap();
        reference.step(DT).unwrap();
        assert_eq!(world.q(id), reference.q(id_ref), "step {step}");
    }
    assert_eq!(world.first_effort_clamp().unwrap().time, 0.0, "step 0's");
    assert_eq!(world.effort_clamps(), 5);
    // Raised in place, then removed: the next step applies the new limit, then none.
    world.set_effort_limit(upper, Some(4.0)).unwrap();
    world.set_tau(id, &[5.0, 0.1]).unwrap();
    reference.set_tau(id_ref, &[4.0, 0.1]).unwrap();
    world.step(DT).unwrap();
    reference.step(DT).unwrap();
    assert_eq!(world.q(id), reference.q(id_ref));
    assert_eq!(world.effort_clamps(), 6);
    world.set_effort_limit(upper, None).unwrap();
    reference.set_tau(id_ref, &[5.0, 0.1]).unwrap();
    world.step(DT).unwrap();
    reference.step(DT).unwrap();
    assert_eq!(world.q(id), reference.q(id_ref));
    assert_eq!(world.effort_clamps(), 6);
}

#[test]
fn a_bad_effort_limit_is_refused_naming_the_field() {
    let body = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), DMat3::IDENTITY);
    let refuse = |link: LinkSpec| {
        let e = ArticulationSpec::new().link(link).validate().unwrap_err();
        e.to_string()
    };
    let hinge = || LinkSpec::new("bob", body, Joint::revolute(DVec3::Z));
    for bad in [0.0, -1.0, f64::NAN, f64::NEG_INFINITY] {
        let e = refuse(hinge().effort(bad));
        assert!(
            e.contains("effort") && e.contains("must be > 0"),
            "{bad}: {e}"
        );
    }
    let e = refuse(LinkSpec::new("bob", body, Joint::spherical()).effort(1.0));
    assert!(e.contains("effort"), "{e}");
    let e = refuse(LinkSpec::new("bob", body, Joint::fixed()).effort(1.0));
    assert!(e.contains("effort"), "{e}");
    let mut world = World::new(DVec3::ZERO);
    let id = world
        .add_articulation(&ArticulationSpec::new().link(hinge()))
        .unwrap();
    let bob = world.link_by_name(id, "bob").unwrap();
    match world.set_effort_limit(bob, Some(-3.0)) {
        Err(StateError::Invalid { quantity, .. }) => assert_eq!(quantity, "effort"),
        other => panic!("expected an invalid effort, got {other:?}"),
    }
}
