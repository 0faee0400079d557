//! Read a trace back with the `mcap` crate's own reader (no plume code on the reading
//! side): every message as JSON, the Foxglove SDK's protobuf messages decoded with
//! `prost` into the SDK's types. Shared by plume-trace's and plume-cli's tests.

#![allow(dead_code)]

use foxglove::messages::{FrameTransforms, JointStates, SceneUpdate};
use prost::Message;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// One message of a trace.
pub struct Msg {
    pub topic: String,
    pub schema: String,
    pub schema_encoding: String,
    pub encoding: String,
    pub log_time: u64,
    pub body: Value,
}

/// A finished trace: its messages in file order, metadata and schemas by name.
pub struct Trace {
    pub messages: Vec<Msg>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Schema name → (encoding, data).
    pub schemas: BTreeMap<String, (String, Vec<u8>)>,
}

impl Trace {
    pub fn read(path: &Path) -> Trace {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let summary = mcap::Summary::read(&bytes)
            .unwrap()
            .expect("a finished trace has a summary");
        let metadata = summary
            .metadata_indexes
            .iter()
            .map(|i| {
                let m = mcap::read::metadata(&bytes, i).unwrap();
                (m.name, m.metadata)
            })
            .collect();
        let mut schemas = BTreeMap::new();
        let mut messages = Vec::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let schema = m
                .channel
                .schema
                .as_ref()
                .expect("every channel has a schema");
            schemas.insert(
                schema.name.clone(),
                (schema.encoding.clone(), schema.data.to_vec()),
            );
            messages.push(Msg {
                topic: m.channel.topic.clone(),
                schema: schema.name.clone(),
                schema_encoding: schema.encoding.clone(),
                encoding: m.channel.message_encoding.clone(),
                log_time: m.log_time,
                body: body(&schema.name, &m.channel.message_encoding, &m.data),
            });
        }
        Trace {
            messages,
            metadata,
            schemas,
        }
    }

    /// The bodies of the messages on `topic`, in file order.
    pub fn on<'a>(&'a self, topic: &'a str) -> impl DoubleEndedIterator<Item = &'a Value> + 'a {
        self.messages
            .iter()
            .filter(move |m| m.topic == topic)
            .map(|m| &m.body)
    }

    pub fn count(&self, topic: &str) -> usize {
        self.on(topic).count()
    }

    pub fn frames(&self) -> usize {
        self.count("/joint_states")
    }

    pub fn status(&self) -> &str {
        &self.metadata["plume.outcome"]["status"]
    }
}

/// A message as JSON: JSON as it is; the SDK's messages through their serde form,
/// `foxglove.JointStates` as per-coordinate lists (see [`joint_states`]).
fn body(schema: &str, encoding: &str, data: &[u8]) -> Value {
    if encoding == "json" {
        return serde_json::from_slice(data).unwrap();
    }
    assert_eq!(encoding, "protobuf", "{schema}");
    match schema {
        "foxglove.JointStates" => joint_states(&JointStates::decode(data).unwrap()),
        "foxglove.FrameTransforms" => {
            serde_json::to_value(FrameTransforms::decode(data).unwrap()).unwrap()
        }
        "foxglove.SceneUpdate" => serde_json::to_value(SceneUpdate::decode(data).unwrap()).unwrap(),
        other => panic!("unexpected schema {other}"),
    }
}

/// `name`, `velocity`, `acceleration`, `effort` from the entries with a velocity;
/// `position` from those with a position, their names as `position_name` where they
/// differ (ball and free joints); `t` from the timestamp.
pub fn joint_states(m: &JointStates) -> Value {
    let moving: Vec<_> = m.joints.iter().filter(|j| j.velocity.is_some()).collect();
    let placed: Vec<_> = m.joints.iter().filter(|j| j.position.is_some()).collect();
    let stamp = serde_json::to_value(m.timestamp.unwrap()).unwrap();
    let t = stamp["sec"].as_f64().unwrap() + stamp["nsec"].as_f64().unwrap() * 1e-9;
    let names = |js: &[&foxglove::messages::JointState]| -> Vec<String> {
        js.iter().map(|j| j.name.clone()).collect()
    };
    let mut out = json!({
        "t": t,
        "name": names(&moving),
        "position": placed.iter().map(|j| j.position.unwrap()).collect::<Vec<_>>(),
        "velocity": moving.iter().map(|j| j.velocity.unwrap()).collect::<Vec<_>>(),
        "acceleration": moving.iter().map(|j| j.acceleration.unwrap()).collect::<Vec<_>>(),
        "effort": moving.iter().map(|j| j.effort.unwrap()).collect::<Vec<_>>(),
    });
    if names(&placed) != names(&moving) {
        out["position_name"] = json!(names(&placed));
    }
    out
}

pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
