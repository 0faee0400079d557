//! Write a trace, read it back with the `mcap` crate's own reader (none of plume's
//! code on the reading side; `support`), and check what Foxglove will see: topics, schemas,
//! message counts, the metadata, and a first `/joint_states` message whose q̈ is the
//! engine's forward dynamics at the initial state.

mod support;

use plume_core::Recorder;
use plume_scene::Scene;
use plume_trace::TraceWriter;
use serde_json::Value;
use std::path::Path;
use support::{floats, Trace};

fn scene(name: &str) -> Scene {
    Scene::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(name),
    )
    .unwrap()
}

#[test]
fn a_trace_reads_back_with_its_topics_schemas_and_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("double.mcap");
    let s = scene("double_pendulum_45.toml");
    let (mut world, id) = s.build().unwrap();
    let mut trace = TraceWriter::create(&path, &s).unwrap();
    world.forward().unwrap();
    let qdd0 = world.qdd(id);
    trace.write_frame(&world, id).unwrap();
    let steps = 100;
    for _ in 0..steps {
        world.step(s.dt).unwrap();
        trace.write_frame(&world, id).unwrap();
    }
    trace.record_outcome("completed", "").unwrap();
    let summary = trace.finish().unwrap();
    assert_eq!(summary.frames, steps + 1);
    assert_eq!(summary.messages, 4 * (steps + 1) + 1);

    let r = Trace::read(&path);
    let count = |topic: &str| r.count(topic) as u64;
    assert_eq!(count("/joint_states"), steps + 1);
    assert_eq!(count("/energy"), steps + 1);
    assert_eq!(count("/momentum"), steps + 1);
    assert_eq!(count("/tf"), steps + 1);
    assert_eq!(count("/scene"), 1);
    for m in &r.messages {
        let want = match m.topic.as_str() {
            "/joint_states" => "foxglove.JointStates",
            "/energy" => "plume.Energy",
            "/momentum" => "plume.Momentum",
            "/tf" => "foxglove.FrameTransforms",
            "/scene" => "foxglove.SceneUpdate",
            other => panic!("unexpected topic {other}"),
        };
        assert_eq!(m.schema, want);
        // plume's own messages are JSON; Foxglove's are the SDK's protobuf ones.
        let (schema_encoding, encoding) = if want.starts_with("plume.") {
            ("jsonschema", "json")
        } else {
            ("protobuf", "protobuf")
        };
        assert_eq!(
            (m.schema_encoding.as_str(), m.encoding.as_str()),
            (schema_encoding, encoding)
        );
    }
    for (name, (encoding, data)) in &r.schemas {
        if encoding == "jsonschema" {
            let schema: Value = serde_json::from_slice(data).unwrap();
            assert_eq!(schema["title"], Value::from(name.as_str()));
            assert_eq!(schema["type"], "object");
        }
    }

    // The first joint state is the initial state with the engine's own q̈, before any
    // integration. protobuf keeps f64 exactly, so compare bit for bit.
    let m0 = r
        .messages
        .iter()
        .find(|m| m.topic == "/joint_states")
        .unwrap();
    let (t0, first) = (m0.log_time, &m0.body);
    assert_eq!(t0, 0);
    assert_eq!(first["t"], 0.0);
    assert_eq!(first["name"], serde_json::json!(["upper", "lower"]));
    assert_eq!(
        floats(&first["position"]),
        [std::f64::consts::FRAC_PI_4, 0.0]
    );
    assert_eq!(floats(&first["velocity"]), [0.0, 0.0]);
    assert_eq!(floats(&first["acceleration"]), qdd0);
    assert_eq!(floats(&first["effort"]), [0.0, 0.0]);

    // Log time is simulated time, and the last state is the world's.
    let last = r
        .messages
        .iter()
        .rev()
        .find(|m| m.topic == "/joint_states")
        .unwrap();
    assert_eq!(last.log_time, (world.time() * 1e9).round() as u64);
    assert_eq!(floats(&last.body["position"]), world.q(id));

    let energy = r.on("/energy").next().unwrap();
    let e = s.build().unwrap().0.energy(id);
    assert_eq!(energy["total"].as_f64().unwrap(), e.total());
    assert_eq!(energy["kinetic"].as_f64().unwrap(), 0.0);

    // The last frame's momentum is a Recorder's, to the bit (the writer records with
    // one; JSON round-trips f64 exactly), and the reference algorithm's to round-off
    // (another summation of the same terms: 1e-12 of |L| leaves orders of room).
    let momentum = r.on("/momentum").next_back().unwrap();
    let frame = Recorder::new(&world, id).record(&world).clone();
    let xyz = |v: &Value| [&v["x"], &v["y"], &v["z"]].map(|c| c.as_f64().unwrap());
    assert_eq!(xyz(&momentum["linear"]), frame.momentum.linear.to_array());
    assert_eq!(xyz(&momentum["angular"]), frame.momentum.angular.to_array());
    let (linear, angular) = world.momentum(id);
    assert!((frame.momentum.linear - linear).length() <= 1e-12 * (1.0 + linear.length()));
    assert!((frame.momentum.angular - angular).length() <= 1e-12 * (1.0 + angular.length()));
    assert!(angular.length() > 0.0, "the pendulum has swung");

    let tf = &r.on("/tf").next().unwrap()["transforms"];
    let pairs: Vec<(&str, &str)> = tf
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["parent_frame_id"].as_str().unwrap(),
                t["child_frame_id"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(pairs, [("world", "upper"), ("upper", "lower")]);
    // The upper cube turned 45° about z: quaternion (0, 0, sin 22.5°, cos 22.5°).
    let rot = &tf[0]["rotation"];
    assert!((rot["z"].as_f64().unwrap() - (std::f64::consts::PI / 8.0).sin()).abs() < 1e-15);

    let scene_update = r.on("/scene").next().unwrap();
    let entities = scene_update["entities"].as_array().unwrap();
    assert_eq!(entities.len(), 2);
    assert_eq!(entities[0]["frame_id"], "upper");
    assert_eq!(entities[0]["cubes"].as_array().unwrap().len(), 1);
    for key in [
        "arrows",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
        "metadata",
    ] {
        assert!(entities[0][key].is_array(), "{key}");
    }

    let meta = &r.metadata["plume"];
    assert_eq!(meta["scene"], s.source);
    assert_eq!(meta["integrator"], "semi-implicit-euler");
    assert_eq!(meta["dt"].parse::<f64>().unwrap(), s.dt);
    assert_eq!(meta["plume_version"], plume_trace::PLUME_VERSION);
    assert_eq!(r.metadata["plume.outcome"]["status"], "completed");
}

