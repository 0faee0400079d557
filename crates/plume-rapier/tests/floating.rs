//! Ball and free joints, joint forces on them and external forces: rapier's multibody
//! against plume.
//!
//! From one state the two engines must give the same q̈ (different algorithms — a dense
//! joint-space solve against the ABA — on the same system), so those checks are tight.
//! Along a trajectory they integrate differently, each with its own first-order map:
//! - plume (semi-implicit Euler) keeps a free joint's velocity in the child frame and
//!   moves it with the SE(3) exponential, `q ← q·exp(h·q̇)`; rapier keeps `[ṗ; ω]` in
//!   the parent-side joint frame and moves position and rotation separately,
//!   `p ← p + h·ṗ`, `R ← exp(h·ω)·R`. The rotations agree (`exp(h·Rω_c)·R =
//!   R·exp(h·ω_c)`); the positions differ by `½h²·ω × ṗ` a step.
//! - rapier treats the gyroscopic and Coriolis terms implicitly (`(M + h·K)·q̈ = f`),
//!   plume explicitly; so do their damping (rapier's own for uniform damping, implicit;
//!   plume's implicit too under semi-implicit Euler) and anisotropic ball-joint damping
//!   (a force pair here, explicit).
//!
//! Each is an O(h²) difference per step, so the trajectories separate at O(h): the
//! tests state that (the gap halves with h) rather than a tolerance wide enough to hide
//! it.

mod common;

use common::*;
use glam::{DMat3, DQuat, DVec3};
use plume_core::{ArticulationSpec, Body, Joint, JointKind, LinkSpec, World};
use plume_rapier::{compare_with, CompareOptions, RapierError, RapierWorld};
use plume_scene::Scene;

