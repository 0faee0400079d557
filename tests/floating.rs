//! Free and spherical joints, external forces and massless links: identities,
//! invariants and closed forms (the Pinocchio comparison is `fixtures_floating.rs`).

mod common;

use common::{random_gravity, rel_err, Rng};
use glam::{DMat3, DQuat, DVec3};
use plume::reference::{crba, forward_dynamics_crba, rnea};
use plume::{ArticulationSpec, Body, Integrator, Joint, LinkSpec, World};

/// A random unit quaternion as `[qx, qy, qz, qw]`.
fn random_quat(rng: &mut Rng) -> [f64; 4] {
    let q = DQuat::from_scaled_axis(rng.vec3(3.0));
    [q.x, q.y, q.z, q.w]
}

/// A random tree with a free root, spherical, revolute and prismatic joints below,
/// some massless links (always with a child), damping, joint forces and external
/// forces on some links.
fn random_floating_tree(rng: &mut Rng, n: usize) -> ArticulationSpec {
    let mut spec = ArticulationSpec::new();
    let mut massless_needs_child = None;
    for i in 0..n {
        let roll = rng.uniform(0.0, 1.0);
        // Massless links carry 1-dof joints, as in robot files: a massless ball
        // joint whose subtree acts as a point mass has a singular D.
        let massless = i > 0 && i + 1 < n && rng.uniform(0.0, 1.0) < 0.2;
        let roll = if massless { 0.3 + 0.7 * roll } else { roll };
        let joint = if i == 0 {
            Joint::free()
        } else if roll < 0.3 {
            Joint::spherical()
        } else if roll < 0.7 {
            Joint::revolute(rng.unit())
        } else {
            Joint::prismatic(rng.unit())
        }
        .at(rng.vec3(0.5), rng.vec3(3.0));
        let body = if massless {
            Body::new(0.0, DVec3::ZERO, DMat3::ZERO)
        } else {
            let mass = 10f64.powf(rng.uniform(-1.0, 1.0));
            let d = DVec3::new(
                rng.uniform(0.1, 1.0),
                rng.uniform(0.1, 1.0),
                rng.uniform(0.1, 1.0),
            );
            // Moments of a box with edges from d: the triangle inequality holds.
            let m = DVec3::new(
                d.y * d.y + d.z * d.z,
                d.x * d.x + d.z * d.z,
                d.x * d.x + d.y * d.y,
            ) * (mass / 12.0);
            let r = DMat3::from_quat(DQuat::from_scaled_axis(rng.vec3(3.0)));
            Body::new(
                mass,
                rng.vec3(0.3),
                r * DMat3::from_diagonal(m) * r.transpose(),
            )
        };
        let kind = joint.kind;
        let mut link = LinkSpec::new(format!("l{i}"), body, joint);
        let nv = kind.nv();
        let values =
            |rng: &mut Rng, s: f64| (0..nv).map(|_| rng.uniform(-s, s)).collect::<Vec<_>>();
        if kind.is_multi() {
            let mut q: Vec<f64> = (0..kind.nq() - 4).map(|_| rng.uniform(-1.0, 1.0)).collect();
            q.extend(random_quat(rng));
            link = link.q(q);
        } else {
            link = link.q(rng.uniform(-1.5, 1.5));
        }
        link = link.qd(values(rng, 2.0)).tau(values(rng, 3.0));
        link = link.damping((0..nv).map(|_| rng.uniform(0.0, 1.0)).collect::<Vec<_>>());
        if !massless && rng.uniform(0.0, 1.0) < 0.4 {
            link = link.external(rng.vec3(5.0), rng.vec3(2.0), Some(rng.vec3(0.3)));
        }
        // A massless link's first later link hangs from it, so it has a child.
        let parent = match massless_needs_child.take() {
            Some(p) => Some(p),
            None if i == 0 => None,
            None => Some(rng.below(i)),
        };
        if let Some(p) = parent {
            link = link.parent(format!("l{p}"));
        }
        if massless {
            massless_needs_child = Some(i);
        }
        spec = spec.link(link);
    }
    spec
}

