//! Implicit joint springs and dampers under semi-implicit Euler: stable for any
//! stiffness and damping at any step, and the explicit map in the limit dt → 0.
//! Plus the configurable divergence bounds.

use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Joint, Limits, LinkSpec, StepError, World};

fn rotor(k: f64, c: f64, implicit: bool) -> (World, plume::ArticulationId) {
    let mut world = World::new(DVec3::ZERO);
    world.set_implicit_joints(implicit);
    let body = Body::new(
        1.0,
        DVec3::ZERO,
        DMat3::from_diagonal(DVec3::new(0.02, 0.02, 0.03)),
    );
    let mut link = LinkSpec::new("rotor", body, Joint::revolute(DVec3::Z))
        .q(0.5)
        .qd(-1.0);
    if k > 0.0 {
        link = link.spring(k, 0.0);
    }
    if c > 0.0 {
        link = link.damping(c);
    }
    let id = world
        .add_articulation(&ArticulationSpec::new().link(link))
        .unwrap();
    (world, id)
}

#[test]
fn implicit_spring_damper_never_gains_energy_for_any_k_c_dt() {
    let izz = 0.03;
    for k in [0.0, 1.0, 1e3, 1e6, 1e9] {
        for c in [0.0, 1e-2, 1.0, 1e3, 1e6] {
            for dt in [1.0 / 15.0, 1.0 / 60.0, 1.0 / 240.0] {
                let (mut world, id) = rotor(k, c, true);
                let energy = |w: &World| {
                    let (q, qd) = (w.q(id)[0], w.qd(id)[0]);
                    0.5 * izz * qd * qd + 0.5 * k * q * q
                };
                let mut e_prev = energy(&world);
                for step in 0..2000 {
                    world.step(dt).unwrap();
                    let e = energy(&world);
                    // Backward Euler on a linear oscillator contracts its energy norm
                    // every step; allow round-off of the stored energy only.
                    assert!(
                        e <= e_prev * (1.0 + 1e-12) + 1e-300,
                        "k {k:e}, c {c:e}, dt {dt}: step {step} energy {e_prev} -> {e}"
                    );
                    e_prev = e;
                }
            }
        }
    }
}

#[test]
fn explicit_stiff_spring_is_unstable_where_implicit_is_not() {
    // ω·dt = √(k/I)·dt ≈ 40 at dt = 1/60: the explicit map blows up, the implicit one
    // decays (the regression this option exists for).
    let k = 0.03 * (40.0f64 * 60.0).powi(2);
    let (mut explicit, eid) = rotor(k, 0.0, false);
    let (mut implicit, iid) = rotor(k, 0.0, true);
    let mut blew_up = false;
    for _ in 0..200 {
        if explicit.step(1.0 / 60.0).is_err() || explicit.q(eid)[0].abs() > 1e6 {
            blew_up = true;
            break;
        }
    }
    for _ in 0..200 {
        implicit.step(1.0 / 60.0).unwrap();
    }
    assert!(blew_up, "explicit map stayed bounded at ω·dt = 40");
    assert!(implicit.q(iid)[0].abs() <= 0.5 + 1e-12);
}

#[test]
fn implicit_and_explicit_maps_agree_as_dt_goes_to_zero() {
    // The two maps differ by O(dt) per unit time: halving dt halves the gap.
    let gap = |dt: f64| {
        let (mut a, ia) = rotor(40.0, 0.3, true);
        let (mut b, ib) = rotor(40.0, 0.3, false);
        for _ in 0..(0.5 / dt).round() as usize {
            a.step(dt).unwrap();
            b.step(dt).unwrap();
        }
        (a.q(ia)[0] - b.q(ib)[0]).abs()
    };
    let (g1, g2, g3) = (gap(1e-3), gap(5e-4), gap(2.5e-4));
    println!("gap at dt = 1e-3, 5e-4, 2.5e-4: {g1:e} {g2:e} {g3:e}");
    for ratio in [g1 / g2, g2 / g3] {
        assert!(
            (ratio - 2.0).abs() < 0.2,
            "gap ratio {ratio} (first order expected)"
        );
    }
}

#[test]
fn stiff_springs_on_a_gravity_chain_stay_finite() {
    // A 10-link chain under gravity with k = 1e8 on every joint at dt = 1/60: the
    // coupling terms stay explicit, the stiff joint-local terms are implicit.
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let body = Body::new(
        1.0,
        DVec3::new(0.0, -0.5, 0.0),
        DMat3::from_diagonal(DVec3::new(0.1, 0.02, 0.1)),
    );
    let mut spec = ArticulationSpec::new();
    for i in 0..10 {
        let at = DVec3::new(0.0, if i == 0 { 0.0 } else { -1.0 }, 0.0);
        let axis = if i % 2 == 0 { DVec3::Z } else { DVec3::X };
        let mut link = LinkSpec::new(
            format!("l{i}"),
            body,
            Joint::revolute(axis).at(at, DVec3::ZERO),
        )
        .q(0.3)
        .spring(1e8, 0.0)
        .damping(10.0);
        if i > 0 {
            link = link.parent(format!("l{}", i - 1));
        }
        spec = spec.link(link);
    }
    let id = world.add_articulation(&spec).unwrap();
    for _ in 0..600 {
        world.step(1.0 / 60.0).unwrap();
    }
    let q = world.q(id);
    assert!(q.iter().all(|x| x.abs() < 0.31), "{q:?}");
}

#[test]
fn limits_stop_a_step_and_keep_the_state() {
    let (mut world, id) = rotor(0.0, 0.0, true);
    world.set_limits(Limits {
        max_qd: 0.5,
        ..Limits::default()
    });
    let q = world.q(id);
    match world.step(0.01) {
        Err(StepError::LimitExceeded {
            link,
            quantity,
            value,
            limit,
            at,
            ..
        }) => {
            assert_eq!(
                (link.as_str(), quantity, value, limit, at.step),
                ("rotor", "qd", -1.0, 0.5, 0)
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(world.q(id), q);
    world.set_limits(Limits::default());
    world.step(0.01).unwrap();
}
