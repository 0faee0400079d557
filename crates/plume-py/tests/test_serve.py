"""World.serve: the run streamed live over Foxglove's WebSocket protocol on loopback
while Python steps it, read by an independent client (PyPI's `websockets`) and decoded
with Foxglove's published protobuf schemas. Every wait is bounded."""

import asyncio
import json
import struct
import threading
import time

import pytest

import plume
from support import DOUBLE

websockets = pytest.importorskip("websockets")
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates  # noqa: E402


def listen(port, topic, want, subscribed, out):
    """In a thread: subscribe to `topic`, set `subscribed`, then append decoded
    messages to `out` until `want` arrived (or 30 s passed)."""

    async def run():
        async with asyncio.timeout(30):
            async with websockets.connect(
                f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], close_timeout=1
            ) as ws:
                while len(out) < want:
                    frame = await ws.recv()
                    if isinstance(frame, str):
                        msg = json.loads(frame)
                        ids = [c["id"] for c in msg.get("channels", []) if c["topic"] == topic]
                        if msg.get("op") == "advertise" and ids:
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": ids[0]}]}))
                            subscribed.set()
                        continue
                    _, sub, log_time = struct.unpack_from("<BIQ", frame)
                    assert sub == 7
                    out.append((log_time, JointStates.FromString(frame[13:])))

    asyncio.run(run())


def test_serve_streams_the_steps_python_takes(tmp_path):
    world = plume.load(str(DOUBLE))
    got, subscribed = [], threading.Event()
    with world.serve(port=0, speed=20.0, path=tmp_path / "live.mcap") as live:
        assert live.port > 0 and live.url == f"ws://127.0.0.1:{live.port}"
        client = threading.Thread(target=listen, args=(live.port, "/joint_states", 30, subscribed, got))
        client.start()
        assert subscribed.wait(10), "the client saw /joint_states advertised"
        time.sleep(0.2)  # the server takes the subscription
        started = time.monotonic()
        world.step(120)  # 2 s simulated at 20× real time
        # The first step after the pause is due at once (a pause is not made up); the
        # other 119 are paced: 119 × (1/60 s) / 20 = 0.0992 s of wall time at least.
        assert time.monotonic() - started >= 0.099
        client.join(30)
    assert not client.is_alive()
    assert len(got) >= 30
    times = [t for t, _ in got]
    assert all(b > a for a, b in zip(times, times[1:])), "log times advance"
    assert [j.name for j in got[0][1].joints] == ["upper", "lower"]
    assert live.closed and live.path == tmp_path / "live.mcap" and live.frames == 121


def test_serve_checks_its_arguments():
    world = plume.load(str(DOUBLE))
    with pytest.raises(ValueError, match="speed"):
        world.serve(port=0, speed=0.0)
    with world.serve(port=0, speed=None) as live:
        assert live.path is None
        with pytest.raises(RuntimeError, match="already recording to ws://127.0.0.1"):
            world.record("other.mcap")
