//! Joint limits: a one-sided spring-damper stop, taken implicitly under the default
//! integrator, so a joint driven onto its end stops there at any step and stiffness,
//! gains no energy, and comes to rest on it; inside its range a limit changes nothing
//! but rounding. The other integrators take the default stop explicitly and gain no
//! energy from it either.

use glam::{DMat3, DVec3};
use plume::{
    ArticulationId, ArticulationSpec, Body, Integrator, Joint, JointLimit, LinkSpec, World,
};

const G: f64 = 9.81;
/// Start of the swing: near horizontal, falling towards the stop.
const Q0: f64 = -1.5;
/// The stop: gravity pushes the bob into it from above, so it must rest there.
const UPPER: f64 = -0.5;

/// A 1 kg bob 1 m below a revolute joint about z, gravity along −y (q = 0 hangs).
fn pendulum(limit: Option<JointLimit>) -> (World, ArticulationId) {
    pendulum_with(limit, Integrator::SemiImplicitEuler)
}

fn pendulum_with(limit: Option<JointLimit>, integrator: Integrator) -> (World, ArticulationId) {
    let mut world = World::new(DVec3::new(0.0, -G, 0.0));
    world.set_integrator(integrator);
    let body = Body::new(
        1.0,
        DVec3::new(0.0, -1.0, 0.0),
        DMat3::from_diagonal(DVec3::splat(0.01)),
    );
    let mut link = LinkSpec::new("bob", body, Joint::revolute(DVec3::Z)).q(Q0);
    if let Some(l) = limit {
        link = link.limit(l);
    }
    let id = world
        .add_articulation(&ArticulationSpec::new().link(link))
        .unwrap();
    (world, id)
}

/// The largest |E − E₀| of the same pendulum without a stop over `steps`: how far
/// semi-implicit Euler's own energy wanders at this `dt` (it is symplectic, not
/// energy-exact).
fn free_energy_wander(dt: f64, steps: usize) -> f64 {
    free_energy_wander_with(dt, steps, Integrator::SemiImplicitEuler)
}

