//! The shipped scenes (`scenes/` at the repository root): every one loads, the thesis
//! scenes are exactly the fixture pendulums, and a TOML scene runs bit for bit like
//! the same world built by hand through plume-core's API.

use glam::{DMat3, DVec3};
use plume_core::{ArticulationSpec, Body, Joint, JointKind, LinkSpec, World};
use plume_scene::{Scene, SceneFormat};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scene(name: &str) -> Scene {
    Scene::load(repo().join("scenes").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

const SHIPPED: [&str; 18] = [
    "pendulum_0.toml",
    "pendulum_45.toml",
    "pendulum_135.toml",
    "double_pendulum_0.toml",
    "double_pendulum_45.toml",
    "double_pendulum_135.toml",
    "double_pendulum_135_dt240.toml",
    "motorised_arm.toml",
    "chain_64.toml",
    "tree.toml",
    "arm.urdf",
    "ragdoll.toml",
    "tumbling_box.toml",
    "space_arm.toml",
    "pendulum_stop.toml",
    "pendulum_effort.toml",
    "panda.urdf",
    "panda_grip.toml",
];

#[test]
fn every_shipped_scene_loads_and_builds() {
    for name in SHIPPED {
        let s = scene(name);
        let (mut world, id) = s.build().unwrap();
        assert_eq!(s.shapes.len(), s.spec.links.len(), "{name}");
        assert_eq!(s.joint_names.len(), s.spec.links.len(), "{name}");
        world.step(s.dt).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(world.q(id).iter().all(|q| q.is_finite()), "{name}");
        let text = std::fs::read_to_string(repo().join("scenes").join(name)).unwrap();
        let first = text
            .lines()
            .find(|l| !l.trim().is_empty() && !l.starts_with("<?xml"))
            .unwrap();
        assert!(
            first.starts_with('#') || first.starts_with("<!--"),
            "{name} opens with a comment saying what it is"
        );
    }
    // No scene in the folder is left out of this list (subfolders such as stress/
    // have their own tests).
    let on_disk = std::fs::read_dir(repo().join("scenes"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().is_file())
        .count();
    assert_eq!(on_disk, SHIPPED.len());
}

#[test]
fn the_stop_scene_comes_to_rest_where_its_comment_says() {
    let s = scene("pendulum_stop.toml");
    let (mut world, id) = s.build().unwrap();
    let steps = (s.duration / s.dt).round() as usize;
    let mut deepest = f64::NEG_INFINITY;
    for _ in 0..steps {
        world.step(s.dt).unwrap();
        deepest = deepest.max(world.q(id)[0]);
    }
    let (q, qd) = (world.q(id)[0], world.qd(id)[0]);
    // At rest 5.5 mrad past the stop at −0.5 rad (the scene's comment), never deeper
    // than one step's travel at the 4.27 rad/s it arrives with (energy conservation).
    assert!(qd.abs() < 1e-6, "still moving: {qd}");
    assert!(((q + 0.5) * 1e3 - 5.5).abs() < 0.05, "rests at {q}");
    assert!(deepest + 0.5 < 4.27 * s.dt, "went to {deepest}");
}

#[test]
fn the_effort_scene_settles_where_its_clamped_torque_balances_gravity() {
    let s = scene("pendulum_effort.toml");
    let (mut world, id) = s.build().unwrap();
    for _ in 0..(s.duration / s.dt).round() as usize {
        world.step(s.dt).unwrap();
    }
    let (q, qd) = (world.q(id)[0], world.qd(id)[0]);
    // m·g·r·sin q = 4 N·m (the scene's comment). Damping ratio ~0.5 at ω ~2.9 rad/s: 10 s
    // is ~15 decay times, which leaves ~1e-7 of the 0.6 rad swing.
    let rest = (4.0 / (9.81 * std::f64::consts::FRAC_1_SQRT_2)).asin();
    assert!((q - rest).abs() < 1e-5, "rests at {q}, not {rest}");
    assert!(qd.abs() < 1e-5, "still moving: {qd}");
    assert_eq!(world.effort_clamps(), 1);
    // Unclamped, the commanded 20 N·m swings it over the top.
    let mut unlimited = s.clone();
    unlimited.spec.links[0].effort = None;
    let (mut world, id) = unlimited.build().unwrap();
    let mut highest = 0.0f64;
    for _ in 0..(2.0 / s.dt) as usize {
        world.step(s.dt).unwrap();
        highest = highest.max(world.q(id)[0]);
    }
    assert!(highest > std::f64::consts::PI, "reached only {highest}");
}

#[test]
fn the_panda_grips_its_mimic_fingers_shut_onto_their_stops() {
    let s = scene("panda_grip.toml");
    let (mut world, id) = s.build().unwrap();
    assert_eq!(world.dof(id), 8, "seven arm joints and one finger");
    let finger = |world: &World| {
        let q = world.joint_positions(id);
        let at = |name: &str| q.iter().find(|p| p.0 == name).unwrap().1[0];
        (at("panda_leftfinger"), at("panda_rightfinger"))
    };
    let mut lowest = f64::INFINITY;
    for _ in 0..(s.duration / s.dt).round() as usize {
        world.step(s.dt).unwrap();
        let (left, right) = finger(&world);
        assert_eq!(
            left, right,
            "the mimic finger is exactly where its leader is"
        );
        lowest = lowest.min(left);
    }
    // At rest the 5 N closing force is held by both fingers' stops (1e5 N/m each, the
    // right one's felt through the mimic coupling): q = −5 / 2e5 = −25 µm, give or take
    // the fingers' weight (0.15 N each) along the slide.
    let (left, _) = finger(&world);
    assert!((left + 2.5e-5).abs() < 2e-6, "rests at {left} m");
    assert!(lowest > -5e-5, "passed its stop by {lowest} m");
    assert!(world.qd(id)[7].abs() < 1e-6, "still moving");
}

/// The TOML Panda is the URDF one: with the TOML's servo springs and closing force
/// taken out and the URDF's damping put in, both give the same q̈ at the same state.
#[test]
fn the_panda_grip_scene_is_the_panda_urdf() {
    let urdf = scene("panda.urdf");
    let mut twin = scene("panda_grip.toml");
    for l in &mut twin.spec.links {
        l.spring = None;
        l.tau = None;
        if l.damping.is_some() {
            let finger = l.joint.kind == JointKind::Prismatic;
            l.damping = Some(vec![if finger { 0.3 } else { 0.003 }]);
        }
    }
    let (mut a, ia) = urdf.build().unwrap();
    let (mut b, ib) = twin.build().unwrap();
    assert_eq!(a.dof_names(ia).len(), 8);
    let q = [0.3, -0.5, 0.2, -2.0, 0.4, 1.2, 0.6, 0.02];
    let qd = [0.5, -0.3, 0.8, 0.1, -0.6, 0.4, 0.9, 0.05];
    let tau = [1.0, 20.0, -3.0, 5.0, 0.5, -1.0, 0.2, -2.0];
    for (w, id) in [(&mut a, ia), (&mut b, ib)] {
        w.set_q(id, &q).unwrap();
        w.set_qd(id, &qd).unwrap();
        w.set_tau(id, &tau).unwrap();
        w.forward().unwrap();
    }
    let (qa, qb) = (a.qdd(ia), b.qdd(ib));
    for (x, y) in qa.iter().zip(&qb) {
        // The URDF welds the hand into link 7, the TOML carries it on fixed joints: the
        // same inertia summed in another order, ~1e-15 of q̈'s O(10) entries.
        assert!((x - y).abs() < 1e-11 * y.abs().max(1.0), "{qa:?}\n{qb:?}");
    }
}

#[test]
fn the_larger_scenes_are_what_they_say() {
    let chain = scene("chain_64.toml");
    assert_eq!(chain.spec.links.len(), 64);
    assert!(chain
        .spec
        .links
        .windows(2)
        .all(|w| w[1].parent.as_deref() == Some(w[0].name.as_str())));

    let tree = scene("tree.toml");
    let children_of_torso = tree
        .spec
        .links
        .iter()
        .filter(|l| l.parent.as_deref() == Some("torso"))
        .count();
    assert!(children_of_torso >= 3, "the tree branches at the torso");

    let arm = scene("motorised_arm.toml");
    assert!(
        arm.spec.links.iter().all(|l| l.tau.is_some()),
        "every joint is motorised"
    );

    let urdf = scene("arm.urdf");
    assert_eq!(urdf.format, SceneFormat::Urdf);
    assert!(urdf
        .spec
        .links
        .iter()
        .any(|l| l.joint.kind == JointKind::Prismatic));
}

/// The fixture scene JSON (tests/fixtures/scenes at the repository root, from the
/// Pinocchio reference set), read just far enough to compare.
fn fixture(name: &str) -> serde_json::Value {
    let path = repo().join("tests/fixtures/scenes").join(name);
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn vec3(v: &serde_json::Value) -> DVec3 {
    DVec3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

#[test]
fn thesis_scenes_are_the_fixture_pendulums_exactly() {
    let pairs = [
        ("pendulum_0.toml", "pendulum1_000deg.json"),
        ("pendulum_45.toml", "pendulum1_045deg.json"),
        ("pendulum_135.toml", "pendulum1_135deg.json"),
        ("double_pendulum_0.toml", "pendulum2_000deg.json"),
        ("double_pendulum_45.toml", "pendulum2_045deg.json"),
        ("double_pendulum_135.toml", "pendulum2_135deg.json"),
        ("double_pendulum_135_dt240.toml", "pendulum2_135deg.json"),
    ];
    for (toml, json) in pairs {
        let s = scene(toml);
        let f = fixture(json);
        assert_eq!(s.gravity, vec3(&f["gravity"]), "{toml}");
        let dt = if toml.ends_with("dt240.toml") {
            1.0 / 240.0
        } else {
            f["dt"].as_f64().unwrap()
        };
        assert_eq!(s.dt, dt, "{toml}");
        let links = f["links"].as_array().unwrap();
        assert_eq!(s.spec.links.len(), links.len(), "{toml}");
        for (l, fl) in s.spec.links.iter().zip(links) {
            let i: Vec<f64> = fl["inertia"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let body = Body::from_entries(
                fl["mass"].as_f64().unwrap(),
                vec3(&fl["com"]),
                i.try_into().unwrap(),
            );
            assert_eq!(l.body, body, "{toml} {}", l.name);
            assert_eq!(l.joint.axis, vec3(&fl["joint"]["axis"]), "{toml}");
            assert_eq!(
                l.joint.origin.translation,
                vec3(&fl["joint"]["origin_xyz"]),
                "{toml}"
            );
            assert_eq!(vec3(&fl["joint"]["origin_rpy"]), DVec3::ZERO);
            assert_eq!(l.joint.origin.rotation, DMat3::IDENTITY);
            let first = |v: &[f64]| v.first().copied().unwrap_or(0.0);
            assert_eq!(first(&l.q), fl["q0"].as_f64().unwrap(), "{toml}");
            assert_eq!(first(&l.qd), fl["qd0"].as_f64().unwrap(), "{toml}");
            assert_eq!(l.parent.is_none(), fl["parent"].as_i64() == Some(-1));
        }
    }
}

#[test]
fn double_pendulum_45_runs_bit_for_bit_like_the_hand_built_world() {
    let s = scene("double_pendulum_45.toml");
    let (mut from_file, a) = s.build().unwrap();

    let cube = Body::new(
        1.0,
        DVec3::new(0.0, -std::f64::consts::FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    );
    let lower =
        Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -std::f64::consts::SQRT_2, 0.0), DVec3::ZERO);
    let spec = ArticulationSpec::new()
        .link(
            LinkSpec::new("upper", cube, Joint::revolute(DVec3::Z)).q(std::f64::consts::FRAC_PI_4),
        )
        .link(LinkSpec::new("lower", cube, lower).parent("upper"));
    let mut by_hand = World::new(DVec3::new(0.0, -9.81, 0.0));
    let b = by_hand.add_articulation(&spec).unwrap();

    let dt = 1.0 / 60.0;
    assert_eq!(s.dt, dt);
    for _ in 0..300 {
        from_file.step(s.dt).unwrap();
        by_hand.step(dt).unwrap();
    }
    // Bit for bit: the same numbers reach the same code.
    assert_eq!(from_file.q(a), by_hand.q(b));
    assert_eq!(from_file.qd(a), by_hand.qd(b));
    assert_eq!(from_file.time(), by_hand.time());
}
