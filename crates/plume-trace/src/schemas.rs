//! The JSON Schemas written into the trace, one per topic.
//!
//! Foxglove recognises its own message types by schema *name* (`foxglove.FrameTransforms`,
//! `foxglove.SceneUpdate`) and reads the message JSON itself; the schema text is what it
//! offers when you build a plot path. So the Foxglove schemas here follow Foxglove's
//! published JSON Schemas field for field for everything plume writes (frame
//! transforms; scene entities with cubes, spheres and cylinders) and keep the other
//! primitive lists (arrows, lines, triangles, texts, models), which plume always
//! leaves empty, as plain arrays of objects. plume's own types (`plume.JointState`,
//! `plume.Energy`, `plume.Momentum`) are flat objects of numbers so that Foxglove's
//! Plot panel can address `/joint_states.position[0]`, `/energy.total` and
//! `/momentum.angular.z` directly.

use serde_json::{json, Value};

/// Schema name of `/joint_states`.
pub const JOINT_STATE: &str = "plume.JointState";
/// Schema name of `/energy`.
pub const ENERGY: &str = "plume.Energy";
/// Schema name of `/momentum`.
pub const MOMENTUM: &str = "plume.Momentum";
/// Schema name of `/tf`.
pub const FRAME_TRANSFORMS: &str = "foxglove.FrameTransforms";
/// Schema name of `/scene`.
pub const SCENE_UPDATE: &str = "foxglove.SceneUpdate";

fn numbers(description: &str) -> Value {
    json!({ "type": "array", "items": { "type": "number" }, "description": description })
}

/// `plume.JointState`: one articulation's joint state at one instant.
pub fn joint_state() -> Value {
    json!({
        "title": JOINT_STATE,
        "description": "Joint state of one articulation, in dof order. `acceleration` is the q̈ \
            of the forward-dynamics evaluation that produced this state (at t = 0: q̈ at the \
            initial state, before any integration).",
        "type": "object",
        "properties": {
            "t": { "type": "number", "description": "Simulated time, s" },
            "name": { "type": "array", "items": { "type": "string" }, "description": "Names of the velocity coordinates (of velocity, acceleration, effort): a 1-dof joint's name, joint.vx … joint.wz for free joints, joint.wx … joint.wz for ball joints" },
            "position_name": { "type": "array", "items": { "type": "string" }, "description": "Names of the configuration coordinates (of position), present only with ball or free joints: joint.x, joint.y, joint.z, joint.qx … joint.qw (quaternion x, y, z, w)" },
            "position": numbers("q: rad (revolute), m (prismatic), or per ball/free joint [x, y, z,] qx, qy, qz, qw"),
            "velocity": numbers("q̇"),
            "acceleration": numbers("q̈"),
            "effort": numbers("Applied joint force τ: N·m or N (0 where none is applied)")
        },
        "required": ["t", "name", "position", "velocity", "acceleration", "effort"]
    })
}

/// `plume.Energy`: kinetic, potential and total energy.
pub fn energy() -> Value {
    json!({
        "title": ENERGY,
        "description": "Mechanical energy of one articulation, J (potential is zero at the world origin)",
        "type": "object",
        "properties": {
            "t": { "type": "number", "description": "Simulated time, s" },
            "kinetic": { "type": "number", "description": "½ q̇ᵀ M q̇" },
            "potential": { "type": "number", "description": "−Σ mᵢ g·cᵢ" },
            "total": { "type": "number", "description": "kinetic + potential" }
        },
        "required": ["t", "kinetic", "potential", "total"]
    })
}

/// `plume.Momentum`: total linear and angular momentum.
pub fn momentum() -> Value {
    json!({
        "title": MOMENTUM,
        "description": "Total momentum of one articulation in world coordinates, angular about \
            the world origin (conserved when no gravity, joint or external force acts)",
        "type": "object",
        "properties": {
            "t": { "type": "number", "description": "Simulated time, s" },
            "linear": vector3("Σ mᵢ·ċᵢ, kg·m/s"),
            "angular": vector3("Σ (Iᵢ·ωᵢ + cᵢ × mᵢ·ċᵢ), kg·m²/s")
        },
        "required": ["t", "linear", "angular"]
    })
}

fn time(description: &str) -> Value {
    json!({
        "type": "object",
        "title": "time",
        "properties": {
            "sec": { "type": "integer", "minimum": 0 },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 }
        },
        "description": description
    })
}

fn duration(description: &str) -> Value {
    json!({
        "type": "object",
        "title": "duration",
        "properties": {
            "sec": { "type": "integer" },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 }
        },
        "description": description
    })
}

fn vector3(description: &str) -> Value {
    json!({
        "title": "foxglove.Vector3",
        "description": description,
        "type": "object",
        "properties": {
            "x": { "type": "number", "description": "x coordinate length" },
            "y": { "type": "number", "description": "y coordinate length" },
            "z": { "type": "number", "description": "z coordinate length" }
        },
        "required": ["x", "y", "z"]
    })
}

fn quaternion(description: &str) -> Value {
    json!({
        "title": "foxglove.Quaternion",
        "description": description,
        "type": "object",
        "properties": {
            "x": { "type": "number", "description": "x value" },
            "y": { "type": "number", "description": "y value" },
            "z": { "type": "number", "description": "z value" },
            "w": { "type": "number", "description": "w value" }
        },
        "required": ["x", "y", "z", "w"]
    })
}

fn pose(description: &str) -> Value {
    json!({
        "title": "foxglove.Pose",
        "description": description,
        "type": "object",
        "properties": {
            "position": vector3("Point denoting position in 3D space"),
            "orientation": quaternion("Quaternion denoting orientation in 3D space")
        },
        "required": ["position", "orientation"]
    })
}