fn free_energy_wander_with(dt: f64, steps: usize, integrator: Integrator) -> f64 {
    let (mut world, id) = pendulum_with(None, integrator);
    let e0 = world.energy(id).total();
    (0..steps)
        .map(|_| {
            world.step(dt).unwrap();
            (world.energy(id).total() - e0).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_pendulum_released_onto_a_stop_stays_near_it_gains_no_energy_and_rests_on_it() {
    // Speed at the stop, from energy conservation: ½·I·v² = m·g·L·(cos(UPPER) − cos(Q0)).
    let inertia = 1.0 + 0.01;
    let v_impact = (2.0 * G * (UPPER.cos() - Q0.cos()) / inertia).sqrt();
    for dt in [1.0 / 60.0, 1.0 / 240.0] {
        for stop in [
            JointLimit::new(-3.0, UPPER),
            JointLimit::new(-3.0, UPPER).with_stop(Some(1e9), None),
            JointLimit::new(-3.0, UPPER).with_stop(Some(1e9), Some(1e3)),
        ] {
            let steps = (5.0 / dt) as usize;
            let (mut world, id) = pendulum(Some(stop));
            let e0 = world.energy(id).total();
            let wander = free_energy_wander(dt, steps);
            let mut past = 0.0f64;
            for step in 0..steps {
                world.step(dt).unwrap();
                let (q, qd) = (world.q(id)[0], world.qd(id)[0]);
                assert!(
                    q.is_finite() && qd.is_finite(),
                    "dt {dt} {stop:?}: step {step}"
                );
                past = past.max(q - UPPER);
                let e = world.energy(id).total();
                assert!(
                    e <= e0 + wander,
                    "dt {dt} {stop:?}: step {step} energy {e} > {e0} + {wander}"
                );
            }
            // The stop catches the joint within one step's travel at the impact speed.
            assert!(past <= dt * v_impact, "dt {dt} {stop:?}: passed by {past}");
            // At rest on the stop: the static sag into it is the gravity torque over the
            // stop's stiffness (default: M/(2·dt)²), below one step's travel as well.
            let (q, qd) = (world.q(id)[0], world.qd(id)[0]);
            assert!(qd.abs() < 1e-6, "dt {dt} {stop:?}: still moving at {qd}");
            // Equilibrium: k·(q − UPPER) = m·g·L·sin(−q), solved by fixed-point iteration
            // (a contraction: its slope m·g·L·cos(q)/k is below 0.01 here).
            let k = stop.stiffness.unwrap_or(inertia / (4.0 * dt * dt));
            let mut rest = UPPER;
            for _ in 0..50 {
                rest = UPPER + G * (-rest).sin() / k;
            }
            assert!(
                (q - rest).abs() <= 1e-9,
                "dt {dt} {stop:?}: rests at {q}, expected {rest}"
            );
        }
    }
}

#[test]
fn a_stop_of_any_stiffness_and_damping_stays_finite_and_holds() {
    for k in [1.0, 1e3, 1e6, 1e9] {
        for b in [0.0, 1.0, 1e6, 1e9] {
            for dt in [1.0 / 15.0, 1.0 / 60.0, 1.0 / 240.0] {
                let stop = JointLimit::new(-3.0, UPPER).with_stop(Some(k), Some(b));
                let (mut world, id) = pendulum(Some(stop));
                let mut past = 0.0f64;
                for _ in 0..(3.0 / dt) as usize {
                    world.step(dt).unwrap();
                    let q = world.q(id)[0];
                    assert!(q.is_finite() && world.qd(id)[0].is_finite());
                    past = past.max(q - UPPER);
                }
                // The bob arrives at v < 4 rad/s (3.96 from energy conservation). A stop
                // the step resolves (√(M/k) > dt) takes it in like a spring, v·√(M/k);
                // a stiffer one within one step's travel, v·dt; plus the static sag
                // under the bob's weight, m·g·L/k.
                let bound = 4.0 * dt.max((1.01 / k).sqrt()) + G / k;
                assert!(
                    past <= bound,
                    "k {k:e}, b {b:e}, dt {dt}: passed by {past} > {bound}"
                );
            }
        }
    }
}

#[test]
fn every_integrator_stops_the_pendulum_without_gaining_energy() {
    let dt = 1.0 / 240.0;
    let steps = (3.0 / dt) as usize;
    for integrator in Integrator::ALL {
        let (mut world, id) = pendulum_with(Some(JointLimit::new(-3.0, UPPER)), integrator);
        let e0 = world.energy(id).total();
        let wander = free_energy_wander_with(dt, steps, integrator);
        let mut past = 0.0f64;
        for step in 0..steps {
            world.step(dt).unwrap();
            past = past.max(world.q(id)[0] - UPPER);
            let e = world.energy(id).total();
            assert!(
                e <= e0 + wander,
                "{integrator:?}: step {step} energy {e} > {e0} + {wander}"
            );
        }
        // The default stop (√(M/k) = 2·dt) takes the 3.96 rad/s bob in within
        // v·2·dt, plus its static sag m·g·L·4·dt²/M.
        let bound = 4.0 * 2.0 * dt + G * 4.0 * dt * dt;
        assert!(past <= bound, "{integrator:?}: passed by {past} > {bound}");
    }
}

#[test]
fn a_changed_limit_takes_effect_at_the_next_step() {
    let (mut world, id) = pendulum(Some(JointLimit::new(-3.0, 3.0)));
    let bob = world.link_by_name(id, "bob").unwrap();
    for _ in 0..10 {
        world.step(1.0 / 240.0).unwrap();
    }
    // Narrowed in place (no structural change): the new end must hold at once.
    world
        .set_limit(bob, Some(JointLimit::new(-3.0, UPPER)))
        .unwrap();
    let mut past = 0.0f64;
    for _ in 0..1200 {
        world.step(1.0 / 240.0).unwrap();
        past = past.max(world.q(id)[0] - UPPER);
    }
    assert!(past < 4.0 / 240.0, "passed the new end by {past}");
}

#[test]
fn a_stop_on_a_floating_robot_reads_its_own_rows() {
    // A free base carrying an arm: the arm's q row (after the base's 7) differs from
    // its v row (after the base's 6). No gravity; a joint torque of 0.5 N·m turns the
    // arm (and the base the other way) until the arm's upper end at 0.5 rad holds it.
    let mut world = World::new(DVec3::ZERO);
    let body = Body::new(
        1.0,
        DVec3::new(0.0, -0.5, 0.0),
        DMat3::from_diagonal(DVec3::splat(0.02)),
    );
    let arm_joint = Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -1.0, 0.0), DVec3::ZERO);
    let spec = ArticulationSpec::new()
        .link(LinkSpec::new("base", body, Joint::free()))
        .link(
            LinkSpec::new("arm", body, arm_joint)
                .parent("base")
                .tau(0.5)
                .limit(JointLimit::new(-0.5, 0.5)),
        );
    let id = world.add_articulation(&spec).unwrap();
    let dt = 1.0 / 240.0;
    let mut past = 0.0f64;
    for _ in 0..960 {
        world.step(dt).unwrap();
        let q = world.q(id);
        assert_eq!(q.len(), 8);
        past = past.max(q[7] - 0.5);
    }
    let (q, qd) = (world.q(id)[7], world.qd(id)[6]);
    // At rest on the end, pressed in by τ over the stop's stiffness (M_ii/(2·dt)² with
    // M_ii ≥ 0.02 + 1·0.5²: a sag below 2e-4 rad); never deeper than a step's travel
    // at the few rad/s the torque can build over half a radian.
    assert!(qd.abs() < 1e-6, "arm still moving: {qd}");
    assert!(q > 0.5 && q - 0.5 < 2e-4, "arm rests at {q}");
    assert!(past < 0.05, "passed the end by {past}");
}

#[test]
fn a_joint_inside_its_range_moves_bit_for_bit_as_without_a_limit() {
    let (mut free, a) = pendulum(None);
    let (mut limited, b) = pendulum(Some(JointLimit::new(-2.0, 2.0)));
    for _ in 0..2000 {
        free.step(1.0 / 240.0).unwrap();
        limited.step(1.0 / 240.0).unwrap();
        // No stop engaged: the passes are those of the pendulum without a limit.
        assert_eq!(free.q(a), limited.q(b));
        assert_eq!(free.qd(a), limited.qd(b));
    }
    // A chain too: with springs and dampers switched on, the passes would take a child's
    // D by the general downdate rather than the exact z-projection (equal only to
    // rounding); they are switched on only in a step in which a stop is engaged.
    let double = |limit: Option<JointLimit>| {
        let mut world = World::new(DVec3::new(0.0, -G, 0.0));
        let body = Body::new(
            1.0,
            DVec3::new(0.0, -1.0, 0.0),
            DMat3::from_diagonal(DVec3::splat(0.01)),
        );
        let mut upper = LinkSpec::new("upper", body, Joint::revolute(DVec3::Z)).q(0.8);
        let mut lower = LinkSpec::new(
            "lower",
            body,
            Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -1.0, 0.0), DVec3::ZERO),
        )
        .parent("upper");
        if let Some(l) = limit {
            upper = upper.limit(l);
            lower = lower.limit(l);
        }
        let id = world
            .add_articulation(&ArticulationSpec::new().link(upper).link(lower))
            .unwrap();
        (world, id)
    };
    let (mut free, a) = double(None);
    let (mut limited, b) = double(Some(JointLimit::new(-10.0, 10.0)));
    for _ in 0..240 {
        free.step(1.0 / 240.0).unwrap();
        limited.step(1.0 / 240.0).unwrap();
        assert_eq!(free.q(a), limited.q(b));
        assert_eq!(free.qd(a), limited.qd(b));
    }
    // ... and a stop that engages is taken: with ends at ±0.5 rad (the upper joint starts
    // at 0.8, past one) the chain is held back from its free swing.
    let (mut free, a) = double(None);
    let (mut limited, b) = double(Some(JointLimit::new(-0.5, 0.5)));
    let mut differ = false;
    for step in 0..240 {
        free.step(1.0 / 240.0).unwrap();
        limited.step(1.0 / 240.0).unwrap();
        differ |= free.q(a) != limited.q(b);
        // Back on its end within the stop's few time constants (2·dt each), then held:
        // gravity's torque over the default stiffness sags it by well under 0.01 rad.
        if step >= 20 {
            let q = limited.q(b);
            assert!(q.iter().all(|x| x.abs() <= 0.51), "step {step}: {q:?}");
        }
    }
    assert!(differ);
}