#[test]
fn aba_solves_the_dense_equations_of_motion_on_random_floating_trees() {
    // M·q̈ + h = τ + passive + Jᵀ·f_ext, with M from CRBA and h from RNEA (external
    // forces included): residual within 1e-11 of the terms' scale (O(1e2) values
    // through O(n) roundings each).
    let mut rng = Rng::new(2026);
    let mut worst = 0.0f64;
    for n in [1, 2, 3, 5, 8, 13, 20] {
        for _ in 0..6 {
            let spec = random_floating_tree(&mut rng, n);
            let mut world = World::new(random_gravity(&mut rng));
            let id = world.add_articulation(&spec).unwrap();
            world.forward().unwrap();
            let (q, qd, qdd) = (world.q(id), world.qd(id), world.qdd(id));
            let model = world.model(id);
            let m = crba(&model, &q);
            let h = rnea(&model, world.gravity(), &q, &qd, &vec![0.0; model.nv]);
            let tau = model.applied_forces();
            let passive = model.passive_forces(&q, &qd);
            let mut scale = 1.0f64;
            let mut residual = 0.0f64;
            for i in 0..model.nv {
                let mq: f64 = (0..model.nv).map(|j| m[i][j] * qdd[j]).sum();
                scale = scale.max(mq.abs()).max(h[i].abs()).max(tau[i].abs());
                residual = residual.max((mq + h[i] - tau[i] - passive[i]).abs());
            }
            worst = worst.max(residual / scale);
            assert!(
                residual <= 1e-11 * scale,
                "n = {n}: residual {residual:e}, scale {scale:e}"
            );
            // And the dense solve agrees.
            let dense = forward_dynamics_crba(&model, world.gravity(), &q, &qd, &tau);
            assert!(rel_err(&qdd, &dense) < 1e-9, "n = {n}");
        }
    }
    println!("worst relative residual of M·q̈ + h − τ: {worst:e}");
}

fn free_box(inertia: DVec3, w: DVec3) -> (World, plume::ArticulationId) {
    let body = Body::new(2.0, DVec3::ZERO, DMat3::from_diagonal(inertia));
    let spec = ArticulationSpec::new()
        .link(LinkSpec::new("box", body, Joint::free()).qd([0.0, 0.0, 0.0, w.x, w.y, w.z]));
    let mut world = World::new(DVec3::ZERO);
    let id = world.add_articulation(&spec).unwrap();
    (world, id)
}

/// Complete elliptic integral of the first kind K(k), by the arithmetic–geometric mean.
fn elliptic_k(k2: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k2).sqrt());
    for _ in 0..40 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    std::f64::consts::PI / (2.0 * a)
}

