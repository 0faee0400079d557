//! plume's q̈ against independent engines on the Pinocchio fixtures.
//!
//! `tests/fixtures/aba/*.json` were computed with Pinocchio 4.1 (C++ ABA, float64),
//! cross-checked with MuJoCo 4.0 and a CRBA solve, and carry `qdd_longdouble`, an
//! independent extended-precision ABA (copied from the project's shared reference
//! fixtures; format in `tests/fixtures/README.md`). Each file's `tol_rel_hint` is the
//! bound the fixture authors give: 1e-10 for random scenes, looser only where M is
//! badly conditioned.

mod common;

use common::{rel_err, Scene};
use serde::Deserialize;

#[derive(Deserialize)]
struct AbaFixture {
    scene: Scene,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    qdd_longdouble: Vec<f64>,
    tol_rel_hint: f64,
    energy: FixtureEnergy,
}

#[derive(Deserialize)]
struct FixtureEnergy {
    kinetic: f64,
    potential: f64,
}

fn fixtures() -> Vec<(String, AbaFixture)> {
    common::read_aba_fixtures()
}

#[test]
fn aba_matches_extended_precision_reference_on_every_fixture() {
    let mut worst = (0.0f64, String::new());
    let mut worst_random = 0.0f64;
    for (name, fx) in fixtures() {
        let (mut world, id) = fx.scene.world();
        world.set_q(id, &fx.q).unwrap();
        world.set_qd(id, &fx.qd).unwrap();
        world.set_tau(id, &fx.tau).unwrap();
        world.forward().unwrap();
        let err = rel_err(&world.qdd(id), &fx.qdd_longdouble);
        assert!(
            err <= fx.tol_rel_hint,
            "{name}: relative error {err:e} > {:e}",
            fx.tol_rel_hint
        );
        if !name.starts_with('x') {
            worst_random = worst_random.max(err);
        }
        if err > worst.0 {
            worst = (err, name);
        }
    }
    println!(
        "worst relative q̈ error vs qdd_longdouble: {:e} ({}); over the random chains and trees: {worst_random:e}",
        worst.0, worst.1
    );
}

#[test]
fn dense_crba_solve_matches_the_fixtures_too() {
    // The reference route (CRBA + RNEA + Cholesky) loses accuracy with cond(M); the
    // fixtures' own CRBA solve stays within 1e-10 relative on all but the badly
    // conditioned file, where the hint is looser.
    for (name, fx) in fixtures() {
        let (world, id) = fx.scene.world();
        let model = world.model(id);
        let qdd = plume::reference::forward_dynamics_crba(
            &model,
            world.gravity(),
            &fx.q,
            &fx.qd,
            &fx.tau,
        );
        let err = rel_err(&qdd, &fx.qdd_longdouble);
        assert!(
            err <= 10.0 * fx.tol_rel_hint,
            "{name}: CRBA relative error {err:e}"
        );
    }
}

#[test]
fn energy_matches_the_fixtures() {
    // Energies are sums of O(1e4) terms in f64: 1e-12 relative is round-off plus margin.
    for (name, fx) in fixtures() {
        let (world, id) = fx.scene.world();
        let model = world.model(id);
        let e = plume::reference::energy(&model, world.gravity(), &fx.q, &fx.qd);
        let scale = fx.energy.kinetic.abs() + fx.energy.potential.abs();
        assert!(
            (e.kinetic - fx.energy.kinetic).abs() <= 1e-12 * scale,
            "{name}: kinetic {} vs {}",
            e.kinetic,
            fx.energy.kinetic
        );
        assert!(
            (e.potential - fx.energy.potential).abs() <= 1e-12 * scale,
            "{name}: potential {} vs {}",
            e.potential,
            fx.energy.potential
        );
    }
}
