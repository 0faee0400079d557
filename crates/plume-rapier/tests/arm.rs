//! `scenes/arm.urdf`, where `plume compare` shows the engines 0.49 apart after 1 s at
//! the scene's h = 1/240 s: the gap is not a modelling difference. The arm's q̈ agrees
//! with rapier's from any state; the trajectories drift apart by O(h), most on the
//! finger's prismatic joint, which the comparison leaves unlimited in both engines, so
//! it slides metres down the swinging forearm.

use plume_rapier::{compare_with, CompareOptions, RapierWorld};
use plume_scene::Scene;

fn arm() -> Scene {
    Scene::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/arm.urdf"
    ))
    .expect("arm.urdf")
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn arm_qdd_agrees_with_rapier_from_the_start_and_from_random_states() {
    let mut scene = arm();
    // The random states lie outside the arm's joint ranges, where plume's stops push
    // and rapier (built without limits) has none: compare the dynamics without stops.
    for l in &mut scene.spec.links {
        l.limit = None;
    }
    let n = scene.spec.links.len();
    let q0: Vec<f64> = scene
        .spec
        .links
        .iter()
        .map(|l| l.q.first().copied().unwrap_or(0.0))
        .collect();
    let mut rng: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut states = vec![(q0, vec![0.0; n])];
    for _ in 0..50 {
        let q = (0..n).map(|_| 3.0 * uniform()).collect();
        let qd = (0..n).map(|_| 5.0 * uniform()).collect();
        states.push((q, qd));
    }
    let mut worst = 0.0f64;
    for (q, qd) in &states {
        let (mut plume, id) = scene.build().unwrap();
        plume.set_q(id, q).unwrap();
        plume.set_qd(id, qd).unwrap();
        plume.forward().unwrap();
        let (mut rapier, rid) =
            RapierWorld::from_spec(&scene.spec, scene.gravity, scene.dt).unwrap();
        rapier.set_state(rid, q, qd).unwrap();
        rapier.forward();
        let (p, r) = (plume.qdd(id), rapier.qdd(rid));
        let scale = p.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        // Two algorithms (ABA vs rapier's dense solve), as on the random fixtures
        // (1.7e-10 there): 1e-9 of the largest q̈ leaves room for conditioning.
        assert!(
            max_abs_diff(&p, &r) <= 1e-9 * scale,
            "q {q:?} qd {qd:?}: {p:?} vs {r:?}"
        );
        worst = worst.max(max_abs_diff(&p, &r) / scale);
    }
    println!(
        "worst q̈ difference over {} states: {worst:.1e} of the largest q̈",
        states.len()
    );
}

#[test]
fn arm_trajectories_differ_by_o_h_mostly_on_the_unlimited_finger() {
    let scene = arm();
    let finger = scene
        .spec
        .links
        .iter()
        .filter(|l| l.joint.kind != plume_core::JointKind::Fixed)
        .position(|l| l.name == "finger")
        .expect("a moving finger link");
    let gap_at_1s = |h: f64| {
        let c = compare_with(
            &scene.spec,
            scene.gravity,
            h,
            1.0,
            &CompareOptions::default(),
        )
        .unwrap();
        let k = (1.0 / h).round() as usize;
        let (p, r) = (&c.plume.samples[k].q, &c.rapier.samples[k].q);
        (max_abs_diff(p, r), (p[finger] - r[finger]).abs(), p[finger])
    };
    let (coarse, coarse_finger, finger_at) = gap_at_1s(1.0 / 240.0);
    // The table names the joint and its unit.
    let c = compare_with(
        &scene.spec,
        scene.gravity,
        1.0 / 240.0,
        2.0,
        &CompareOptions::default(),
    )
    .unwrap();
    assert_eq!((c.rows[0].t, c.rows[0].joint), (1.0, Some(finger)));
    assert_eq!(c.joint_units[finger], "m");
    assert!(c.to_string().contains("m   (finger)"), "{c}");
    let (fine, _, _) = gap_at_1s(1.0 / 960.0);
    // The largest difference is the finger's, and the finger is far outside its
    // URDF range of [0, 0.04] m: the comparison leaves limits out.
    assert_eq!(coarse, coarse_finger);
    assert!(finger_at < -1.0, "finger at {finger_at} m");
    // First order: a quarter of the step, about a quarter of the gap (seen: 4.2×).
    let ratio = coarse / fine;
    println!("max |Δq| at 1 s: {coarse:.3} (h = 1/240), {fine:.3} (h = 1/960); finger at {finger_at:.2} m");
    assert!(
        (3.0..5.5).contains(&ratio),
        "gap {coarse} -> {fine}: ratio {ratio}"
    );
}