#[test]
fn tumbling_box_conserves_energy_and_momentum_and_flips_on_time() {
    // Spin about the intermediate axis, slightly off: the tennis-racket flip.
    let inertia = DVec3::new(1.0, 2.0, 3.0);
    let w0 = DVec3::new(0.4, 3.0, 0.4);
    let (mut world, id) = free_box(inertia, w0);
    world.set_integrator(Integrator::Rk4);
    let (i1, i2, i3) = (inertia.x, inertia.y, inertia.z);
    let two_e = (inertia * w0 * w0).element_sum();
    let m2 = (inertia * inertia * w0 * w0).element_sum();
    assert!(m2 > two_e * i2, "this closed form is for M² > 2E·I₂");
    // Landau & Lifshitz §37: ω₂ ∝ sn(λt, k), period 4K(k)/λ.
    let lambda = ((i3 - i2) * (m2 - two_e * i1) / (i1 * i2 * i3)).sqrt();
    let k2 = (i2 - i1) * (two_e * i3 - m2) / ((i3 - i2) * (m2 - two_e * i1));
    let period = 4.0 * elliptic_k(k2) / lambda;
    assert!(period < 8.0, "two periods fit in 20 s ({period} s)");
    let e0 = world.energy(id).kinetic;
    let l0 = world.momentum(id).1.length();
    let dt = 1e-3;
    let mut crossings = Vec::new();
    let mut prev = world.qd(id)[4];
    for step in 1..=20_000 {
        world.step(dt).unwrap();
        let w2 = world.qd(id)[4];
        if prev < 0.0 && w2 >= 0.0 {
            // Linear interpolation of the upward zero crossing of ω₂.
            crossings.push((step as f64 - w2 / (w2 - prev)) * dt);
        }
        prev = w2;
    }
    let e = world.energy(id).kinetic;
    let l = world.momentum(id).1.length();
    // RK4's error at 1 ms on a motion of period ~6 s: ~1e-12 per step, far below.
    assert!(((e - e0) / e0).abs() < 1e-8, "energy {e0} → {e}");
    assert!(((l - l0) / l0).abs() < 1e-8, "|L| {l0} → {l}");
    assert!(crossings.len() >= 2, "ω₂ flipped back: {crossings:?}");
    let measured = crossings[1] - crossings[0];
    assert!(
        ((measured - period) / period).abs() < 0.01,
        "flip period {measured} s, closed form {period} s"
    );
    let q = world.q(id);
    let norm = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-12, "|quaternion| = {norm}");
}

/// A free base carrying a 6-joint arm whose joints are driven by constant torques
/// `torque·(±1)`, in zero gravity.
fn space_arm(torque: f64) -> ArticulationSpec {
    let cube = |m: f64, s: f64| {
        Body::new(
            m,
            DVec3::ZERO,
            DMat3::from_diagonal(DVec3::splat(m * s * s / 6.0)),
        )
    };
    let rod = |m: f64| {
        Body::new(
            m,
            DVec3::new(0.0, 0.0, 0.15),
            DMat3::from_diagonal(DVec3::new(0.01, 0.01, 0.002) * m),
        )
    };
    let axes = [DVec3::Z, DVec3::Y, DVec3::Y, DVec3::X, DVec3::Y, DVec3::Z];
    let mut spec =
        ArticulationSpec::new().link(LinkSpec::new("base", cube(20.0, 0.5), Joint::free()));
    let mut parent = "base".to_owned();
    for (i, axis) in axes.into_iter().enumerate() {
        let name = format!("j{i}");
        let at = if i == 0 {
            DVec3::new(0.0, 0.0, 0.25)
        } else {
            DVec3::new(0.0, 0.0, 0.3)
        };
        spec = spec.link(
            LinkSpec::new(
                &name,
                rod(2.0 - 0.2 * i as f64),
                Joint::revolute(axis).at(at, DVec3::ZERO),
            )
            .parent(&parent)
            .tau(if i % 2 == 0 { torque } else { -0.5 * torque }),
        );
        parent = name;
    }
    spec
}

/// |linear| + |angular| momentum after `seconds` of RK4 at `dt`, and the largest
/// base angular rate seen.
fn space_arm_run(torque: f64, dt: f64, seconds: f64) -> (f64, f64) {
    let mut world = World::new(DVec3::ZERO);
    let id = world.add_articulation(&space_arm(torque)).unwrap();
    world.set_integrator(Integrator::Rk4);
    let mut turned = 0.0f64;
    for _ in 0..(seconds / dt).round() as usize {
        world.step(dt).unwrap();
        turned = turned.max(
            world.qd(id)[3..6]
                .iter()
                .fold(0.0f64, |m, x| m.max(x.abs())),
        );
    }
    let (lin, ang) = world.momentum(id);
    (lin.length() + ang.length(), turned)
}