fn scene(name: &str) -> Scene {
    Scene::load(format!(
        "{}/../../scenes/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("shipped scene")
}

/// The tumbling box of `scenes/tumbling_box.toml` (0.4 × 0.3 × 0.1 m, 1 kg, spinning
/// at 5 rad/s about its intermediate axis y, nudged about x and z), here also
/// translating (a linear velocity in the box frame, which turns with it) and with its
/// centre of mass off the frame origin, so that the free joint's linear coordinates
/// (the origin, not the centre of mass) are exercised.
fn tumbling_box(com: DVec3) -> ArticulationSpec {
    let (a, b, c) = (0.4f64, 0.3f64, 0.1f64);
    let inertia =
        DMat3::from_diagonal(DVec3::new(b * b + c * c, a * a + c * c, a * a + b * b) / 12.0);
    ArticulationSpec::new().link(
        LinkSpec::new("box", Body::new(1.0, com, inertia), Joint::free())
            .qd([0.3, -0.2, 0.1, 0.01, 5.0, 0.01]),
    )
}

/// A free body thrown under gravity with an external force at a point off its centre
/// of mass and an external torque; a general inertia, its joint frame J rotated and
/// shifted, and a starting quaternion with w < 0.
fn thrown_body() -> ArticulationSpec {
    let body = Body::from_entries(
        2.5,
        DVec3::new(0.05, -0.02, 0.1),
        [0.04, 0.06, 0.05, 0.004, -0.003, 0.002],
    );
    let q = DQuat::from_scaled_axis(DVec3::new(0.3, -0.8, 2.9));
    assert!(q.w < 0.0 || -q.w < 0.0);
    let q = if q.w < 0.0 { q } else { -q };
    ArticulationSpec::new().link(
        LinkSpec::new(
            "body",
            body,
            Joint::free().at(DVec3::new(0.2, 1.0, -0.3), DVec3::new(0.4, -0.2, 0.9)),
        )
        .q([0.1, 0.2, 0.3, q.x, q.y, q.z, q.w])
        .qd([1.0, 2.0, -0.5, 0.7, -1.2, 2.1])
        .external(
            DVec3::new(3.0, 20.0, -4.0),
            DVec3::new(0.1, -0.3, 0.2),
            Some(DVec3::new(0.1, 0.15, -0.05)),
        ),
    )
}

/// A small ragdoll-like tree: a free pelvis, a ball-jointed torso and two
/// ball-jointed thighs with hinged shins, a welded foot. Uniform damping on the torso,
/// per-axis damping on one hip and on the pelvis's angular dofs (rapier damps those
/// through force pairs, the pelvis's uniform linear ones natively), joint forces on the
/// free root and on a hip, an external force on a shin. Gravity.
fn ragdoll_tree() -> ArticulationSpec {
    let rod = |m: f64, l: f64| {
        Body::new(
            m,
            DVec3::new(0.01, -l / 2.0, 0.02),
            DMat3::from_diagonal(DVec3::new(1.0, 0.1, 1.0) * (m * l * l / 12.0)),
        )
    };
    let quat = |v: DVec3| {
        let q = DQuat::from_scaled_axis(v);
        vec![q.x, q.y, q.z, q.w]
    };
    let pelvis = Body::from_entries(
        10.0,
        DVec3::new(0.02, 0.03, -0.01),
        [0.05, 0.1, 0.09, 0.002, 0.0, -0.001],
    );
    let mut pelvis_q = vec![0.0, 1.2, 0.1];
    pelvis_q.extend(quat(DVec3::new(0.2, 0.1, -0.3)));
    ArticulationSpec::new()
        .link(
            LinkSpec::new("pelvis", pelvis, Joint::free())
                .q(pelvis_q)
                .qd([0.8, 1.5, 0.0, 1.5, 0.8, 3.0])
                .tau([0.0, 5.0, 0.0, 0.2, 0.0, -0.1])
                .damping([0.3, 0.3, 0.3, 0.1, 0.2, 0.3]),
        )
        .link(
            LinkSpec::new(
                "torso",
                Body::new(
                    20.0,
                    DVec3::new(0.0, 0.25, 0.0),
                    DMat3::from_diagonal(DVec3::new(0.3, 0.2, 0.35)),
                ),
                Joint::spherical().at(DVec3::new(0.0, 0.1, 0.0), DVec3::ZERO),
            )
            .parent("pelvis")
            .q(quat(DVec3::new(0.1, 0.0, 0.2)))
            .qd([0.5, -0.3, 0.2])
            .damping(2.0),
        )
        .link(
            LinkSpec::new(
                "left_thigh",
                rod(7.0, 0.4),
                Joint::spherical().at(DVec3::new(0.1, -0.08, 0.0), DVec3::new(0.0, 0.0, 0.1)),
            )
            .parent("pelvis")
            .q(quat(DVec3::new(-0.4, 0.2, 0.1)))
            .qd([1.0, 0.0, -0.5])
            .damping([0.5, 1.0, 1.5])
            .tau([0.3, -0.2, 0.1]),
        )
        .link(
            LinkSpec::new(
                "left_shin",
                rod(3.5, 0.4),
                Joint::revolute(DVec3::X).at(DVec3::new(0.0, -0.42, 0.0), DVec3::ZERO),
            )
            .parent("left_thigh")
            .q(-0.3)
            .qd(0.5)
            .damping(0.3)
            .external(
                DVec3::new(0.0, 0.0, 8.0),
                DVec3::ZERO,
                Some(DVec3::new(0.0, -0.4, 0.0)),
            ),
        )
        .link(
            LinkSpec::new(
                "left_foot",
                rod(1.0, 0.1),
                Joint::fixed().at(DVec3::new(0.0, -0.42, 0.05), DVec3::new(0.2, 0.0, 0.0)),
            )
            .parent("left_shin"),
        )
        .link(
            LinkSpec::new(
                "right_thigh",
                rod(7.0, 0.4),
                Joint::spherical().at(DVec3::new(-0.1, -0.08, 0.0), DVec3::ZERO),
            )
            .parent("pelvis")
            .q(quat(DVec3::new(0.3, -0.1, 0.0)))
            .damping(1.0),
        )
        .link(
            LinkSpec::new(
                "right_shin",
                rod(3.5, 0.4),
                Joint::revolute(DVec3::X).at(DVec3::new(0.0, -0.42, 0.0), DVec3::ZERO),
            )
            .parent("right_thigh")
            .q(-0.2)
            .damping(0.3),
        )
}

fn plume_world(spec: &ArticulationSpec, g: DVec3) -> (World, plume_core::ArticulationId) {
    let mut w = World::new(g);
    let id = w.add_articulation(spec).unwrap();
    (w, id)
}

/// rapier's and plume's q̈ at the spec's initial state.
fn both_qdd(spec: &ArticulationSpec, g: DVec3) -> (Vec<f64>, Vec<f64>) {
    let (mut rw, rid) = RapierWorld::from_spec(spec, g, 1e-3).unwrap();
    rw.forward();
    let (mut pw, pid) = plume_world(spec, g);
    pw.forward().unwrap();
    (rw.qdd(rid), pw.qdd(pid))
}

/// The angle between two orientations given as `[qx, qy, qz, qw]` (sign-blind).
fn angle(a: &[f64], b: &[f64]) -> f64 {
    let q = |v: &[f64]| DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
    let d = q(a).conjugate() * q(b);
    2.0 * DVec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
}

/// The largest difference between two configurations of `model`: |Δq| for 1-dof
/// joints, the distance between positions and the angle between orientations for ball
/// and free joints (rad and m together, as `plume compare` reports them).
fn config_gap(model: &plume_core::ArticulationModel, a: &[f64], b: &[f64]) -> f64 {
    let mut gap = 0.0f64;
    for l in &model.links {
        let Some(i) = l.q_index else { continue };
        gap = gap.max(match l.joint.kind {
            JointKind::Free => {
                let p = |v: &[f64]| DVec3::new(v[i], v[i + 1], v[i + 2]);
                p(a).distance(p(b))
                    .max(angle(&a[i + 3..i + 7], &b[i + 3..i + 7]))
            }
            JointKind::Spherical => angle(&a[i..i + 4], &b[i..i + 4]),
            _ => (a[i] - b[i]).abs(),
        });
    }
    gap
}

#[test]
fn qdd_matches_pinocchio_on_the_floating_fixtures() {
    // Pinocchio's q̈ on 40 random floating trees (free roots, ball joints, massless
    // links, external forces), from the fixture's state and τ. What each side
    // contributes: Pinocchio's ABA is good to the fixture's tol_rel_hint (~1e-12); an
    // LU solve of M loses ~cond(M)·1e-16 (cond(M) ≤ 6.6e5 here); the probe step's
    // implicit velocity products add ~h·|q̇| with h = 1e-12 and |q̇| ≲ 3 (see
    // `RapierWorld::forward`). Measured worst 7.1e-12 (026.json); 1e-10 leaves 14×.
    let mut worst = (0.0f64, String::new());
    for (name, fx) in floating_fixtures() {
        let (mut w, id) = RapierWorld::from_spec(&fx.spec(), fx.gravity(), DT).unwrap();
        assert_eq!((w.nq(id), w.nv(id)), (fx.nq, fx.nv), "{name}");
        w.set_state(id, &fx.q, &fx.qd).unwrap();
        w.set_tau(id, &fx.tau).unwrap();
        let (q, qd) = (w.q(id), w.qd(id));
        w.forward();
        // The probe step puts every joint back exactly.
        assert_eq!(w.q(id), q, "{name}");
        assert_eq!(w.qd(id), qd, "{name}");
        let err = rel_err(&w.qdd(id), &fx.qdd);
        assert!(err <= 1e-10, "{name}: {err:e}");
        if err > worst.0 {
            worst = (err, format!("{name}, cond(M) = {:.1e}", fx.cond_m));
        }
    }
    println!(
        "worst relative q̈ difference rapier vs Pinocchio: {:e} ({})",
        worst.0, worst.1
    );
}

#[test]
fn qdd_matches_plume_on_the_floating_scenes() {
    // The hand-built scenes and the shipped ones, from their initial states: joint
    // forces on free and ball joints, uniform and per-axis damping, external forces,
    // centres of mass off the frame origins, a rotated joint frame. Undamped, both
    // land at round-off (measured ≤ 1.3e-12 on the ragdoll with its damping removed,
    // 3e-14 on the box). rapier's own damping enters the probe step implicitly, as
    // (M + h·c)·q̈, so it adds ~h·c/M: 1e-12·0.3/0.007 ≈ 4e-11 at the ragdoll's ankles.
    // Measured: 4.5e-11 (ragdoll.toml), 5.1e-11 (ragdoll tree); 2e-10 leaves 4×.
    let cases: Vec<(&str, ArticulationSpec, DVec3)> = vec![
        (
            "tumbling box",
            tumbling_box(DVec3::new(0.03, -0.02, 0.01)),
            DVec3::ZERO,
        ),
        ("thrown body", thrown_body(), G),
        ("ragdoll tree", ragdoll_tree(), G),
        (
            "scenes/ragdoll.toml",
            scene("ragdoll").spec,
            scene("ragdoll").gravity,
        ),
        (
            "scenes/tumbling_box.toml",
            scene("tumbling_box").spec,
            DVec3::ZERO,
        ),
    ];
    for (name, spec, g) in cases {
        let (r, p) = both_qdd(&spec, g);
        let err = rel_err(&r, &p);
        println!("{name}: relative q̈ difference {err:e}");
        assert!(err <= 2e-10, "{name}: {err:e}");
    }
}

#[test]
fn qdd_matches_plume_from_random_states_of_the_ragdoll() {
    // scenes/ragdoll.toml (16 bodies, 7 ball joints, a free pelvis) at random
    // orientations, velocities and joint forces. Same bound as above (the damping
    // term is the same size; measured worst 5.7e-11).
    let s = scene("ragdoll");
    let (mut pw, pid) = plume_world(&s.spec, s.gravity);
    let (mut rw, rid) = RapierWorld::from_spec(&s.spec, s.gravity, DT).unwrap();
    let model = pw.model(pid);
    let mut rng: u64 = 0x2545_F491_4F6C_DD1D;
    let mut uniform = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..20 {
        let mut q = vec![0.0; model.nq];
        for l in &model.links {
            let Some(i) = l.q_index else { continue };
            match l.joint.kind {
                JointKind::Revolute => q[i] = 2.0 * uniform(),
                kind => {
                    let o = if kind == JointKind::Free { 3 } else { 0 };
                    for k in 0..o {
                        q[i + k] = uniform();
                    }
                    let r =
                        DQuat::from_xyzw(uniform(), uniform(), uniform(), uniform()).normalize();
                    q[i + o..i + o + 4].copy_from_slice(&r.to_array());
                }
            }
        }
        let qd: Vec<f64> = (0..model.nv).map(|_| 3.0 * uniform()).collect();
        let tau: Vec<f64> = (0..model.nv).map(|_| 5.0 * uniform()).collect();
        pw.set_q(pid, &q).unwrap();
        pw.set_qd(pid, &qd).unwrap();
        pw.set_tau(pid, &tau).unwrap();
        pw.forward().unwrap();
        rw.set_state(rid, &q, &qd).unwrap();
        rw.set_tau(rid, &tau).unwrap();
        rw.forward();
        let err = rel_err(&rw.qdd(rid), &pw.qdd(pid));
        assert!(err <= 2e-10, "{err:e}");
    }
}

#[test]
fn the_first_step_velocity_change_tends_to_plumes_qdd() {
    // Integrator-independent in the limit: rapier's first step changes q̇ (in plume's
    // coordinates) by h·q̈ + O(h²) — its implicit terms and the frame its velocity
    // lives in turn with h — so (q̇₁ − q̇₀)/h − q̈_plume is linear in h: halving h
    // halves it.
    for (name, spec, g) in [
        ("thrown body", thrown_body(), G),
        ("ragdoll tree", ragdoll_tree(), G),
    ] {
        let (_, exact) = both_qdd(&spec, g);
        let gap = |h: f64| {
            let (mut w, id) = RapierWorld::from_spec(&spec, g, h).unwrap();
            let qd0 = w.qd(id);
            w.step();
            let mean: Vec<f64> = w
                .qd(id)
                .iter()
                .zip(&qd0)
                .map(|(a, b)| (a - b) / h)
                .collect();
            max_abs_diff(&mean, &exact)
        };
        let (d1, d2, d4) = (gap(1e-4), gap(5e-5), gap(2.5e-5));
        println!("{name}: |Δq̇/h − q̈| at h = 1e-4, 5e-5, 2.5e-5: {d1:e} {d2:e} {d4:e}");
        for r in [d1 / d2, d2 / d4] {
            assert!((r - 2.0).abs() < 0.1, "{name}: ratio {r} (want ≈ 2)");
        }
        // And rapier's own q̈ of that step, converted at the state it was computed
        // at, is plume's up to its implicit terms alone (the conversion is exact):
        // linear in h as well.
        let qdd_gap = |h: f64| {
            let (mut w, id) = RapierWorld::from_spec(&spec, g, h).unwrap();
            w.step();
            max_abs_diff(&w.qdd(id), &exact)
        };
        let (e1, e2) = (qdd_gap(1e-4), qdd_gap(5e-5));
        println!("{name}: |q̈_rapier(h) − q̈| at h = 1e-4, 5e-5: {e1:e} {e2:e}");
        assert!((e1 / e2 - 2.0).abs() < 0.1, "{name}: ratio {}", e1 / e2);
    }
}

#[test]
fn set_state_round_trips_plume_coordinates() {
    let spec = ragdoll_tree();
    let (pw, pid) = plume_world(&spec, G);
    let (rw, rid) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    assert_eq!((rw.nq(rid), rw.nv(rid)), (pw.nq(pid), pw.nv(pid)));
    assert_eq!(rw.dof(rid), pw.nv(pid));
    // Built at plume's initial state: q within a few ulp (the quaternions go through
    // rapier's exp of a rotation vector), q̇ to round-off of two rotations.
    assert!(max_abs_diff(&rw.q(rid), &pw.q(pid)) < 1e-15);
    assert!(max_abs_diff(&rw.qd(rid), &pw.qd(pid)) < 1e-14);
    // A quaternion with w < 0 keeps its sign (rapier's joint rotation is continuous
    // from there, as plume's is).
    let spec = thrown_body();
    let (pw, pid) = plume_world(&spec, G);
    let (rw, rid) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    assert!(rw.q(rid)[6] < 0.0);
    assert!(max_abs_diff(&rw.q(rid), &pw.q(pid)) < 1e-15);
    // The link poses are plume's.
    for (a, b) in rw.link_poses(rid).iter().zip(pw.link_poses(pid)) {
        assert!((a.translation - b.translation).length() < 1e-14);
        assert!((a.rotation - b.rotation)
            .to_cols_array()
            .iter()
            .all(|x| x.abs() < 1e-14));
    }
}

#[test]
fn states_of_the_wrong_shape_are_typed_errors() {
    let (mut w, id) = RapierWorld::from_spec(&thrown_body(), G, DT).unwrap();
    let q = w.q(id);
    let qd = w.qd(id);
    assert_eq!((q.len(), qd.len()), (7, 6));
    assert_eq!(
        w.set_state(id, &q[..6], &qd),
        Err(RapierError::Length {
            quantity: "q",
            expected: 7,
            got: 6
        })
    );
    assert_eq!(
        w.set_tau(id, &q),
        Err(RapierError::Length {
            quantity: "tau",
            expected: 6,
            got: 7
        })
    );
    let mut bad = q.clone();
    bad[6] *= 1.1;
    let err = w.set_state(id, &bad, &qd).unwrap_err();
    assert!(
        matches!(err, RapierError::NotUnit { ref link, .. } if link == "body"),
        "{err}"
    );
    // Within plume's 1e-6 it is normalised.
    let mut near = q.clone();
    near[3..7].iter_mut().for_each(|x| *x *= 1.0 + 5e-7);
    w.set_state(id, &near, &qd).unwrap();
    assert!(max_abs_diff(&w.q(id), &q) < 1e-15);
}

/// One run of both engines at step h for `duration`: the largest configuration gap
/// over the run, and each engine's state and momentum at the end.
struct Run {
    gap: f64,
    plume_energy: Vec<f64>,
    rapier_energy: Vec<f64>,
    plume_momentum: Vec<(DVec3, DVec3)>,
    rapier_momentum: Vec<(DVec3, DVec3)>,
}

fn run(spec: &ArticulationSpec, g: DVec3, h: f64, duration: f64) -> Run {
    let (mut pw, pid) = plume_world(spec, g);
    let (mut rw, rid) = RapierWorld::from_spec(spec, g, h).unwrap();
    let model = pw.model(pid);
    let mut out = Run {
        gap: 0.0,
        plume_energy: vec![pw.energy(pid).total()],
        rapier_energy: vec![rw.energy(rid).total()],
        plume_momentum: vec![pw.momentum(pid)],
        rapier_momentum: vec![rw.momentum(rid)],
    };
    for _ in 0..(duration / h).round() as usize {
        pw.step(h).unwrap();
        rw.step();
        out.gap = out.gap.max(config_gap(&model, &pw.q(pid), &rw.q(rid)));
        out.plume_energy.push(pw.energy(pid).total());
        out.rapier_energy.push(rw.energy(rid).total());
        out.plume_momentum.push(pw.momentum(pid));
        out.rapier_momentum.push(rw.momentum(rid));
    }
    out
}

fn drift(e: &[f64]) -> f64 {
    e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max)
}

fn momentum_drift(m: &[(DVec3, DVec3)]) -> (f64, f64) {
    m.iter().fold((0.0f64, 0.0f64), |(a, b), (p, l)| {
        (a.max((*p - m[0].0).length()), b.max((*l - m[0].1).length()))
    })
}

#[test]
fn the_tumbling_box_tracks_plume_at_first_order() {
    // No gravity, no forces: energy and momentum are invariants of the motion, so
    // every change is the integrators'. 1 s at h = 1e-4 (and 2e-4): 5 rad of spin,
    // the flip (period ~ 3 s) under way.
    let spec = tumbling_box(DVec3::new(0.03, -0.02, 0.01));
    let a = run(&spec, DVec3::ZERO, 2e-4, 1.0);
    let b = run(&spec, DVec3::ZERO, 1e-4, 1.0);
    let (pe, re) = (drift(&b.plume_energy), drift(&b.rapier_energy));
    let (pp, pl) = momentum_drift(&b.plume_momentum);
    let (rp, rl) = momentum_drift(&b.rapier_momentum);
    println!(
        "tumbling box over 1 s: max gap h = 2e-4 {:e}, h = 1e-4 {:e}; energy drift plume {pe:e} \
         rapier {re:e} J; |ΔP| plume {pp:e} rapier {rp:e}; |ΔL| plume {pl:e} rapier {rl:e}",
        a.gap, b.gap
    );
    // The gap is first order (ratio 2.00 measured) and 2.0e-4 (rad, m) at h = 1e-4.
    assert!((a.gap / b.gap - 2.0).abs() < 0.2, "ratio {}", a.gap / b.gap);
    assert!(b.gap < 4e-4, "{:e}", b.gap);
    // Each engine's own drift of the invariants at h = 1e-4, with 2× headroom over the
    // measured values (E₀ = 0.25 J; |P| = 0.37 kg·m/s; |L| = 0.07 kg·m²/s):
    // energy plume 1.6e-4, rapier 2.6e-5 J — plume's explicit gyroscopic terms gain
    // energy, rapier's implicit ones and its guard hold it closer; |ΔP| plume 4.4e-4,
    // rapier 7.9e-5 (plume's linear velocity turns with the body frame between steps);
    // |ΔL| plume 6.7e-5, rapier 1.7e-5.
    assert!(pe < 3.2e-4 && re < 5.2e-5, "energy {pe:e} {re:e}");
    assert!(pp < 8.8e-4 && rp < 1.6e-4, "linear momentum {pp:e} {rp:e}");
    assert!(pl < 1.4e-4 && rl < 3.4e-5, "angular momentum {pl:e} {rl:e}");
    // And they are first order too: at 2h each is about twice as large.
    for (name, x, y) in [
        ("plume energy", drift(&a.plume_energy), pe),
        ("rapier energy", drift(&a.rapier_energy), re),
        ("plume |ΔP|", momentum_drift(&a.plume_momentum).0, pp),
        ("plume |ΔL|", momentum_drift(&a.plume_momentum).1, pl),
    ] {
        assert!((x / y - 2.0).abs() < 0.3, "{name}: ratio {}", x / y);
    }
}

#[test]
fn a_thrown_body_tracks_plume_at_first_order_and_its_momentum_follows_the_forces() {
    let spec = thrown_body();
    let a = run(&spec, G, 2e-4, 0.5);
    let b = run(&spec, G, 1e-4, 0.5);
    println!(
        "thrown body over 0.5 s: max gap h = 2e-4 {:e}, h = 1e-4 {:e}",
        a.gap, b.gap
    );
    assert!((a.gap / b.gap - 2.0).abs() < 0.2, "ratio {}", a.gap / b.gap);
    // dP/dt = m·g + F exactly: the external force is constant in the world and
    // gravity acts on the centre of mass. Neither engine keeps that exactly: plume's
    // linear velocity lives in the turning body frame, rapier's is the origin's, and
    // the centre of mass's follows from it through the rotation. Both are first-order
    // errors: halving h halves them.
    let link = &spec.links[0];
    let want = (link.body.mass * G + link.external.unwrap().force) * 0.5;
    let off = |m: &[(DVec3, DVec3)]| {
        let got = m.last().unwrap().0 - m[0].0;
        (got - want).length() / want.length()
    };
    for (engine, ea, eb) in [
        ("plume", off(&a.plume_momentum), off(&b.plume_momentum)),
        ("rapier", off(&a.rapier_momentum), off(&b.rapier_momentum)),
    ] {
        println!("{engine}: ΔP over 0.5 s off by {ea:e} (h = 2e-4), {eb:e} (h = 1e-4) relative");
        assert!((ea / eb - 2.0).abs() < 0.2, "{engine}: ratio {}", ea / eb);
    }
}

#[test]
fn the_ragdoll_tree_tracks_plume_at_first_order() {
    let spec = ragdoll_tree();
    let a = run(&spec, G, 2e-4, 0.5);
    let b = run(&spec, G, 1e-4, 0.5);
    println!(
        "ragdoll tree over 0.5 s: max gap h = 2e-4 {:e}, h = 1e-4 {:e}",
        a.gap, b.gap
    );
    // First order (ratio 2.00 measured); 3.7e-4 rad at h = 1e-4.
    assert!((a.gap / b.gap - 2.0).abs() < 0.2, "ratio {}", a.gap / b.gap);
    assert!(b.gap < 7.5e-4, "{:e}", b.gap);
    // The energies (damped, driven by τ and the external force) follow the same curve
    // up to the same first-order difference.
    let de = |r: &Run| {
        r.plume_energy
            .iter()
            .zip(&r.rapier_energy)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let (da, db) = (de(&a), de(&b));
    println!("ragdoll tree: max |E_plume − E_rapier| {da:e} J (h = 2e-4), {db:e} J (h = 1e-4)");
    assert!((da / db - 2.0).abs() < 0.2, "ratio {}", da / db);
}

#[test]
fn compare_runs_the_floating_scenes() {
    for name in ["ragdoll", "tumbling_box"] {
        let s = scene(name);
        let options = CompareOptions {
            integrator: s.integrator,
            record_poses: false,
            ..Default::default()
        };
        let c = compare_with(&s.spec, s.gravity, s.dt, 0.2, &options).unwrap();
        println!("{c}");
        let (pw, pid) = plume_world(&s.spec, s.gravity);
        assert_eq!(c.dof, pw.nv(pid));
        assert_eq!(c.joint_names.len(), c.joint_units.len());
        // plume's RK4 (the scenes' integrator) against rapier's first-order map at the
        // scenes' h = 1 ms: measured 9.7e-4 m (ragdoll pelvis) and 3.0e-6 rad (box)
        // after 0.2 s.
        let last = c.rows.last().unwrap();
        assert!(
            last.max_dq.is_finite() && last.max_dq < 2e-3,
            "{name}: {}",
            last.max_dq
        );
        for run in [&c.plume, &c.rapier] {
            assert!(run.stopped.is_none(), "{name}");
            assert_eq!(run.samples[0].q.len(), pw.nq(pid));
            assert_eq!(run.samples[0].qd.len(), pw.nv(pid));
        }
        let rotation = format!("{}.rotation", s.spec.links[0].name);
        assert!(c.joint_names.contains(&rotation), "{:?}", c.joint_names);
    }
}
