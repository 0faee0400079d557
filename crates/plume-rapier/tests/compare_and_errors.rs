//! `compare()` end to end, and every way a request can be refused: a typed error,
//! never a panic.

mod common;

use common::*;
use glam::DVec3;
use plume_core::{ArticulationSpec, BuildError};
use plume_rapier::{compare, RapierError, RapierWorld};

#[test]
fn compare_prints_the_table_for_the_thesis_double_pendulum() {
    let c = compare(&thesis_pendulum(2, DEG45), G, DT, 12.0).unwrap();
    let table = c.to_string();
    println!("{table}");
    // Rows at 1 s, 10 s and the end; the differences only grow.
    let times: Vec<f64> = c.rows.iter().map(|r| r.t).collect();
    assert_eq!(times.len(), 3);
    assert!((times[0] - 1.0).abs() < 1e-9 && (times[1] - 10.0).abs() < 1e-9);
    assert!((times[2] - 12.0).abs() < 1e-9);
    assert!(c.rows.windows(2).all(|w| w[0].max_dq <= w[1].max_dq));
    // The 1 s value is the O(h) separation `trajectories.rs` pins (8.9e-3 rad at
    // h = 1/60), in the same window.
    assert!(
        (3e-3..3e-2).contains(&c.rows[0].max_dq),
        "{}",
        c.rows[0].max_dq
    );
    // Both runs recorded t = 0 and every step, with poses for a trace.
    for run in [&c.plume, &c.rapier] {
        assert_eq!(run.samples.len(), 721);
        assert!(run.stopped.is_none());
        assert_eq!(run.samples[720].link_poses.len(), 2);
        assert!(run.timed_steps > 0 && run.wall_per_step.as_nanos() > 0);
    }
    // m·g·L of one cube.
    assert!((c.energy_unit.unwrap() - 9.81 * std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
    for needle in [
        "t = 1 s",
        "t = 10 s",
        "t = 12 s",
        "energy drift",
        "wall time per step",
        "ratio",
    ] {
        assert!(table.contains(needle), "missing {needle:?} in\n{table}");
    }
}

#[test]
fn short_runs_keep_only_the_end_row() {
    let c = compare(&thesis_pendulum(1, 0.3), G, DT, 0.5).unwrap();
    assert_eq!(c.rows.len(), 1);
    assert!((c.rows[0].t - 0.5).abs() < 1e-9);
    // The single pendulum is the same map in both engines.
    assert!(c.rows[0].max_dq < 1e-14);
}

#[test]
fn bad_scenes_and_settings_are_typed_errors() {
    let spec = thesis_pendulum(1, 0.3);
    assert_eq!(
        RapierWorld::from_spec(&ArticulationSpec::new(), G, DT).unwrap_err(),
        RapierError::Invalid(BuildError::Empty)
    );
    let mut bad = spec.clone();
    bad.links[0].body.mass = -1.0;
    assert!(matches!(
        RapierWorld::from_spec(&bad, G, DT).unwrap_err(),
        RapierError::Invalid(BuildError::Field { field: "mass", .. })
    ));
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            RapierWorld::from_spec(&spec, G, h).unwrap_err(),
            RapierError::InvalidSetting { quantity: "h", .. }
        ));
    }
    assert!(matches!(
        RapierWorld::from_spec(&spec, DVec3::new(0.0, f64::NAN, 0.0), DT).unwrap_err(),
        RapierError::InvalidSetting {
            quantity: "gravity",
            ..
        }
    ));
    assert!(matches!(
        compare(&spec, G, DT, 0.0).unwrap_err(),
        RapierError::InvalidSetting {
            quantity: "duration",
            ..
        }
    ));
    assert!(matches!(
        compare(&spec, G, f64::NAN, 1.0).unwrap_err(),
        RapierError::InvalidSetting { quantity: "dt", .. }
    ));
    assert!(matches!(
        compare(&ArticulationSpec::new(), G, DT, 1.0).unwrap_err(),
        RapierError::Invalid(BuildError::Empty)
    ));

    let (mut w, id) = RapierWorld::from_spec(&spec, G, DT).unwrap();
    assert_eq!(
        w.set_state(id, &[0.1, 0.2], &[0.0]).unwrap_err(),
        RapierError::Length {
            quantity: "q",
            expected: 1,
            got: 2
        }
    );
    assert!(matches!(
        w.set_state(id, &[0.1], &[f64::NAN]).unwrap_err(),
        RapierError::NonFinite {
            quantity: "qd",
            index: 0,
            ..
        }
    ));
    // An id from a bigger world.
    let mut other = RapierWorld::new(G, DT).unwrap();
    other.add_articulation(&spec).unwrap();
    let foreign = other.add_articulation(&spec).unwrap();
    assert_eq!(w.set_tau(foreign, &[1.0]), Err(RapierError::NotFound(1)));
    assert!(w.q(foreign).is_empty() && w.model(foreign).is_none());
    // Messages name the problem.
    let msg = RapierWorld::from_spec(&bad, G, DT).unwrap_err().to_string();
    assert!(msg.contains("mass"), "{msg}");
}

