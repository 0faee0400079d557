//! The Newton matrices an implicit step keeps for the next: they save formations,
//! never change the root by more than the Newton tolerance, and leave no trace after a
//! failed step or a write of the state or the model.

use crate::{ArticulationId, ArticulationSpec, Body, Integrator, Joint, LinkSpec, World};
use crate::{Limits, StepError};
use glam::{DMat3, DVec3};

/// A damped chain of `n` revolute links released from a bent pose.
fn chain(n: usize) -> ArticulationSpec {
    let mut spec = ArticulationSpec::new();
    for i in 0..n {
        let body = Body::new(
            0.5,
            DVec3::new(0.0, -0.1, 0.0),
            DMat3::from_diagonal(DVec3::new(2e-3, 1e-3, 2e-3)),
        );
        let axis = if i % 3 == 1 { DVec3::X } else { DVec3::Z };
        let at = DVec3::new(0.0, if i == 0 { 0.0 } else { -0.2 }, 0.0);
        let mut link = LinkSpec::new(
            format!("l{i}"),
            body,
            Joint::revolute(axis).at(at, DVec3::ZERO),
        )
        .q(0.4 - 0.05 * i as f64)
        .damping(0.01);
        if i > 0 {
            link = link.parent(format!("l{}", i - 1));
        }
        spec = spec.link(link);
    }
    spec
}

const DT: f64 = 1.0 / 240.0;

fn world(n: usize, integrator: Integrator) -> (World, ArticulationId) {
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    world.set_integrator(integrator);
    let id = world.add_articulation(&chain(n)).unwrap();
    (world, id)
}

/// Below and above the size from which the one-stage schemes take the analytical
/// Jacobian (differences below), and Gauss–Legendre (always analytical).
const CASES: [(usize, Integrator); 4] = [
    (4, Integrator::ImplicitMidpoint),
    (12, Integrator::ImplicitMidpoint),
    (12, Integrator::ImplicitEuler),
    (12, Integrator::Gauss4),
];

#[test]
fn kept_matrices_save_formations_and_keep_the_root() {
    for (n, integrator) in CASES {
        let (mut kept, id) = world(n, integrator);
        let (mut fresh, fid) = world(n, integrator);
        for _ in 0..40 {
            kept.step(DT).unwrap();
            // Writing the state back forgets the matrices: every step forms its own.
            fresh.set_q(fid, &fresh.q(fid)).unwrap();
            fresh.step(DT).unwrap();
        }
        let (a, b) = (kept.newton_forms(), fresh.newton_forms());
        println!("{n} links, {integrator:?}: {a} formations kept, {b} fresh");
        assert!(b >= 40, "{integrator:?}: every fresh step forms ({b})");
        assert!(
            a <= 10,
            "{integrator:?}: kept matrices start most steps ({a})"
        );
        // Both end each step on the root to TOL·(1 + |V|) ≈ 1e-12 in the update; over
        // 40 steps of a non-chaotic swing that stays well below 1e-9.
        let dq = kept
            .q(id)
            .iter()
            .zip(fresh.q(fid))
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        println!("  max |Δq| between them {dq:.1e}");
        assert!(dq <= 1e-9, "{integrator:?}: {dq:e}");
    }
}

#[test]
fn a_reset_repeats_the_rollout_to_the_bit() {
    for (n, integrator) in CASES {
        let (mut w, id) = world(n, integrator);
        let (q0, qd0) = (w.q(id), w.qd(id));
        let rollout = |w: &mut World| {
            let mut out = Vec::new();
            for k in 0..30 {
                w.set_tau(id, &vec![0.1 * (k as f64).sin(); n]).unwrap();
                w.step(DT).unwrap();
                out.push((w.q(id), w.qd(id)));
            }
            out
        };
        let first = rollout(&mut w);
        let forms = w.newton_forms();
        // τ written every step keeps the matrices.
        assert!(forms <= 10, "{integrator:?}: τ writes keep them ({forms})");
        w.set_q(id, &q0).unwrap();
        w.set_qd(id, &qd0).unwrap();
        assert_eq!(rollout(&mut w), first, "{n} links, {integrator:?}");
        assert!(
            w.newton_forms() > forms,
            "the reset's first step forms anew"
        );
    }
}

#[test]
fn gravity_and_integrator_writes_forget_the_matrices() {
    for (n, integrator) in CASES {
        let (mut w, id) = world(n, integrator);
        for _ in 0..10 {
            w.step(DT).unwrap();
        }
        // A twin just built in w's state takes the step w takes after the write.
        let twin = |w: &World, g: DVec3| {
            let (mut t, tid) = world(n, integrator);
            t.set_gravity(g);
            t.set_q(tid, &w.q(id)).unwrap();
            t.set_qd(tid, &w.qd(id)).unwrap();
            t.step(DT).unwrap();
            (t.q(tid), t.qd(tid))
        };
        let g = DVec3::new(0.5, -9.0, 0.0);
        let expected = twin(&w, g);
        w.set_gravity(g);
        w.step(DT).unwrap();
        assert_eq!((w.q(id), w.qd(id)), expected, "set_gravity, {integrator:?}");
        let expected = twin(&w, g);
        w.set_integrator(integrator);
        w.step(DT).unwrap();
        assert_eq!(
            (w.q(id), w.qd(id)),
            expected,
            "set_integrator, {integrator:?}"
        );
    }
}

#[test]
fn a_failed_step_that_formed_new_matrices_leaves_the_kept_ones() {
    // The failing step takes another h, so it forms its own matrices over the kept
    // ones; after it the world must go on as a twin that never tried it.
    for (n, integrator) in CASES {
        let (mut w, id) = world(n, integrator);
        let (mut twin, tid) = world(n, integrator);
        for _ in 0..10 {
            w.step(DT).unwrap();
            twin.step(DT).unwrap();
        }
        let before = w.newton_forms();
        w.set_limits(Limits {
            max_qd: 1e-6,
            ..Limits::default()
        });
        let err = w.step(0.5 * DT).unwrap_err();
        assert!(matches!(err, StepError::LimitExceeded { .. }), "{err}");
        assert!(w.newton_forms() > before, "the failed step formed matrices");
        w.set_limits(Limits::default());
        for _ in 0..5 {
            w.step(DT).unwrap();
            twin.step(DT).unwrap();
            assert_eq!(
                (w.q(id), w.qd(id)),
                (twin.q(tid), twin.qd(tid)),
                "{integrator:?}"
            );
        }
    }
}