#[test]
fn the_lower_end_holds_too_and_a_limit_can_be_set_and_removed() {
    let (mut world, id) = pendulum(None);
    let bob = world.link_by_name(id, "bob").unwrap();
    world.set_q(id, &[1.5]).unwrap();
    world
        .set_limit(bob, Some(JointLimit::new(0.5, f64::INFINITY)))
        .unwrap();
    for _ in 0..1200 {
        world.step(1.0 / 240.0).unwrap();
        assert!(world.q(id)[0] > 0.5 - 1.0 / 240.0 * 4.0);
    }
    assert!((world.q(id)[0] - 0.5).abs() < 1e-2, "{}", world.q(id)[0]);
    world.set_limit(bob, None).unwrap();
    for _ in 0..240 {
        world.step(1.0 / 240.0).unwrap();
    }
    assert!(
        world.q(id)[0] < 0.0,
        "free again: swings through the bottom"
    );
}

#[test]
fn limits_in_lanes_match_each_member_alone() {
    // Nine pendulums of one shape run as one group (lanes where the CPU has them),
    // each with its own stop; each must move as it does alone.
    let stop = |k: usize| JointLimit::new(-3.0, -1.0 + 0.1 * k as f64);
    let mut batch = World::new(DVec3::new(0.0, -G, 0.0));
    let body = Body::new(
        1.0,
        DVec3::new(0.0, -1.0, 0.0),
        DMat3::from_diagonal(DVec3::splat(0.01)),
    );
    let ids: Vec<_> = (0..9)
        .map(|k| {
            let link = LinkSpec::new("bob", body, Joint::revolute(DVec3::Z))
                .q(Q0)
                .limit(stop(k));
            batch
                .add_articulation(&ArticulationSpec::new().link(link))
                .unwrap()
        })
        .collect();
    let mut alone: Vec<_> = (0..9).map(|k| pendulum(Some(stop(k)))).collect();
    for _ in 0..600 {
        batch.step(1.0 / 240.0).unwrap();
        for (w, _) in &mut alone {
            w.step(1.0 / 240.0).unwrap();
        }
    }
    for (k, (&id, (w, a))) in ids.iter().zip(&alone).enumerate() {
        let (x, y) = (batch.q(id)[0], w.q(*a)[0]);
        // A lane performs the single member's operations in the same order (README,
        // Performance): the same bits.
        assert_eq!(x, y, "member {k}");
        assert!(
            x < -1.0 + 0.1 * k as f64 + 1.0 / 240.0 * 4.0,
            "member {k} at {x}"
        );
    }
}

