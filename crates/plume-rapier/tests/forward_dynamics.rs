//! q̈ from one identical state: rapier's multibody against plume's ABA.
//!
//! The two are different algorithms — rapier assembles the dense joint-space mass
//! matrix from body Jacobians and LU-solves it, plume runs the O(n) articulated body
//! algorithm — so agreement here checks the whole translation (frames, axes, mass
//! properties, gravity, joint forces) rather than one formula twice.

mod common;

use common::*;
use glam::DVec3;
use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, World};
use plume_rapier::RapierWorld;

/// rapier's continuous-time q̈ at the fixture state.
fn rapier_qdd(fx: &AbaFixture) -> Vec<f64> {
    let (mut w, id) =
        RapierWorld::from_spec(&fx.scene.spec(), fx.scene.gravity.into(), DT).unwrap();
    w.set_state(id, &fx.q, &fx.qd).unwrap();
    w.set_tau(id, &fx.tau).unwrap();
    w.forward();
    // The probe step restores the state exactly.
    assert_eq!(w.q(id), fx.q);
    assert_eq!(w.qd(id), fx.qd);
    w.qdd(id)
}

fn plume_qdd_at(fx: &AbaFixture) -> Vec<f64> {
    let mut w = World::new(fx.scene.gravity.into());
    let id = w.add_articulation(&fx.scene.spec()).unwrap();
    w.set_q(id, &fx.q).unwrap();
    w.set_qd(id, &fx.qd).unwrap();
    w.set_tau(id, &fx.tau).unwrap();
    w.forward().unwrap();
    w.qdd(id)
}

#[test]
fn qdd_agrees_with_plume_to_1e_6_on_every_fixture() {
    // The bound: ≤ 1e-6 relative in f64. What each side contributes: plume's
    // ABA lands within 1e-10 of the extended-precision reference on these files; an LU
    // solve of M loses ~cond(M)·1e-16 (cond(M) ≤ 6e6 here, so ≤ 1e-9); the probe step
    // adds < 1e-10 (see `RapierWorld::forward`). 1e-6 leaves three orders of headroom.
    let mut worst = (0.0f64, String::new());
    for (name, fx) in aba_fixtures() {
        let r = rapier_qdd(&fx);
        let p = plume_qdd_at(&fx);
        let err = rel_err(&r, &p);
        let err_ref = rel_err(&r, &fx.qdd_longdouble);
        assert!(
            err <= 1e-6,
            "{name}: rapier vs plume q̈ relative error {err:e}"
        );
        assert!(err_ref <= 1e-6, "{name}: rapier vs reference {err_ref:e}");
        if err > worst.0 {
            worst = (err, format!("{name}, cond(M) = {:.1e}", fx.cond_m));
        }
    }
    println!(
        "worst relative q̈ difference rapier vs plume: {:e} ({})",
        worst.0, worst.1
    );
}