#[test]
fn a_point_mass_plume_simulates_is_refused_where_rapier_cannot_hold_it() {
    // A point mass swinging off its axis: defined in plume, but rapier would take its
    // zero moments as infinite.
    let mut spec = thesis_pendulum(1, DEG45);
    spec.links[0].body.inertia = glam::DMat3::ZERO;
    assert!(spec.validate().is_ok());
    let err = RapierWorld::from_spec(&spec, G, DT).unwrap_err();
    assert!(matches!(err, RapierError::Unsupported { .. }), "{err}");
    assert!(err.to_string().contains("infinite"), "{err}");
}

#[test]
fn several_articulations_are_separate_multibodies() {
    // One base per articulation, so rapier factors each one's mass matrix on its own.
    let mut w = RapierWorld::new(G, DT).unwrap();
    let a = w.add_articulation(&thesis_pendulum(2, 0.3)).unwrap();
    let b = w.add_articulation(&thesis_pendulum(1, -0.2)).unwrap();
    assert_eq!(w.articulation_count(), 2);
    assert_eq!(w.multibody(a).ndofs(), 2);
    assert_eq!(w.multibody(b).ndofs(), 1);
    for _ in 0..30 {
        w.step();
    }
    // Each evolves as it would alone.
    let (mut alone, c) = RapierWorld::from_spec(&thesis_pendulum(1, -0.2), G, DT).unwrap();
    for _ in 0..30 {
        alone.step();
    }
    assert_eq!(w.q(b), alone.q(c));
    assert!((w.time() - 0.5).abs() < 1e-12 && w.steps() == 30);
}

#[test]
fn welded_only_and_many_rooted_articulations_build_and_run() {
    use plume_core::{Joint, LinkSpec};
    // No moving joint at all: a statue. rapier's multibody has 0 dofs.
    let statue = ArticulationSpec::new().link(LinkSpec::new(
        "statue",
        cube(),
        Joint::fixed().at(DVec3::new(1.0, 2.0, 0.0), DVec3::new(0.0, 0.0, 0.5)),
    ));
    let c = compare(&statue, G, DT, 0.1).unwrap();
    assert!(c.joint_names.is_empty() && c.rows[0].max_dq == 0.0);
    assert!(c.energy_drift(&c.rapier) == 0.0);
    // Two roots in one articulation share its base.
    let mut forest = thesis_pendulum(2, 0.4);
    forest.links.push(
        LinkSpec::new(
            "other",
            cube(),
            Joint::revolute(DVec3::X).at(DVec3::Z, DVec3::ZERO),
        )
        .q(0.2),
    );
    let (mut w, id) = RapierWorld::from_spec(&forest, G, DT).unwrap();
    w.forward();
    assert!(rel_err(&w.qdd(id), &plume_qdd(&forest, G)) < 1e-12);
}