#[test]
fn a_bad_limit_is_refused_naming_the_field() {
    let body = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), DMat3::IDENTITY);
    let refuse = |link: LinkSpec| {
        let e = ArticulationSpec::new().link(link).validate().unwrap_err();
        e.to_string()
    };
    let hinge = || LinkSpec::new("bob", body, Joint::revolute(DVec3::Z));
    let e = refuse(hinge().limit(JointLimit::new(1.0, -1.0)));
    assert!(e.contains("lower") && e.contains("≤ upper"), "{e}");
    let e = refuse(hinge().limit(JointLimit::new(f64::NAN, 1.0)));
    assert!(e.contains("lower") && e.contains("not a number"), "{e}");
    let e = refuse(hinge().limit(JointLimit::new(0.0, 1.0).with_stop(Some(-1.0), None)));
    assert!(e.contains("limit_stiffness"), "{e}");
    let ball = LinkSpec::new("bob", body, Joint::spherical()).limit(JointLimit::new(0.0, 1.0));
    let e = refuse(ball);
    assert!(e.contains("limit"), "{e}");
    let mut world = World::new(DVec3::ZERO);
    let id = world
        .add_articulation(&ArticulationSpec::new().link(hinge()))
        .unwrap();
    let bob = world.link_by_name(id, "bob").unwrap();
    let e = world
        .set_limit(bob, Some(JointLimit::new(2.0, 1.0)))
        .unwrap_err();
    assert!(e.to_string().contains("lower"), "{e}");
}
