//! URDF mimic joints against Pinocchio: `tests/fixtures/mimic/` (copied unchanged from
//! the project's shared reference fixtures; format in `tests/fixtures/README.md`) holds
//! 30 synthetic arms ending in grippers whose fingers 1… mimic finger 0, with
//! Pinocchio 4.1's reduced q̈ (`buildModelFromUrdf(path, mimic=True)`, CRBA + RNEA).

use plume_scene::Scene;
use serde::Deserialize;
use std::collections::HashMap;
use std::path::PathBuf;

#[derive(Deserialize)]
struct Fixture {
    dof_names: Vec<String>,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    qdd: Vec<f64>,
    gravity: [f64; 3],
    urdf_file: String,
    followers: HashMap<String, Follower>,
}

#[derive(Deserialize)]
struct Follower {
    leader: String,
    multiplier: f64,
    offset: f64,
}

fn fixture_dir() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    root.ancestors()
        .map(|d| d.join("tests/fixtures/mimic"))
        .find(|d| d.is_dir())
        .expect("tests/fixtures/mimic above the package")
}

fn fixtures() -> Vec<(String, Fixture, Scene)> {
    let dir = fixture_dir();
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    assert_eq!(paths.len(), 30, "every mimic fixture is present");
    paths
        .into_iter()
        .map(|p| {
            let f: Fixture = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            let mut scene = Scene::load(dir.join(&f.urdf_file)).unwrap_or_else(|e| panic!("{e}"));
            // Pinocchio's CRBA + RNEA know no stops and no effort limits: a follower at
            // `m·q_l + o` may sit past its range, where plume's stop would push it.
            for l in &mut scene.spec.links {
                l.limit = None;
                l.effort = None;
            }
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, f, scene)
        })
        .collect()
}

/// max |a − b| / max |b|.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    diff / scale
}

#[test]
fn mimic_fixtures_match_pinocchios_reduced_dynamics() {
    let mut worst = 0.0f64;
    for (name, f, scene) in fixtures() {
        assert_eq!(f.gravity, [0.0, 0.0, -9.81], "{name}");
        let (mut world, id) = scene.build().unwrap();
        // The followers are no dofs: the world's coordinates are Pinocchio's.
        let dofs: Vec<String> = world.dof_names(id);
        let names: Vec<String> = dofs
            .iter()
            .map(|link| {
                scene.joint_names[scene
                    .spec
                    .links
                    .iter()
                    .position(|l| &l.name == link)
                    .unwrap()]
                .clone()
            })
            .collect();
        assert_eq!(names, f.dof_names, "{name}");
        world.set_q(id, &f.q).unwrap();
        world.set_qd(id, &f.qd).unwrap();
        world.set_tau(id, &f.tau).unwrap();
        world.forward().unwrap();
        let qdd = world.qdd(id);
        let err = rel_err(&qdd, &f.qdd);
        // The fixtures' M have condition numbers up to ~1e3; Pinocchio's reduced
        // solve and plume's passes each round at ~1e-16·cond: 1e-10 leaves a
        // thousandfold margin and is the bound.
        assert!(
            err < 1e-10,
            "{name}: rel err {err:e}\nplume {qdd:?}\npin   {:?}",
            f.qdd
        );
        worst = worst.max(err);
        // Every follower at its leader's value, exactly, and readable by name.
        let positions: HashMap<String, Vec<f64>> = world.joint_positions(id).into_iter().collect();
        for (joint, m) in &f.followers {
            let link = |j: &str| {
                let k = scene.joint_names.iter().position(|n| n == j).unwrap();
                scene.spec.links[k].name.clone()
            };
            let leader = positions[&link(&m.leader)][0];
            let follower = positions[&link(joint)][0];
            assert_eq!(
                follower,
                m.multiplier * leader + m.offset,
                "{name}: {joint}"
            );
        }
    }
    println!("30 mimic fixtures: worst q̈ relative error {worst:.2e}");
}
