"""`plume run --live`: the run served over Foxglove's WebSocket protocol on loopback,
read by an independent client (PyPI's `websockets`, the protocol spoken by hand) and
decoded with Foxglove's published protobuf schemas (`foxglove-schemas-protobuf`).

Every wait is bounded: the test stops by itself within about a minute whatever the
server does.
"""

import asyncio
import json
import re
import socket
import struct
import subprocess
import time

import pytest

websockets = pytest.importorskip("websockets")
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates  # noqa: E402
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate  # noqa: E402

from test_trace import SCENES, read  # noqa: E402

# Foxglove's WebSocket subprotocol as the SDK's server speaks it.
SUBPROTOCOL = "foxglove.sdk.v1"
# Server → client binary opcode of a message: u8 op, u32 subscription, u64 log time.
MESSAGE_DATA = 0x01


def start(plume, *args, cwd):
    """Start a live run on a free port; return the process and the port it printed."""
    child = subprocess.Popen(
        [plume, "run", *map(str, args), "--live", "--port", "0", "-q"],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = child.stderr.readline()  # the first thing a live run says is its URL
    match = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
    if match is None:
        child.kill()
        pytest.fail(f"no live-view URL on stderr: {line!r}")
    return child, int(match.group(1))


async def collect(port, topics, count, timeout=30.0):
    """Subscribe to `topics`; gather (topic, log time, payload) until `count` messages
    of the first topic arrived, or `timeout` s passed."""
    got = []
    async with asyncio.timeout(timeout):
        async with websockets.connect(
            f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], max_size=None, close_timeout=1
        ) as ws:
            assert ws.subprotocol == SUBPROTOCOL
            by_sub = {}
            while sum(1 for t, *_ in got if t == topics[0]) < count:
                frame = await ws.recv()
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg.get("op") == "advertise":
                        subs = []
                        for c in msg["channels"]:
                            if c["topic"] in topics and c["topic"] not in by_sub.values():
                                sid = len(by_sub) + 1
                                by_sub[sid] = c["topic"]
                                subs.append({"id": sid, "channelId": c["id"]})
                                assert c["encoding"] == "protobuf"
                        if subs:
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    continue
                op, sid, log_time = struct.unpack_from("<BIQ", frame)
                assert op == MESSAGE_DATA
                got.append((by_sub[sid], log_time, frame[13:]))
    return got


def test_a_live_run_streams_joint_states_with_advancing_times(plume, tmp_path):
    # 10 s of the double pendulum at 5× real time: about 2 s of wall time; we read
    # 40 joint states (about 0.1 s of it) and the scene, sent again to a late subscriber.
    child, port = start(
        plume, SCENES / "double_pendulum_45.toml", "--duration", "10", "--speed", "5", cwd=tmp_path
    )
    try:
        got = asyncio.run(collect(port, ["/joint_states", "/scene"], 40))
    finally:
        child.kill()
        child.communicate(timeout=20)
    states = [(t, JointStates.FromString(data)) for topic, t, data in got if topic == "/joint_states"]
    assert len(states) >= 40
    times = [t for t, _ in states]
    assert all(b > a for a, b in zip(times, times[1:])), "log times advance"
    assert [j.name for j in states[0][1].joints] == ["upper", "lower"]
    # The message's own timestamp is its log time (simulated time).
    t, first = states[0]
    assert first.timestamp.seconds * 10**9 + first.timestamp.nanos == t
    # The pendulum moves: positions change between the first and last state read.
    assert states[-1][1].joints[0].position != first.joints[0].position
    scenes = [SceneUpdate.FromString(data) for topic, _, data in got if topic == "/scene"]
    assert len(scenes) == 1 and [e.frame_id for e in scenes[0].entities] == ["upper", "lower"]


def test_a_live_run_at_real_time_keeps_pace_and_writes_the_trace_too(plume, tmp_path):
    # 1.5 s at real time takes at least 1.5 s of wall time; with --out the run also
    # leaves the full trace.
    out = tmp_path / "live.mcap"
    started = time.monotonic()
    child, _ = start(plume, SCENES / "pendulum_45.toml", "--duration", "1.5", "-o", out, cwd=tmp_path)
    _, stderr = child.communicate(timeout=30)
    wall = time.monotonic() - started
    assert child.returncode == 0, stderr
    assert wall >= 1.5
    summary, messages, metadata = read(out)
    assert sum(1 for topic, *_ in messages if topic == "/joint_states") == 91  # 90 steps + t = 0
    assert metadata["plume.outcome"]["status"] == "completed"


def test_bad_speed_is_bad_input(plume, tmp_path):
    r = subprocess.run(
        [plume, "run", SCENES / "pendulum_45.toml", "--live", "--speed", "fast"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "--speed" in r.stderr


def test_a_taken_port_fails_without_touching_the_trace_file(plume, tmp_path):
    # The port is taken: the run exits 1 before it creates (or truncates) --out.
    out = tmp_path / "keep.mcap"
    out.write_bytes(b"the user's file")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        r = subprocess.run(
            [plume, "run", SCENES / "pendulum_45.toml", "--live", "--port", str(port), "-o", out],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=30,
        )
    assert r.returncode == 1 and "live view" in r.stderr, r.stderr
    assert out.read_bytes() == b"the user's file"


def test_a_viewer_that_stops_reading_does_not_hold_the_end_of_the_run(plume, tmp_path):
    # A client connects, subscribes and then reads nothing more: the run still ends,
    # finishes its trace and exits within a few seconds of its last step.
    out = tmp_path / "idle.mcap"
    child, port = start(plume, SCENES / "chain_64.toml", "--duration", "1", "-o", out, cwd=tmp_path)

    async def idle():
        async with asyncio.timeout(30):
            async with websockets.connect(
                f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], max_size=None, close_timeout=1
            ) as ws:
                advertise = json.loads(await ws.recv())
                if advertise.get("op") != "advertise":  # serverInfo comes first
                    advertise = json.loads(await ws.recv())
                subs = [{"id": i + 1, "channelId": c["id"]} for i, c in enumerate(advertise["channels"])]
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                started = time.monotonic()
                while child.poll() is None and time.monotonic() - started < 25:
                    await asyncio.sleep(0.1)  # connected, reading nothing

    asyncio.run(idle())
    _, stderr = child.communicate(timeout=20)
    assert child.returncode == 0, stderr
    _, messages, metadata = read(out)
    assert metadata["plume.outcome"]["status"] == "completed"
    assert sum(1 for topic, *_ in messages if topic == "/joint_states") == 241  # 1 s at 1/240 + t = 0
