//! The schemas plume writes by hand, one per topic that is not one of the Foxglove SDK's
//! typed messages (those carry the SDK's own protobuf schemas).
//!
//! plume's own types (`plume.Energy`, `plume.Momentum`) are flat JSON objects of
//! numbers so that Foxglove's Plot panel can address `/energy.total` and
//! `/momentum.angular.z` directly. `foxglove.RobotDescription` is the schema Foxglove
//! proposed for a robot file (in the foxglove-sdk repository, not yet released: the SDK
//! 0.30 has no type for it, nor the published schema packages): it follows that JSON
//! Schema (`url`, `data` as base64, `format`) field for field.

use serde_json::{json, Value};

/// Schema name of `/energy`.
pub const ENERGY: &str = "plume.Energy";
/// Schema name of `/momentum`.
pub const MOMENTUM: &str = "plume.Momentum";
/// Schema name of `/robot_description`.
pub const ROBOT_DESCRIPTION: &str = "foxglove.RobotDescription";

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

/// `foxglove.RobotDescription`: a robot description file, embedded.
pub fn robot_description() -> Value {
    json!({
        "title": ROBOT_DESCRIPTION,
        "description": "A robot description used to visualize an articulated 3D model. The description defines its own coordinate frames; the pose of each link is determined by the transform tree or by `foxglove.JointStates` messages.",
        "type": "object",
        "properties": {
            "url": { "type": "string", "description": "URL pointing to the robot description file. One of `url` or `data` should be non-empty. Relative resources referenced by the description, such as meshes, are resolved against this URL." },
            "data": { "type": "string", "contentEncoding": "base64", "description": "Embedded robot description. One of `url` or `data` should be non-empty. Because an embedded description has no location to resolve against, any resources it references, such as meshes, must use absolute URLs." },
            "format": { "type": "string", "description": "Robot description format.\n\nSupported values: `urdf` ([Unified Robot Description Format](https://wiki.ros.org/urdf/XML))." }
        },
        "required": ["url", "data", "format"]
    })
}