#[test]
fn space_arm_keeps_zero_total_momentum() {
    // Internal forces only: the exact dynamics keep the total momentum at its start
    // value, zero. Joints reaching ~3 rad/s over 2 s, RK4 at 1 ms: within 1e-9.
    let (p, turned) = space_arm_run(0.3, 1e-3, 2.0);
    assert!(p < 1e-9, "|momentum| = {p:e}");
    // The base really counter-rotates.
    assert!(turned > 1e-2, "base angular rate {turned}");
}

#[test]
fn rk4_keeps_fourth_order_on_a_tumbling_body() {
    // The configuration error after 2 s of a fast tumble, against RK4 at 1e-4 s:
    // halving dt divides it by 2⁴ = 16 when the stages combine tangent rates through
    // dexp⁻¹ (without that correction the scheme is second order on SE(3), a ratio
    // near 4).
    let run = |dt: f64| {
        let (mut world, id) = free_box(DVec3::new(1.0, 2.0, 3.0), DVec3::new(0.4, 3.0, 0.4));
        world.set_qd(id, &[0.5, -0.2, 0.3, 0.4, 3.0, 0.4]).unwrap();
        world.set_integrator(Integrator::Rk4);
        for _ in 0..(2.0 / dt).round() as usize {
            world.step(dt).unwrap();
        }
        world.q(id)
    };
    let exact = run(1e-4);
    let err = |q: Vec<f64>| {
        q.iter()
            .zip(&exact)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
    };
    let (coarse, fine) = (err(run(2e-2)), err(run(1e-2)));
    let ratio = coarse / fine;
    assert!(
        (12.0..20.0).contains(&ratio),
        "error ratio {ratio} ({coarse:e} → {fine:e})"
    );
}

#[test]
fn a_force_at_the_centre_of_mass_accelerates_a_free_body_by_f_over_m() {
    let body = Body::new(
        4.0,
        DVec3::new(0.1, 0.0, 0.0),
        DMat3::from_diagonal(DVec3::new(0.2, 0.3, 0.4)),
    );
    let rot = DQuat::from_rotation_z(0.7);
    let spec = ArticulationSpec::new().link(
        LinkSpec::new("b", body, Joint::free())
            .q([0.0, 0.0, 0.0, rot.x, rot.y, rot.z, rot.w])
            .external(DVec3::new(8.0, 0.0, 0.0), DVec3::ZERO, None),
    );
    let mut world = World::new(DVec3::ZERO);
    let id = world.add_articulation(&spec).unwrap();
    world.forward().unwrap();
    let qdd = world.qdd(id);
    // No angular acceleration; the com accelerates at F/m = 2 m/s² along world x, and
    // (at rest) the body-frame linear acceleration of the origin is Rᵀ·a_com.
    let a_body = rot.inverse() * DVec3::new(2.0, 0.0, 0.0);
    let want = [a_body.x, a_body.y, a_body.z, 0.0, 0.0, 0.0];
    for (a, b) in qdd.iter().zip(want) {
        assert!((a - b).abs() < 1e-14, "{qdd:?}");
    }
    // Cleared, it floats.
    world.clear_external_forces();
    world.forward().unwrap();
    assert!(world.qdd(id).iter().all(|&a| a == 0.0));
}

#[test]
fn every_integrator_keeps_quaternions_unit_and_tumbling_energy_close() {
    for integrator in Integrator::ALL {
        let (mut world, id) = free_box(DVec3::new(1.0, 2.0, 3.0), DVec3::new(0.3, 1.0, -0.4));
        world.set_integrator(integrator);
        let e0 = world.energy(id).kinetic;
        for _ in 0..500 {
            world.step(1e-3).unwrap();
        }
        let q = world.q(id);
        let norm = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(
            (norm - 1.0).abs() < 1e-12,
            "{}: |q| = {norm}",
            integrator.name()
        );
        let e = world.energy(id).kinetic;
        // Half a second at 1 ms: first-order schemes drift by O(dt), the others far less.
        assert!(
            ((e - e0) / e0).abs() < 5e-3,
            "{}: {e0} → {e}",
            integrator.name()
        );
    }
}