#[test]
fn qdd_agrees_on_the_thesis_pendulums() {
    for (n, q0) in [(1, DEG45), (2, DEG45), (2, DEG135)] {
        let spec = thesis_pendulum(n, q0);
        let spec = ArticulationSpec {
            links: spec
                .links
                .into_iter()
                .enumerate()
                .map(|(i, l)| l.qd(0.3 * i as f64 - 0.7))
                .collect(),
        };
        let (mut w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
        w.forward();
        let err = rel_err(&w.qdd(id), &plume_qdd(&spec, G));
        // Well conditioned (cond(M) < 50): both land at round-off, ~1e-15.
        assert!(err <= 1e-12, "{n} links at {q0}: {err:e}");
    }
}

#[test]
fn fixed_joints_weld_a_link_onto_its_parent() {
    // A tree with welded links between moving ones, at an odd angle: the welded links'
    // masses must reach the moving joints through the fixed joints' placements.
    let body = |m: f64| {
        Body::from_entries(
            m,
            DVec3::new(0.1, -0.3, 0.05),
            [0.02, 0.01, 0.015, 0.001, 0.0, -0.002],
        )
    };
    let spec = ArticulationSpec::new()
        .link(
            LinkSpec::new("a", body(1.0), Joint::revolute(DVec3::new(0.0, 0.3, 1.0)))
                .q(0.4)
                .qd(1.0),
        )
        .link(
            LinkSpec::new(
                "weld",
                body(2.0),
                Joint::fixed().at(DVec3::new(0.0, -0.6, 0.1), DVec3::new(0.3, 0.0, 0.7)),
            )
            .parent("a"),
        )
        .link(
            LinkSpec::new(
                "b",
                body(0.5),
                Joint::prismatic(DVec3::X).at(DVec3::new(0.2, -0.4, 0.0), DVec3::ZERO),
            )
            .parent("weld")
            .q(0.1)
            .qd(-0.5)
            .tau(0.7),
        )
        .link(
            LinkSpec::new(
                "tip",
                body(0.3),
                Joint::fixed().at(DVec3::new(0.0, -0.2, 0.0), DVec3::ZERO),
            )
            .parent("b"),
        )
        .link(
            LinkSpec::new(
                "c",
                body(0.7),
                Joint::revolute(DVec3::Y).at(DVec3::new(0.0, 0.0, 0.3), DVec3::new(0.0, 0.5, 0.0)),
            )
            .parent("a")
            .q(-0.3)
            .qd(2.0)
            .tau(-0.4),
        );
    let (mut w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    assert_eq!(w.dof(id), 3);
    w.forward();
    let err = rel_err(&w.qdd(id), &plume_qdd(&spec, G));
    // Round-off of two O(1)-conditioned solves.
    assert!(err <= 1e-12, "{err:e}");
    // The welded links sit where plume puts them.
    let mut pw = World::new(G);
    let pid = pw.add_articulation(&spec).unwrap();
    for (a, b) in w.link_poses(id).iter().zip(pw.link_poses(pid)) {
        assert!((a.translation - b.translation).length() < 1e-12);
        assert!((a.rotation - b.rotation)
            .to_cols_array()
            .iter()
            .all(|x| x.abs() < 1e-12));
    }
}

#[test]
fn at_a_real_step_rapier_qdd_carries_its_implicit_terms() {
    // Expected difference, not a loosened bound: inside a step of h, rapier solves
    // (M + h·K) q̈ = f, with K the velocity derivative of its Coriolis and gyroscopic
    // terms (no damping here). So its q̈ differs from the continuous q̈ by
    // −h·M⁻¹K q̈ + O(h²): linear in h. Halving h must halve the difference.
    let spec = thesis_pendulum(2, DEG45);
    let spec = ArticulationSpec {
        links: spec
            .links
            .into_iter()
            .zip([(DEG45, 1.0), (0.5, -1.5)])
            .map(|(l, (q, qd))| l.q(q).qd(qd))
            .collect(),
    };
    let exact = plume_qdd(&spec, G);
    let diff_at = |h: f64| {
        let (mut w, id) = RapierWorld::from_spec(&spec, G, h).unwrap();
        w.step();
        max_abs_diff(&w.qdd(id), &exact)
    };
    let (d1, d2, d4) = (diff_at(DT), diff_at(DT / 2.0), diff_at(DT / 4.0));
    println!("|q̈_rapier(h) − q̈| at h, h/2, h/4: {d1:e} {d2:e} {d4:e}");
    // At h = 1/60 and |q̇| ≈ 1.5 rad/s the implicit term is ~1 % of |q̈| ≈ 10 rad/s².
    assert!(
        d1 > 1e-2,
        "the implicit term is visible at h = 1/60: {d1:e}"
    );
    // Linear in h: ratios 2 up to the O(h²) remainder (a few percent at these h).
    for r in [d1 / d2, d2 / d4] {
        assert!((r - 2.0).abs() < 0.1, "ratio {r} (want ≈ 2)");
    }
}

#[test]
fn for_one_revolute_joint_the_implicit_terms_vanish() {
    // The other side of the same statement: for a single joint turning about a fixed
    // axis, K = 0 — the gyroscopic torque ω×Iω and its derivative have no component
    // along the axis, and the centripetal acceleration is radial, orthogonal to the
    // Jacobian. So rapier's in-step q̈ is the continuous one, to round-off.
    let body = Body::from_entries(
        0.8,
        DVec3::new(0.1, -0.5, 0.2),
        [0.05, 0.02, 0.04, 0.01, -0.005, 0.003],
    );
    let spec = ArticulationSpec::new().link(
        LinkSpec::new(
            "bob",
            body,
            Joint::revolute(DVec3::new(0.3, 0.2, 1.0)).at(DVec3::X, DVec3::new(0.2, 0.1, 0.0)),
        )
        .q(0.7)
        .qd(3.0),
    );
    let (mut w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    w.step();
    let err = rel_err(&w.qdd(id), &plume_qdd(&spec, G));
    // Round-off of two O(1)-conditioned evaluations.
    assert!(err <= 1e-13, "{err:e}");
}

#[test]
fn springs_armature_and_damping_agree_from_one_state() {
    // rapier's joint springs, armature and damping are native multibody terms; from one
    // state (no step to make them implicit) they are plume's −k(q − rest), M + diag(a)
    // and −c·q̇.
    let mut spec = chain(5);
    for (i, l) in spec.links.iter_mut().enumerate() {
        let f = 1.0 + i as f64;
        *l = l
            .clone()
            .qd(0.4 * f - 1.0)
            .spring(3.0 * f, 0.2)
            .armature(0.01 * f)
            .damping(0.05 * f);
    }
    spec.links[2].joint.kind = plume_core::JointKind::Prismatic;
    let (mut w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    w.forward();
    let err = rel_err(&w.qdd(id), &plume_qdd(&spec, G));
    // The probe step treats damping (and the spring's −k·h·q̇ part) implicitly too:
    // h·c / M with h = 1e-12, c ≤ 0.25 and joint inertias down to ~0.02 kg·m² on the
    // tip links is ~1e-11 relative (measured 1.3e-11); round-off is far below that.
    assert!(err <= 1e-10, "{err:e}");
}
