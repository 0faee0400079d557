"""The `plume` CLI's MCAP traces, read by an independent reader: the `mcap` package
from PyPI (no plume code on the reading side), with every Foxglove-schema message
decoded by the protobuf schemas Foxglove publishes (`foxglove-schemas-protobuf`) and
checked against the schema the trace itself carries.

Run with `python3 -m pytest crates/plume-cli/tests/python` (needs `pip install mcap
mcap-protobuf-support foxglove-schemas-protobuf websockets`). The binary is built with
cargo unless PLUME_BIN names one.
"""

import json
import math
import signal
import subprocess
import time
from pathlib import Path

import pytest
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf.json_format import MessageToDict
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

REPO = Path(__file__).resolve().parents[4]
SCENES = REPO / "scenes"


def run(plume, *args, cwd):
    return subprocess.run([plume, *map(str, args)], cwd=cwd, capture_output=True, text=True)


# Foxglove's published schemas, by schema name.
PUBLISHED = {
    "foxglove.FrameTransforms": FrameTransforms,
    "foxglove.JointStates": JointStates,
    "foxglove.SceneUpdate": SceneUpdate,
}


def joint_states(msg):
    """A `foxglove.JointStates` as per-coordinate lists: `name` and `velocity`,
    `acceleration`, `effort` from the entries that have a velocity; `position` from
    those that have a position, and their names as `position_name` where they differ
    (ball and free joints)."""
    moving = [j for j in msg.joints if j.HasField("velocity")]
    placed = [j for j in msg.joints if j.HasField("position")]
    out = {
        "t": msg.timestamp.seconds + msg.timestamp.nanos * 1e-9,
        "name": [j.name for j in moving],
        "position": [j.position for j in placed],
        "velocity": [j.velocity for j in moving],
        "acceleration": [j.acceleration for j in moving],
        "effort": [j.effort for j in moving],
    }
    if [j.name for j in placed] != out["name"]:
        out["position_name"] = [j.name for j in placed]
    return out


def decode(schema, channel, data, embedded):
    """A message's body: JSON as it is; protobuf decoded with Foxglove's published
    schema, after checking that it holds nothing that schema does not know (it
    re-encodes to the same bytes) and that the schema carried in the trace decodes it
    the same way."""
    if channel.message_encoding == "json":
        assert schema.encoding == "jsonschema"
        return json.loads(data)
    assert channel.message_encoding == "protobuf" and schema.encoding == "protobuf"
    msg = PUBLISHED[schema.name].FromString(data)
    assert msg.SerializeToString() == data, schema.name
    own = embedded.decoder_for("protobuf", schema)(data)
    as_dict = lambda m: MessageToDict(m, preserving_proto_field_name=True)
    assert as_dict(own) == as_dict(msg), schema.name
    if schema.name == "foxglove.JointStates":
        return joint_states(msg)
    return MessageToDict(msg, preserving_proto_field_name=True, always_print_fields_with_no_presence=True)


def read(path):
    """(summary, messages as (topic, schema name, log time, body), metadata by name)."""
    embedded = DecoderFactory()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        messages = [
            (channel.topic, schema.name, message.log_time, decode(schema, channel, message.data, embedded))
            for schema, channel, message in reader.iter_messages()
        ]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return summary, messages, metadata


def double_pendulum_qdd(q1, q2, g=9.81):
    """q̈ at rest of the thesis double pendulum (two unit cubes, mass 1, inertia 1/6
    about the com, com 0.7071 m below each joint, joints 1.4142 m apart), from the
    planar two-link equations M(q)·q̈ + G(q) = 0 solved by hand."""
    m, inertia, c, length = 1.0, 1.0 / 6.0, math.sqrt(0.5), math.sqrt(2.0)
    m22 = inertia + m * c * c
    m12 = m22 + m * length * c * math.cos(q2)
    m11 = 2 * m22 + m * length * length + 2 * m * length * c * math.cos(q2)
    g2 = m * c * g * math.sin(q1 + q2)
    g1 = (m * c + m * length) * g * math.sin(q1) + g2
    det = m11 * m22 - m12 * m12
    return [-(m22 * g1 - m12 * g2) / det, -(m11 * g2 - m12 * g1) / det]