#[test]
fn multi_dof_state_errors_name_what_is_wrong() {
    let body = Body::new(1.0, DVec3::ZERO, DMat3::from_diagonal(DVec3::splat(0.1)));
    let mut world = World::new(DVec3::ZERO);
    let bad_quat = ArticulationSpec::new()
        .link(LinkSpec::new("ball", body, Joint::spherical()).q([0.0, 0.0, 0.0, 1.1]));
    let e = world.add_articulation(&bad_quat).unwrap_err().to_string();
    assert!(e.contains("\"ball\".q") && e.contains("norm"), "{e}");
    let short = ArticulationSpec::new()
        .link(LinkSpec::new("ball", body, Joint::spherical()).qd([0.0, 1.0]));
    let e = world.add_articulation(&short).unwrap_err().to_string();
    assert!(e.contains("\"ball\".qd") && e.contains("3 entries"), "{e}");
    let spring = ArticulationSpec::new()
        .link(LinkSpec::new("ball", body, Joint::spherical()).spring(1.0, 0.0));
    let e = world.add_articulation(&spring).unwrap_err().to_string();
    assert!(e.contains("\"ball\".spring"), "{e}");
    let leaf = ArticulationSpec::new().link(LinkSpec::new(
        "ghost",
        Body::new(0.0, DVec3::ZERO, DMat3::ZERO),
        Joint::free(),
    ));
    let e = world.add_articulation(&leaf).unwrap_err().to_string();
    assert!(
        e.contains("\"ghost\".mass") && e.contains("massless"),
        "{e}"
    );
    let id = world
        .add_articulation(&ArticulationSpec::new().link(LinkSpec::new(
            "ball",
            body,
            Joint::spherical(),
        )))
        .unwrap();
    assert_eq!((world.nq(id), world.nv(id)), (4, 3));
    assert_eq!(world.tau(id), [0.0; 3]);
    assert_eq!(world.dof_names(id), ["ball.wx", "ball.wy", "ball.wz"]);
    let e = world
        .set_q(id, &[0.0, 0.0, 0.5, 0.5])
        .unwrap_err()
        .to_string();
    assert!(e.contains("ball") && e.contains("norm"), "{e}");
    assert!(world.set_q(id, &[1.0, 0.0, 0.0]).is_err());
    // Normalised when within 1e-6 of unit.
    world.set_q(id, &[0.0, 0.0, 0.0, 1.0 + 1e-7]).unwrap();
    assert_eq!(world.q(id), [0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn a_singular_ball_joint_fails_the_step_naming_its_link() {
    // Two massless ball joints in a row above one body: the upper one's subtree
    // acts as a point mass at the lower joint, which has no inertia about the line
    // through both joints, so its D is singular.
    let ghost = Body::new(0.0, DVec3::ZERO, DMat3::ZERO);
    let ball = Body::new(1.0, DVec3::ZERO, DMat3::from_diagonal(DVec3::splat(0.1)));
    let spec = ArticulationSpec::new()
        .link(LinkSpec::new("upper", ghost, Joint::spherical()))
        .link(
            LinkSpec::new(
                "lower",
                ghost,
                Joint::spherical().at(DVec3::new(0.0, -0.5, 0.0), DVec3::ZERO),
            )
            .parent("upper"),
        )
        .link(
            LinkSpec::new(
                "bob",
                ball,
                Joint::spherical().at(DVec3::new(0.0, -0.5, 0.0), DVec3::ZERO),
            )
            .parent("lower"),
        );
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let id = world.add_articulation(&spec).unwrap();
    let e = world.step(1e-3).unwrap_err().to_string();
    assert!(e.contains("\"upper\"") && e.contains("qdd"), "{e}");
    assert_eq!(world.steps(), 0);
    assert_eq!(world.q(id)[..4], [0.0, 0.0, 0.0, 1.0]);
}
