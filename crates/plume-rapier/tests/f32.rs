//! The f32 build (feature `f32`): the same translation in single precision.
#![cfg(feature = "f32")]

mod common;

use common::*;
use plume_rapier::f32::RapierWorld;

#[test]
fn f32_qdd_agrees_to_single_precision_on_well_conditioned_fixtures() {
    // An f32 LU solve of M loses ~cond(M)·6e-8; the build itself rounds every input to
    // f32 (6e-8 relative). So: ≤ 100 · cond(M) · 6e-8, on the fixtures where that is a
    // meaningful bound (cond(M) ≤ 1e3: ≤ 6e-3 there).
    let mut checked = 0;
    for (name, fx) in aba_fixtures() {
        if fx.cond_m > 1e3 {
            continue;
        }
        let (mut w, id) =
            RapierWorld::from_spec(&fx.scene.spec(), fx.scene.gravity.into(), DT).unwrap();
        w.set_state(id, &fx.q, &fx.qd).unwrap();
        w.set_tau(id, &fx.tau).unwrap();
        w.forward();
        let err = rel_err(&w.qdd(id), &fx.qdd_longdouble);
        let bound = 100.0 * fx.cond_m * 6e-8;
        assert!(err <= bound, "{name}: {err:e} > {bound:e}");
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} fixtures checked");
}

#[test]
fn f32_single_pendulum_tracks_plume_to_single_precision() {
    let spec = thesis_pendulum(1, DEG45);
    let (mut rw, rid) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    let mut pw = plume_core::World::new(G);
    let pid = pw.add_articulation(&spec).unwrap();
    let mut worst = 0.0f64;
    for _ in 0..600 {
        rw.step();
        pw.step(DT).unwrap();
        worst = worst.max(max_abs_diff(&rw.q(rid), &pw.q(pid)));
    }
    println!("f32 single pendulum, max |Δq| over 10 s: {worst:e}");
    // The same map (see `trajectories.rs`) run in f32: round-off of 6e-8 per step on
    // O(1) angles, accumulating over 600 steps of a regular orbit to ≲ 1e-4.
    assert!(worst < 1e-4, "{worst:e}");
}

#[test]
fn f32_rejects_values_outside_its_range() {
    let spec = plume_core::ArticulationSpec::new().link(plume_core::LinkSpec::new(
        "huge",
        plume_core::Body::new(1e40, glam::DVec3::ZERO, glam::DMat3::IDENTITY),
        plume_core::Joint::revolute(glam::DVec3::Z),
    ));
    let err = RapierWorld::from_spec(&spec, G, DT).unwrap_err();
    assert!(
        matches!(err, plume_rapier::RapierError::Unsupported { ref link, .. } if link == "huge"),
        "{err}"
    );
}

#[test]
fn f32_qdd_agrees_on_the_floating_fixtures_and_the_ragdoll() {
    // Ball and free joints, massless links, external forces (the 40 Pinocchio floating
    // fixtures), with the same single-precision bound as the fixed-base fixtures:
    // ≤ 100 · cond(M) · 6e-8 where cond(M) ≤ 1e3.
    let mut checked = 0;
    for (name, fx) in floating_fixtures() {
        if fx.cond_m > 1e3 {
            continue;
        }
        let (mut w, id) = RapierWorld::from_spec(&fx.spec(), fx.gravity(), DT).unwrap();
        w.set_state(id, &fx.q, &fx.qd).unwrap();
        w.set_tau(id, &fx.tau).unwrap();
        w.forward();
        let err = rel_err(&w.qdd(id), &fx.qdd);
        let bound = 100.0 * fx.cond_m * 6e-8;
        assert!(err <= bound, "{name}: {err:e} > {bound:e}");
        checked += 1;
    }
    assert!(checked >= 15, "only {checked} fixtures checked");
    // scenes/ragdoll.toml from its initial state: the probe step is 1e-9 s in f32, so
    // rapier's implicit damping adds h·c/M ≈ 1e-9·0.3/0.007 ≈ 4e-8 at the ankles, the
    // size of f32's own resolution, times cond(M). Measured 2.6e-6; 1e-5 leaves 4×.
    let scene = plume_scene::Scene::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/ragdoll.toml"
    ))
    .unwrap();
    let (mut w, id) = RapierWorld::from_spec(&scene.spec, scene.gravity, 1e-3).unwrap();
    w.forward();
    let err = rel_err(&w.qdd(id), &plume_qdd(&scene.spec, scene.gravity));
    println!("f32 ragdoll q̈ relative difference {err:e}");
    assert!(err <= 1e-5, "{err:e}");
}