def test_topics_schemas_counts_metadata_and_first_message(plume, tmp_path):
    out = tmp_path / "double.mcap"
    steps = 120
    result = run(plume, "run", SCENES / "double_pendulum_45.toml", "--steps", steps, "-q", "-o", out, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    summary, messages, metadata = read(out)

    topics = {c.topic: (summary.schemas[c.schema_id], c) for c in summary.channels.values()}
    assert {t: s.name for t, (s, _) in topics.items()} == {
        "/joint_states": "foxglove.JointStates",
        "/energy": "plume.Energy",
        "/momentum": "plume.Momentum",
        "/tf": "foxglove.FrameTransforms",
        "/scene": "foxglove.SceneUpdate",
    }
    for schema, channel in topics.values():
        if schema.name.startswith("plume."):
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            assert json.loads(schema.data)["title"] == schema.name
        else:
            assert schema.encoding == "protobuf" and channel.message_encoding == "protobuf"
    counts = {summary.channels[i].topic: n for i, n in summary.statistics.channel_message_counts.items()}
    assert counts == {
        "/joint_states": steps + 1,
        "/energy": steps + 1,
        "/momentum": steps + 1,
        "/tf": steps + 1,
        "/scene": 1,
    }

    first = next(body for topic, _, t, body in messages if topic == "/joint_states")
    assert first["t"] == 0.0 and first["name"] == ["upper", "lower"]
    assert first["position"] == [math.pi / 4, 0.0] and first["velocity"] == [0.0, 0.0]
    # Hand-derived equations against the engine: agreement to round-off.
    for got, want in zip(first["acceleration"], double_pendulum_qdd(math.pi / 4, 0.0)):
        assert abs(got - want) < 1e-12 * abs(want)

    times = [t for topic, _, t, _ in messages if topic == "/joint_states"]
    assert times == sorted(times) and times[0] == 0
    assert abs(times[-1] - steps / 60 * 1e9) < 1e3  # log time is simulated time, in ns

    tf = next(body for topic, _, _, body in messages if topic == "/tf")
    assert [(x["parent_frame_id"], x["child_frame_id"]) for x in tf["transforms"]] == [
        ("world", "upper"),
        ("upper", "lower"),
    ]
    assert metadata["plume"]["scene"] == (SCENES / "double_pendulum_45.toml").read_text()
    assert metadata["plume"]["integrator"] == "semi-implicit-euler"
    assert metadata["plume.outcome"]["status"] == "completed"


def test_a_diverged_run_leaves_a_valid_trace(plume, tmp_path):
    out = tmp_path / "div.mcap"
    scene = SCENES / "double_pendulum_135.toml"
    result = run(plume, "run", scene, "--dt", "0.5", "--steps", "100000", "-q", "-o", out, cwd=tmp_path)
    assert result.returncode == 3, result.stderr
    assert "diverged" in result.stderr
    _, messages, metadata = read(out)
    assert metadata["plume.outcome"]["status"] == "diverged"
    states = [body for topic, _, _, body in messages if topic == "/joint_states"]
    assert len(states) >= 2
    assert all(math.isfinite(x) for s in states for x in s["position"] + s["velocity"])


def test_sigint_leaves_a_valid_trace(plume, tmp_path):
    out = tmp_path / "long.mcap"
    scene = SCENES / "chain_64.toml"
    child = subprocess.Popen(
        [plume, "run", str(scene), "--steps", "100000000", "--log-every", "10", "-q", "-o", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 20
    while not out.exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.4)
    child.send_signal(signal.SIGINT)
    _, stderr = child.communicate(timeout=20)
    assert child.returncode == 130, stderr
    _, messages, metadata = read(out)
    assert metadata["plume.outcome"]["status"] == "interrupted"
    assert sum(1 for topic, *_ in messages if topic == "/joint_states") >= 2


def test_floating_joints_name_every_coordinate(plume, tmp_path):
    # A free box: /joint_states.name labels the 6 velocity coordinates, position_name
    # the 7 configuration ones (position, then the quaternion x, y, z, w); /tf moves it.
    out = tmp_path / "box.mcap"
    r = run(plume, "run", SCENES / "tumbling_box.toml", "--steps", "20", "-o", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    _, messages, _ = read(out)
    states = [body for topic, _, _, body in messages if topic == "/joint_states"]
    assert states[0]["name"] == ["box.vx", "box.vy", "box.vz", "box.wx", "box.wy", "box.wz"]
    assert states[0]["position_name"] == ["box.x", "box.y", "box.z", "box.qx", "box.qy", "box.qz", "box.qw"]
    last = states[-1]
    assert len(last["position"]) == 7 and len(last["velocity"]) == 6
    assert abs(math.hypot(*last["position"][3:]) - 1.0) < 1e-12
    tf = [body for topic, _, _, body in messages if topic == "/tf"]
    box = [t for t in tf[-1]["transforms"] if t["child_frame_id"] == "box"][0]
    first = [t for t in tf[0]["transforms"] if t["child_frame_id"] == "box"][0]
    assert box["rotation"] != first["rotation"]
    # No force acts on the box: /momentum holds its initial value while the box tumbles
    # (RK4 at the scene's dt conserves it to ~1e-8 relative over 20 s in the Rust
    # tests; 20 steps stay far inside 1e-9 of the largest component).
    momenta = [body for topic, _, _, body in messages if topic == "/momentum"]
    assert len(momenta) == len(states)
    l0 = [momenta[0]["angular"][k] for k in "xyz"]
    assert max(abs(x) for x in l0) > 0.01  # the box spins: |L| ≈ 0.07 kg·m²/s
    for m in momenta:
        assert all(abs(m["angular"][k] - l0[i]) < 1e-9 * max(abs(x) for x in l0) for i, k in enumerate("xyz"))
        assert all(m["linear"][k] == 0.0 for k in "xyz")


def test_mimic_joints_are_in_joint_states_and_tf(plume, tmp_path):
    # The Panda's right finger mimics its left one: no dof, but a joint of the trace,
    # exactly at its leader's position, velocity and acceleration, with no effort of
    # its own; /tf moves its frame.
    out = tmp_path / "panda.mcap"
    r = run(plume, "run", SCENES / "panda_grip.toml", "--steps", "60", "-o", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    _, messages, _ = read(out)
    states = [body for topic, _, _, body in messages if topic == "/joint_states"]
    names = states[0]["name"]
    assert names[-2:] == ["panda_leftfinger", "panda_rightfinger"] and len(names) == 9
    for s in states:
        for key in ("position", "velocity", "acceleration"):
            assert s[key][-1] == s[key][-2], key
        assert s["effort"][-1] == 0.0 and s["effort"][-2] == -5.0
    assert states[-1]["position"][-1] < states[0]["position"][-1]  # closing
    tf = [body for topic, _, _, body in messages if topic == "/tf"]
    right = lambda frame: [t for t in frame["transforms"] if t["child_frame_id"] == "panda_rightfinger"][0]
    assert right(tf[-1])["translation"] != right(tf[0])["translation"]


def test_a_urdf_trace_carries_the_robot_file(plume, tmp_path):
    # /robot_description holds the URDF itself (base64 in `data`, as JSON carries
    # bytes), valid against the foxglove.RobotDescription schema the trace carries (a
    # copy of the one Foxglove proposed; no released package has it to check against).
    import base64

    import jsonschema
    out = tmp_path / "arm.mcap"
    r = run(plume, "run", SCENES / "arm.urdf", "--steps", "5", "-o", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    summary, messages, _ = read(out)
    robots = [body for topic, _, _, body in messages if topic == "/robot_description"]
    assert len(robots) == 1
    (schema,) = [s for s in summary.schemas.values() if s.name == "foxglove.RobotDescription"]
    jsonschema.validate(robots[0], json.loads(schema.data))
    assert robots[0]["format"] == "urdf" and robots[0]["url"] == ""
    assert base64.b64decode(robots[0]["data"]).decode() == (SCENES / "arm.urdf").read_text()
    # A TOML scene has no robot file.
    out = tmp_path / "double.mcap"
    assert run(plume, "run", SCENES / "double_pendulum_45.toml", "--steps", "1", "-o", out, cwd=tmp_path).returncode == 0
    assert all(topic != "/robot_description" for topic, *_ in read(out)[1])