#[test]
fn dropping_the_writer_still_leaves_a_finished_trace() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dropped.mcap");
    let s = scene("pendulum_45.toml");
    let (mut world, id) = s.build().unwrap();
    {
        let mut trace = TraceWriter::create(&path, &s).unwrap();
        world.forward().unwrap();
        trace.write_frame(&world, id).unwrap();
        world.step(s.dt).unwrap();
        trace.write_frame(&world, id).unwrap();
        // No finish(): an early return or a panic drops the writer here.
    }
    assert_eq!(Trace::read(&path).count("/joint_states"), 2);
}

#[test]
fn a_frame_at_the_same_instant_is_written_once() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene("pendulum_0.toml");
    let (world, id) = s.build().unwrap();
    let mut trace = TraceWriter::create(dir.path().join("t.mcap"), &s).unwrap();
    assert!(trace.write_frame(&world, id).unwrap().is_some());
    assert!(trace.write_frame(&world, id).unwrap().is_none());
    assert_eq!(trace.finish().unwrap().frames, 1);
}

#[test]
fn urdf_welded_frames_are_in_tf_and_capsules_in_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("arm.mcap");
    let s = scene("arm.urdf");
    let (world, id) = s.build().unwrap();
    let mut trace = TraceWriter::create(&path, &s).unwrap();
    trace.write_frame(&world, id).unwrap();
    trace.finish().unwrap();
    let r = Trace::read(&path);
    // The robot file itself, written once: the URDF text, base64 (JSON's bytes).
    let robots: Vec<_> = r.on("/robot_description").collect();
    assert_eq!(robots.len(), 1);
    assert_eq!(robots[0]["format"], "urdf");
    use base64::Engine;
    let data = robots[0]["data"].as_str().unwrap();
    let urdf = base64::engine::general_purpose::STANDARD
        .decode(data)
        .unwrap();
    assert_eq!(String::from_utf8(urdf).unwrap(), s.source);
    let tf = &r.on("/tf").next().unwrap()["transforms"];
    let children: Vec<&str> = tf
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["child_frame_id"].as_str().unwrap())
        .collect();
    assert_eq!(
        children,
        ["turret", "upper_arm", "forearm", "finger", "hand", "tool0"]
    );
    let first = &tf[0];
    assert_eq!(first["parent_frame_id"], "world");
    assert_eq!(first["translation"]["z"], 0.1);
    let joint_names = &r.on("/joint_states").next().unwrap()["name"];
    assert_eq!(
        *joint_names,
        serde_json::json!(["base_yaw", "shoulder", "elbow", "finger_slide"])
    );
    // No shapes in URDF scenes: each link is a capsule from its joint to its com.
    let entities = r.on("/scene").next().unwrap()["entities"]
        .as_array()
        .unwrap()
        .clone();
    assert!(entities
        .iter()
        .all(|e| e["spheres"].as_array().unwrap().len() == 2));
}
