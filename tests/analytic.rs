//! Analytic cases: results known in closed form.

use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Joint, LinkSpec, World};

/// A point-like bob of mass m on a massless rod of length l (tiny inertia about the com).
fn pendulum(q0: f64, l: f64) -> (World, plume::ArticulationId) {
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let bob = Body::new(
        2.0,
        DVec3::new(0.0, -l, 0.0),
        DMat3::from_diagonal(DVec3::splat(1e-9)),
    );
    let spec =
        ArticulationSpec::new().link(LinkSpec::new("bob", bob, Joint::revolute(DVec3::Z)).q(q0));
    let id = world.add_articulation(&spec).unwrap();
    (world, id)
}

#[test]
fn small_angle_period_of_a_simple_pendulum() {
    // T = 2π √(l/g) (1 + θ₀²/16 + …). At θ₀ = 1e-3 the correction is 6e-8 relative.
    // Integrate with a small step and time zero crossings of q by linear interpolation:
    // SIE at dt = 1e-4 has a period error O((ω dt)²) ≈ 1e-8 relative.
    let (l, theta0, dt) = (0.8, 1e-3, 1e-4);
    let (mut world, id) = pendulum(theta0, l);
    let mut crossings = Vec::new();
    let mut prev = world.q(id)[0];
    while crossings.len() < 5 {
        world.step(dt).unwrap();
        let q = world.q(id)[0];
        if prev > 0.0 && q <= 0.0 {
            crossings.push(world.time() - dt * q / (q - prev));
        }
        prev = q;
    }
    let period = (crossings[4] - crossings[0]) / 4.0;
    let exact = 2.0 * std::f64::consts::PI * (l / 9.81f64).sqrt();
    let rel = (period - exact).abs() / exact;
    assert!(rel < 1e-6, "period {period} vs {exact} (rel {rel:e})");
}

#[test]
fn hanging_chain_at_rest_stays_at_rest_exactly() {
    // Every com straight below its joint, q = q̇ = 0: gravity passes through every
    // axis, so q̈ = 0 exactly (each term is a product with an exact zero).
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let body = Body::new(
        1.3,
        DVec3::new(0.0, -0.5, 0.0),
        DMat3::from_diagonal(DVec3::new(0.1, 0.02, 0.1)),
    );
    let mut spec = ArticulationSpec::new();
    for i in 0..10 {
        let joint = Joint::revolute(if i % 2 == 0 { DVec3::Z } else { DVec3::X })
            .at(DVec3::new(0.0, -1.0, 0.0) * (i.min(1) as f64), DVec3::ZERO);
        let mut link = LinkSpec::new(format!("l{i}"), body, joint);
        if i > 0 {
            link = link.parent(format!("l{}", i - 1));
        }
        spec = spec.link(link);
    }
    let id = world.add_articulation(&spec).unwrap();
    for _ in 0..1000 {
        world.step(1.0 / 60.0).unwrap();
    }
    assert!(world
        .q(id)
        .iter()
        .chain(&world.qd(id))
        .chain(&world.qdd(id))
        .all(|&x| x == 0.0));
}

#[test]
fn prismatic_joint_falls_at_g_along_its_axis() {
    // A free slider along a unit axis a: q̈ = g·a exactly (no rotation couples in).
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let axis = DVec3::new(1.0, -2.0, 0.5).normalize();
    let body = Body::new(
        3.0,
        DVec3::new(0.2, 0.1, -0.3),
        DMat3::from_diagonal(DVec3::splat(0.05)),
    );
    let spec = ArticulationSpec::new().link(LinkSpec::new("slider", body, Joint::prismatic(axis)));
    let id = world.add_articulation(&spec).unwrap();
    world.forward().unwrap();
    let want = DVec3::new(0.0, -9.81, 0.0).dot(axis);
    // One ABA evaluation of O(1) numbers: a few ulp.
    assert!(
        (world.qdd(id)[0] - want).abs() < 1e-14,
        "{} vs {want}",
        world.qdd(id)[0]
    );
}

#[test]
fn spring_damper_joint_decays_like_the_analytic_oscillator() {
    // No gravity: a rotor on a revolute spring-damper joint obeys I q̈ = −k q − c q̇
    // (armature a adds to I). Compare q(t) with the closed-form under-damped solution,
    // for both treatments of the joint spring-damper under semi-implicit Euler.
    let (izz, arm, k, c, q0): (f64, f64, f64, f64, f64) = (0.3, 0.2, 50.0, 0.4, 0.5);
    let i = izz + arm;
    let (w0, zeta) = ((k / i).sqrt(), c / (2.0 * (k * i).sqrt()));
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let dt = 1e-5;
    // Explicit: symplectic Euler's phase error after t = 1 s is ≈ ω²·dt·t/2 ≈ 5e-4 rad
    // of phase, times |q̇|/ω ≤ q0 → bound 2e-4·q0 holds with the slow decay here
    // (measured ≈ 1e-5·q0). Implicit (backward Euler on the joint): an extra
    // amplitude decay ≈ ½·ω²·dt·t = 5e-4 relative → bound 1e-3·q0.
    for (implicit, bound) in [(false, 2e-4), (true, 1e-3)] {
        let mut world = World::new(DVec3::ZERO);
        world.set_implicit_joints(implicit);
        let body = Body::new(
            1.0,
            DVec3::ZERO,
            DMat3::from_diagonal(DVec3::new(0.2, 0.2, izz)),
        );
        let link = LinkSpec::new("rotor", body, Joint::revolute(DVec3::Z))
            .q(q0)
            .spring(k, 0.0)
            .damping(c)
            .armature(arm);
        let id = world
            .add_articulation(&ArticulationSpec::new().link(link))
            .unwrap();
        for _ in 0..100_000 {
            world.step(dt).unwrap();
        }
        let t = world.time();
        let exact =
            q0 * (-zeta * w0 * t).exp() * ((wd * t).cos() + zeta * w0 / wd * (wd * t).sin());
        let got = world.q(id)[0];
        println!(
            "implicit {implicit}: q({t}) = {got}, exact {exact}, error {:.2e}",
            (got - exact).abs() / q0
        );
        assert!(
            (got - exact).abs() < bound * q0,
            "implicit {implicit}: q({t}) = {got}, exact {exact}"
        );
    }
}