fn color(description: &str) -> Value {
    json!({
        "title": "foxglove.Color",
        "description": description,
        "type": "object",
        "properties": {
            "r": { "type": "number", "description": "Red value between 0 and 1" },
            "g": { "type": "number", "description": "Green value between 0 and 1" },
            "b": { "type": "number", "description": "Blue value between 0 and 1" },
            "a": { "type": "number", "description": "Alpha value between 0 and 1" }
        },
        "required": ["r", "g", "b", "a"]
    })
}

/// `foxglove.FrameTransforms`.
pub fn frame_transforms() -> Value {
    json!({
        "title": FRAME_TRANSFORMS,
        "description": "An array of FrameTransform messages",
        "type": "object",
        "properties": {
            "transforms": {
                "type": "array",
                "items": {
                    "title": "foxglove.FrameTransform",
                    "description": "A transform between two reference frames in 3D space",
                    "type": "object",
                    "properties": {
                        "timestamp": time("Timestamp of transform"),
                        "parent_frame_id": { "type": "string", "description": "Name of the parent frame" },
                        "child_frame_id": { "type": "string", "description": "Name of the child frame" },
                        "translation": vector3("Translation component of the transform"),
                        "rotation": quaternion("Rotation component of the transform")
                    },
                    "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]
                },
                "description": "Array of transforms"
            }
        },
        "required": ["transforms"]
    })
}

fn primitive(title: &str, description: &str, extra: &[(&str, Value)], required: &[&str]) -> Value {
    let mut properties = serde_json::Map::new();
    properties.insert(
        "pose".into(),
        pose("Position of the center and orientation"),
    );
    properties.insert("size".into(), vector3("Size along each axis"));
    for (k, v) in extra {
        properties.insert((*k).into(), v.clone());
    }
    properties.insert("color".into(), color("Color"));
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
        "required": required
    })
}

fn array_of(items: Value, description: &str) -> Value {
    json!({ "type": "array", "items": items, "description": description })
}

/// `foxglove.SceneUpdate` (the parts plume writes; see the module doc).
pub fn scene_update() -> Value {
    let kv = json!({
        "title": "foxglove.KeyValuePair",
        "description": "A key with its associated value",
        "type": "object",
        "properties": {
            "key": { "type": "string", "description": "Key" },
            "value": { "type": "string", "description": "Value" }
        },
        "required": ["key", "value"]
    });
    let cube = primitive(
        "foxglove.CubePrimitive",
        "A primitive representing a cube or rectangular prism",
        &[],
        &["pose", "size", "color"],
    );
    let sphere = primitive(
        "foxglove.SpherePrimitive",
        "A primitive representing a sphere or ellipsoid",
        &[],
        &["pose", "size", "color"],
    );
    let scale = |d: &str| json!({ "type": "number", "description": d });
    let cylinder = primitive(
        "foxglove.CylinderPrimitive",
        "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
        &[
            ("bottom_scale", scale("0-1, ratio of the diameter of the cylinder's bottom face (min z) to the bottom of the bounding box")),
            ("top_scale", scale("0-1, ratio of the diameter of the cylinder's top face (max z) to the top of the bounding box")),
        ],
        &["pose", "size", "bottom_scale", "top_scale", "color"],
    );
    let unused = |d: &str| array_of(json!({ "type": "object" }), d);
    let entity = json!({
        "title": "foxglove.SceneEntity",
        "description": "A visual element in a 3D scene. An entity may be composed of multiple primitives which all share the same frame of reference.",
        "type": "object",
        "properties": {
            "timestamp": time("Timestamp of the entity"),
            "frame_id": { "type": "string", "description": "Frame of reference" },
            "id": { "type": "string", "description": "Identifier for the entity. A entity will replace any prior entity on the same topic with the same `id`." },
            "lifetime": duration("Length of time (relative to `timestamp`) after which the entity should be automatically removed. Zero value indicates the entity should remain visible until it is replaced or deleted."),
            "frame_locked": { "type": "boolean", "description": "Whether the entity should keep its location in the fixed frame (false) or follow the frame specified in `frame_id` as it moves relative to the fixed frame (true)" },
            "metadata": array_of(kv, "Additional user-provided metadata associated with the entity. Keys must be unique."),
            "arrows": unused("Arrow primitives"),
            "cubes": array_of(cube, "Cube primitives"),
            "spheres": array_of(sphere, "Sphere primitives"),
            "cylinders": array_of(cylinder, "Cylinder primitives"),
            "lines": unused("Line primitives"),
            "triangles": unused("Triangle list primitives"),
            "texts": unused("Text primitives"),
            "models": unused("Model primitives")
        },
        "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows",
            "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"]
    });
    let deletion = json!({
        "title": "foxglove.SceneEntityDeletion",
        "description": "Command to remove previously published entities",
        "type": "object",
        "properties": {
            "timestamp": time("Timestamp of the deletion. Only matching entities earlier than this timestamp will be deleted."),
            "type": {
                "title": "foxglove.SceneEntityDeletionType",
                "description": "Type of deletion action to perform",
                "oneOf": [
                    { "title": "MATCHING_ID", "const": 0, "description": "Delete the existing entity on the same topic that has the provided `id`" },
                    { "title": "ALL", "const": 1, "description": "Delete all existing entities on the same topic" }
                ]
            },
            "id": { "type": "string", "description": "Identifier which must match if `type` is `MATCHING_ID`." }
        },
        "required": ["timestamp", "type", "id"]
    });
    json!({
        "title": SCENE_UPDATE,
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": array_of(deletion, "Scene entities to delete"),
            "entities": array_of(entity, "Scene entities to add or replace")
        },
        "required": ["deletions", "entities"]
    })
}
