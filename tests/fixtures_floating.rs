//! Free and spherical joints, massless links and external forces against Pinocchio.
//!
//! `tests/fixtures/aba_floating/*.json` (copied unchanged from the project's shared
//! reference fixtures; format in `tests/fixtures/README.md`): Pinocchio 4.1's `aba` on
//! 40 random trees, most with a free root, with spherical, revolute and prismatic
//! joints below, some massless links and some external forces, and the end state of
//! a Pinocchio-driven semi-implicit Euler run (`v += dt·aba`, `q = integrate(q, dt·v)`).

mod common;

use common::{rel_err, External, FloatingScene};
use plume::{ArticulationId, ArticulationSpec, World};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    scene: FloatingScene,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    external: Vec<External>,
    qdd: Vec<f64>,
    tol_rel_hint: f64,
    nq: usize,
    nv: usize,
    traj: Traj,
}

#[derive(Deserialize)]
struct Traj {
    dt: f64,
    steps: usize,
    q_end: Vec<f64>,
    qd_end: Vec<f64>,
}

impl Fixture {
    fn spec(&self) -> ArticulationSpec {
        self.scene.spec(&self.external)
    }

    fn world(&self) -> (World, ArticulationId) {
        let mut world = World::new(self.scene.gravity.into());
        let id = world
            .add_articulation(&self.spec())
            .expect("fixture scenes are valid");
        world.set_q(id, &self.q).unwrap();
        world.set_qd(id, &self.qd).unwrap();
        world.set_tau(id, &self.tau).unwrap();
        (world, id)
    }
}

fn fixtures() -> Vec<(String, Fixture)> {
    let dir = common::fixture_dir().join("aba_floating");
    let mut out: Vec<(String, Fixture)> = std::fs::read_dir(&dir)
        .expect("fixtures present")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                common::read_json(&p),
            )
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(out.len(), 40, "every floating fixture is read");
    out
}

#[test]
fn aba_matches_pinocchio_on_floating_trees() {
    let mut worst = (0.0f64, String::new());
    for (name, fx) in fixtures() {
        let (mut world, id) = fx.world();
        assert_eq!((world.nq(id), world.nv(id)), (fx.nq, fx.nv), "{name}");
        world.forward().unwrap();
        let err = rel_err(&world.qdd(id), &fx.qdd);
        // The fixture's own bound (1e-12 for these well-conditioned trees, looser
        // where M is badly conditioned).
        assert!(
            err <= fx.tol_rel_hint,
            "{name}: relative error {err:e} > {:e}",
            fx.tol_rel_hint
        );
        if err > worst.0 {
            worst = (err, name);
        }
    }
    println!(
        "worst relative q̈ error vs Pinocchio: {:e} ({})",
        worst.0, worst.1
    );
}

#[test]
fn dense_reference_matches_pinocchio_on_floating_trees() {
    // CRBA + RNEA (multi-dof columns, external forces through RNEA) solved densely: a
    // route that shares nothing with the passes but the joint models. The dense
    // solve loses a digit or two with cond(M), hence 100× the hint.
    for (name, fx) in fixtures() {
        let (world, id) = fx.world();
        let model = world.model(id);
        let qdd = plume::reference::forward_dynamics_crba(
            &model,
            world.gravity(),
            &fx.q,
            &fx.qd,
            &fx.tau,
        );
        let err = rel_err(&qdd, &fx.qdd);
        assert!(err <= 100.0 * fx.tol_rel_hint, "{name}: {err:e}");
    }
}

#[test]
fn semi_implicit_euler_reproduces_pinocchio_driven_runs() {
    // Perturbing q̈ by 1e-15 each step moves the end state by < 1e-11 on all files
    // but 014 (~2.5e-8): the fixture README's bound max(1e-9, 1e3·tol_rel_hint).
    for (name, fx) in fixtures() {
        let (mut world, id) = fx.world();
        for _ in 0..fx.traj.steps {
            world.step(fx.traj.dt).unwrap();
        }
        let tol = (1e3 * fx.tol_rel_hint).max(1e-9);
        let q = world.q(id);
        let model = world.model(id);
        // A quaternion and its negative are the same rotation.
        let mut q_ref = fx.traj.q_end.clone();
        for l in model.links.iter().filter(|l| l.joint.kind.is_multi()) {
            let r = l.q_range();
            let quat = r.end - 4..r.end;
            let dot: f64 = quat.clone().map(|k| q[k] * q_ref[k]).sum();
            if dot < 0.0 {
                quat.for_each(|k| q_ref[k] = -q_ref[k]);
            }
            let norm: f64 = (r.end - 4..r.end).map(|k| q[k] * q[k]).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() < 1e-12, "{name}: |quaternion| = {norm}");
        }
        let scale = |v: &[f64]| v.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let dq = q
            .iter()
            .zip(&q_ref)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale(&q_ref);
        let qd = world.qd(id);
        let dqd = qd
            .iter()
            .zip(&fx.traj.qd_end)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale(&fx.traj.qd_end);
        assert!(
            dq <= tol && dqd <= tol,
            "{name}: q off by {dq:e}, q̇ by {dqd:e} (tol {tol:e})"
        );
    }
}
