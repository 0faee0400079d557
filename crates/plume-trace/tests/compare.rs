//! The comparison trace: several engines' states in one file, each under its own
//! prefix, read back with the `mcap` crate's reader. Both "engines" here are the same
//! plume world, so that the world poses written by [`CompareTraceWriter`] can be checked
//! against the parent-relative frames a [`TraceWriter`] writes for the same states.

mod support;

use glam::{DQuat, DVec3};
use plume_core::{ArticulationId, Recorder, World};
use plume_scene::Scene;
use plume_trace::{CompareTraceWriter, Overlay, TraceWriter};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use support::Trace;

fn scene(name: &str) -> Scene {
    Scene::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(name),
    )
    .unwrap()
}

const ENGINES: [Overlay<'static>; 2] = [
    Overlay {
        name: "a",
        color: [1.0, 0.0, 0.0, 1.0],
    },
    Overlay {
        name: "b",
        color: [0.0, 0.0, 1.0, 0.5],
    },
];

/// Write the world's current state for engine `engine`.
fn write(trace: &mut CompareTraceWriter, engine: usize, w: &World, id: ArticulationId) -> bool {
    let mut recorder = Recorder::new(w, id);
    trace.write_state(engine, recorder.record(w)).unwrap()
}

fn vec3(v: &Value) -> DVec3 {
    DVec3::new(
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
    )
}

fn quat(v: &Value) -> DQuat {
    DQuat::from_xyzw(
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
        v["w"].as_f64().unwrap(),
    )
}

#[test]
fn each_engine_gets_its_own_topics_frames_and_shapes() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene("arm.urdf");
    assert!(!s.fixed_frames.is_empty(), "the arm has welded frames");
    let (mut world, id) = s.build().unwrap();
    world.forward().unwrap();
    let path = dir.path().join("both.mcap");
    let extra = [("rapier_substeps", "1".to_owned())];
    let mut trace = CompareTraceWriter::create(&path, &s, &ENGINES, &extra).unwrap();
    let run_path = dir.path().join("run.mcap");
    let mut run = TraceWriter::create(&run_path, &s).unwrap();
    let steps = 20;
    for k in 0..=steps {
        if k > 0 {
            world.step(s.dt).unwrap();
        }
        assert!(write(&mut trace, 0, &world, id));
        assert!(write(&mut trace, 1, &world, id));
        run.write_frame(&world, id).unwrap();
    }
    assert!(
        !write(&mut trace, 1, &world, id),
        "the same instant is skipped"
    );
    trace.record_outcome("completed", "").unwrap();
    assert_eq!(trace.frames(0), steps + 1);
    let summary = trace.finish().unwrap();
    assert_eq!(summary.frames, 2 * (steps + 1));
    assert_eq!(summary.messages, 2 * 3 * (steps + 1) + 1);
    run.finish().unwrap();

    let r = Trace::read(&path);
    let metadata = &r.metadata;
    let on = |topic: &str| -> Vec<&support::Msg> {
        r.messages.iter().filter(|m| m.topic == topic).collect()
    };
    for engine in ["a", "b"] {
        for (topic, schema) in [
            ("joint_states", "foxglove.JointStates"),
            ("energy", "plume.Energy"),
            ("tf", "foxglove.FrameTransforms"),
        ] {
            let topic = format!("/{engine}/{topic}");
            assert_eq!(on(&topic).len() as u64, steps + 1, "{topic}");
            assert!(on(&topic).iter().all(|m| m.schema == schema), "{topic}");
        }
    }
    let scenes = on("/scene");
    assert_eq!(scenes.len(), 1);
    let entities = scenes[0].body["entities"].as_array().unwrap();
    assert_eq!(entities.len(), 2 * s.links().len());
    let link = &s.links()[0].name;
    let first_b = &entities[s.links().len()];
    assert_eq!(first_b["frame_id"], format!("b/{link}"));
    let colored = ["cubes", "spheres", "cylinders"]
        .iter()
        .flat_map(|k| first_b[k].as_array().unwrap())
        .next()
        .unwrap();
    assert_eq!(colored["color"]["a"], 0.5, "the overlay's colour");

    let meta = &metadata["plume"];
    assert_eq!(meta["engines"], "a,b");
    assert_eq!(meta["rapier_substeps"], "1");
    assert_eq!(meta["scene"], s.source);
    assert_eq!(
        metadata["plume.outcome"]["frames.b"],
        (steps + 1).to_string()
    );

    // Every frame, links and welded frames alike, hangs from `world` at its world pose:
    // the parent-relative chain of the plain trace, composed up to the world.
    let run_trace = Trace::read(&run_path);
    let last_run = run_trace.on("/tf").next_back().unwrap();
    let mut relative = BTreeMap::new();
    for t in last_run["transforms"].as_array().unwrap() {
        let child = t["child_frame_id"].as_str().unwrap().to_owned();
        let parent = t["parent_frame_id"].as_str().unwrap().to_owned();
        relative.insert(
            child,
            (parent, quat(&t["rotation"]), vec3(&t["translation"])),
        );
    }
    let world_pose = |frame: &str| {
        let (mut r, mut p) = (DQuat::IDENTITY, DVec3::ZERO);
        let mut frame = frame.to_owned();
        while frame != "world" {
            let (parent, rq, t) = &relative[&frame];
            (r, p) = (*rq * r, *rq * p + *t);
            frame = parent.clone();
        }
        (r, p)
    };
    let a_tf = on("/a/tf");
    let last = &a_tf.last().unwrap().body;
    let transforms = last["transforms"].as_array().unwrap();
    assert_eq!(transforms.len(), relative.len());
    for t in transforms {
        assert_eq!(t["parent_frame_id"], "world");
        let child = t["child_frame_id"].as_str().unwrap();
        let (r, p) = world_pose(child.strip_prefix("a/").unwrap());
        // Round-off of a few composed rotations: 1e-12 is far below anything visible.
        assert!((vec3(&t["translation"]) - p).length() < 1e-12, "{child}");
        assert!(quat(&t["rotation"]).dot(r).abs() > 1.0 - 1e-12, "{child}");
    }
}

#[test]
fn dropping_the_compare_writer_still_leaves_a_finished_trace() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dropped.mcap");
    let s = scene("pendulum_45.toml");
    let (mut world, id) = s.build().unwrap();
    {
        let mut trace = CompareTraceWriter::create(&path, &s, &ENGINES, &[]).unwrap();
        world.forward().unwrap();
        write(&mut trace, 0, &world, id);
        world.step(s.dt).unwrap();
        write(&mut trace, 0, &world, id);
        write(&mut trace, 1, &world, id);
    }
    let r = Trace::read(&path);
    assert_eq!(r.count("/a/tf"), 2);
    assert_eq!(r.count("/b/tf"), 1);
}
