//! Bad input gives a typed error naming the link and field; never a panic. A failed
//! step leaves the state intact.

use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, BuildError, Joint, LinkSpec, StepError, World};

fn body() -> Body {
    Body::new(
        1.0,
        DVec3::new(0.0, -0.5, 0.0),
        DMat3::from_diagonal(DVec3::splat(0.1)),
    )
}

fn build(link: LinkSpec) -> Result<plume::ArticulationId, BuildError> {
    let spec = ArticulationSpec::new()
        .link(LinkSpec::new("base", body(), Joint::revolute(DVec3::Z)))
        .link(link);
    World::new(DVec3::ZERO).add_articulation(&spec)
}

fn field_of(r: Result<plume::ArticulationId, BuildError>) -> (String, &'static str) {
    match r {
        Err(BuildError::Field { link, field, .. }) => (link, field),
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn each_bad_field_is_named() {
    let ok = || LinkSpec::new("arm", body(), Joint::revolute(DVec3::Z)).parent("base");
    let cases: Vec<(LinkSpec, &str)> = vec![
        (
            LinkSpec {
                body: Body {
                    mass: 0.0,
                    ..body()
                },
                ..ok()
            },
            "mass",
        ),
        (
            LinkSpec {
                body: Body {
                    mass: f64::NAN,
                    ..body()
                },
                ..ok()
            },
            "mass",
        ),
        (
            LinkSpec {
                body: Body {
                    com: DVec3::new(0.0, f64::INFINITY, 0.0),
                    ..body()
                },
                ..ok()
            },
            "com",
        ),
        (
            LinkSpec {
                body: Body::from_entries(1.0, DVec3::ZERO, [1.0, 1.0, -1.0, 0.0, 0.0, 0.0]),
                ..ok()
            },
            "inertia",
        ),
        (
            // A point mass on its own revolute axis, with nothing below it: the joint
            // sees no inertia. (Moments that break the triangle inequality, [1, 1, 5],
            // are accepted: the scene notes them.)
            LinkSpec {
                body: Body::new(1.0, DVec3::ZERO, DMat3::ZERO),
                ..ok()
            },
            "inertia",
        ),
        (
            LinkSpec {
                joint: Joint::revolute(DVec3::ZERO),
                ..ok()
            },
            "joint.axis",
        ),
        (
            LinkSpec {
                joint: Joint::prismatic(DVec3::new(f64::NAN, 0.0, 1.0)),
                ..ok()
            },
            "joint.axis",
        ),
        (
            LinkSpec {
                joint: Joint::revolute(DVec3::Z).at(DVec3::new(f64::NAN, 0.0, 0.0), DVec3::ZERO),
                ..ok()
            },
            "joint.origin",
        ),
        (ok().parent("nowhere"), "parent"),
        (
            LinkSpec {
                name: "base".into(),
                ..ok()
            },
            "name",
        ),
        (ok().q(f64::NAN), "q"),
        (ok().qd(f64::INFINITY), "qd"),
        (ok().tau(f64::NAN), "tau"),
        (ok().damping(-1.0), "damping"),
        (ok().spring(-1.0, 0.0), "stiffness"),
        (ok().armature(f64::NAN), "armature"),
        (
            LinkSpec::new("arm", body(), Joint::fixed())
                .parent("base")
                .q(1.0),
            "joint.type",
        ),
    ];
    for (link, want) in cases {
        let name = link.name.clone();
        let (got_link, got_field) = field_of(build(link));
        assert_eq!((got_link.as_str(), got_field), (name.as_str(), want));
    }
}

#[test]
fn messages_read_link_dot_field() {
    let err = build(LinkSpec {
        body: Body::from_entries(1.0, DVec3::ZERO, [1.0, 1.0, -1.0, 0.0, 0.0, 0.0]),
        ..LinkSpec::new("upper", body(), Joint::revolute(DVec3::Z))
    })
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.starts_with("link \"upper\".inertia: not positive semi-definite (eigenvalue -1"),
        "{msg}"
    );
    assert_eq!(
        World::new(DVec3::ZERO).add_articulation(&ArticulationSpec::new()),
        Err(BuildError::Empty)
    );
}

#[test]
fn a_rejected_spec_leaves_the_world_unchanged() {
    let mut world = World::new(DVec3::ZERO);
    let bad = ArticulationSpec::new()
        .link(LinkSpec::new("a", body(), Joint::revolute(DVec3::Z)))
        .link(
            LinkSpec::new(
                "b",
                Body {
                    mass: -1.0,
                    ..body()
                },
                Joint::revolute(DVec3::Z),
            )
            .parent("a"),
        );
    assert!(world.add_articulation(&bad).is_err());
    assert_eq!(world.articulation_count(), 0);
    assert!(world.registry().is_empty());
}

/// Two links, the first about z at 0.3 rad, the second about x one metre below it.
fn two_link_arm(lower_q: f64) -> ArticulationSpec {
    ArticulationSpec::new()
        .link(LinkSpec::new("upper", body(), Joint::revolute(DVec3::Z)).q(0.3))
        .link(
            LinkSpec::new(
                "lower",
                body(),
                Joint::revolute(DVec3::X).at(DVec3::new(0.0, -1.0, 0.0), DVec3::ZERO),
            )
            .parent("upper")
            .q(lower_q),
        )
}

#[test]
fn non_finite_step_names_link_and_step_and_keeps_state() {
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let id = world.add_articulation(&two_link_arm(0.0)).unwrap();
    world.step(0.01).unwrap();
    // |q̇| = 1e300: the bias force v ×* I v overflows to ∞ and q̈ becomes NaN.
    world.set_qd(id, &[0.0, 1e300]).unwrap();
    let (q, qd) = (world.q(id), world.qd(id));
    let err = world.step(0.01).unwrap_err();
    match &err {
        StepError::NonFinite {
            at, link, quantity, ..
        } => {
            assert_eq!((at.step, quantity.to_string()), (1, "qdd".to_string()));
            assert!(link == "upper" || link == "lower", "{link}");
        }
        other => panic!("{other:?}"),
    }
    assert!(
        err.to_string().starts_with("step 1 (t = 0.01 s): link"),
        "{err}"
    );
    assert_eq!((world.q(id), world.qd(id), world.steps()), (q, qd, 1));
}

#[test]
fn bad_dt_and_bad_state_are_errors() {
    let mut world = World::new(DVec3::ZERO);
    let id = world
        .add_articulation(&ArticulationSpec::new().link(LinkSpec::new(
            "a",
            body(),
            Joint::revolute(DVec3::Z),
        )))
        .unwrap();
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(world.step(dt), Err(StepError::InvalidDt(_))));
    }
    assert!(matches!(
        world.set_q(id, &[1.0, 2.0]),
        Err(plume::StateError::Length {
            expected: 1,
            got: 2,
            ..
        })
    ));
    assert!(matches!(
        world.set_qd(id, &[f64::NAN]),
        Err(plume::StateError::NonFinite { index: 0, .. })
    ));
    let link = world.links(id)[0];
    assert!(matches!(
        world.set_damping(link, Some(-2.0)),
        Err(plume::StateError::Negative { .. })
    ));
}

/// The write-back of q, q̇, q̈ into the ECS waits until something looks (see
/// `World::sync`): a failure after a run of unsynced steps must still leave the state
/// of the last good step, both through `World` and in the components, and what an
/// integrator carries between steps (dopri5's step size) must be put back too.
#[test]
fn a_failed_step_after_unsynced_steps_keeps_the_last_good_state() {
    use plume::components::{JointAcceleration, JointPosition, JointVelocity};
    use plume::{Integrator, Limits};
    let spec = two_link_arm(0.2);
    // Long enough that dopri5 takes several substeps and adapts its step size.
    const DT: f64 = 0.05;
    for integrator in Integrator::ALL {
        let new_world = || {
            let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
            world.set_integrator(integrator);
            let id = world.add_articulation(&spec).unwrap();
            (world, id)
        };
        let (mut world, id) = new_world();
        for _ in 0..20 {
            world.step(DT).unwrap();
        }
        let (q, qd, qdd) = (world.q(id), world.qd(id), world.qdd(id));
        assert!(
            qd.iter().all(|v| v.abs() > 1e-3),
            "{integrator:?} moving: {qd:?}"
        );
        // The pendulum swings faster than this within a step: the next step must fail.
        world.set_limits(Limits {
            max_qd: qd.iter().fold(0.0, |m: f64, v| m.max(v.abs())) * 0.5,
            ..Limits::default()
        });
        let err = world.step(DT).unwrap_err();
        assert!(matches!(err, StepError::LimitExceeded { .. }), "{err}");
        assert_eq!(
            (world.q(id), world.qd(id), world.qdd(id)),
            (q.clone(), qd.clone(), qdd.clone()),
            "{integrator:?}"
        );
        let links = world.links(id).to_vec();
        let reg = world.registry();
        let from_ecs =
            |f: &dyn Fn(plume::ecs::Entity) -> f64| links.iter().map(|&e| f(e)).collect();
        let ecs_q: Vec<f64> = from_ecs(&|e| reg.get::<JointPosition>(e).unwrap().0);
        let ecs_qd: Vec<f64> = from_ecs(&|e| reg.get::<JointVelocity>(e).unwrap().0);
        let ecs_qdd: Vec<f64> = from_ecs(&|e| reg.get::<JointAcceleration>(e).unwrap().0);
        assert_eq!((ecs_q, ecs_qd, ecs_qdd), (q, qd, qdd), "{integrator:?}");
        // Lifting the limit, the world goes on exactly as a twin that never failed.
        world.set_limits(Limits::default());
        let (mut twin, tid) = new_world();
        for _ in 0..21 {
            twin.step(DT).unwrap();
        }
        world.step(DT).unwrap();
        assert_eq!(world.q(id), twin.q(tid), "{integrator:?}");
        assert_eq!(world.qd(id), twin.qd(tid), "{integrator:?}");
    }
}

/// A batch too large for memory is an error before anything is built, not an abort
/// partway: 2⁴⁰ copies need 2⁵¹ bytes (more than any address space here), and a count
/// whose byte estimate overflows is refused the same way. A batch that fits builds.
#[test]
fn a_batch_too_large_for_memory_is_refused_with_the_world_unchanged() {
    let spec = plume::ArticulationSpec::new().link(plume::LinkSpec::new(
        "bob",
        plume::Body::new(1.0, glam::DVec3::new(0.0, -1.0, 0.0), glam::DMat3::IDENTITY),
        plume::Joint::revolute(glam::DVec3::Z),
    ));
    let mut world = plume::World::new(glam::DVec3::ZERO);
    for count in [1usize << 40, usize::MAX / 2] {
        match world.add_articulations(&spec, count) {
            Err(plume::BuildError::TooLarge {
                count: c, links: 1, ..
            }) => assert_eq!(c, count),
            other => panic!("{count}: {other:?}"),
        }
        assert_eq!(world.articulation_count(), 0);
    }
    let ids = world.add_articulations(&spec, 3).unwrap();
    assert_eq!((ids.len(), world.articulation_count()), (3, 3));
}
