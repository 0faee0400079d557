"""World.record: the MCAP trace `plume run` writes, written while Python steps, read back
with an independent reader (PyPI's `mcap`)."""

import json
import subprocess

import pytest
from mcap.reader import make_reader

import plume
from support import DOUBLE, SCENES


def body(channel, data):
    """JSON decoded; the Foxglove SDK's protobuf messages as their bytes (the CLI's
    tests decode and check those against Foxglove's published schemas)."""
    return json.loads(data) if channel.message_encoding == "json" else bytes(data)


def read(path):
    """(messages as (topic, schema name, log time, body), metadata by name, summary)."""
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        messages = [
            (channel.topic, schema.name, message.log_time, body(channel, message.data))
            for schema, channel, message in reader.iter_messages()
        ]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return messages, metadata, summary


def cli_run(plume_cli, scene, out, steps):
    result = subprocess.run(
        [plume_cli, "run", str(scene), "--steps", str(steps), "-q", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    return result.returncode


def test_record_writes_the_same_trace_as_the_cli(plume_cli, tmp_path):
    steps = 120
    assert cli_run(plume_cli, DOUBLE, tmp_path / "cli.mcap", steps) == 0
    world = plume.load(str(DOUBLE))  # the same name as the CLI got: it is in the metadata
    with world.record(tmp_path / "py.mcap") as rec:
        world.step(steps)
    assert rec.closed and rec.frames == steps + 1

    cli_messages, cli_metadata, cli_summary = read(tmp_path / "cli.mcap")
    py_messages, py_metadata, py_summary = read(tmp_path / "py.mcap")
    assert py_metadata == cli_metadata
    assert py_metadata["plume.outcome"] == {"status": "completed", "detail": "", "frames": str(steps + 1)}
    # Same topics, log times and bodies, number for number (the same Rust writer
    # encodes the same f64 values).
    assert py_messages == cli_messages
    assert py_summary.statistics.channel_message_counts == cli_summary.statistics.channel_message_counts
    topics = {topic for topic, *_ in py_messages}
    assert topics == {"/joint_states", "/energy", "/momentum", "/tf", "/scene"}


@pytest.mark.parametrize("max_qdd", [None, 1e308])
def test_a_diverging_run_ends_the_trace_as_the_cli_does(plume_cli, tmp_path, max_qdd):
    # Explicit Euler on a joint spring with ω·dt ≈ 20 (k = 1e6 N·m/rad on I ≈ 0.67 kg·m²)
    # grows ~20× per step until q̈ overflows, after ~230 steps.
    text = (SCENES / "pendulum_45.toml").read_text()
    text = text.replace('"semi-implicit-euler"', '"explicit-euler"').replace(
        "q = 0.7853981633974483", "q = 0.7853981633974483\nstiffness = 1e6", 1
    )
    scene = tmp_path / "stiff.toml"
    scene.write_text(text)
    # Both runs end on the same step: the first over the default |q̈| bound (1e6, the
    # world's own in both), or with the bound out of the way the first non-finite one.
    cli = [plume_cli, "run", str(scene), "--steps", "1000", "-q", "-o", str(tmp_path / "cli.mcap")]
    if max_qdd is not None:
        cli += ["--max-qdd", str(max_qdd)]
    assert subprocess.run(cli, capture_output=True).returncode == 3  # exit code: diverged

    world = plume.load(str(scene))
    if max_qdd is not None:
        world.max_qdd = max_qdd
    with pytest.raises(plume.DivergenceError) as raised:
        with world.record(tmp_path / "py.mcap"):
            world.step(1000)
    if max_qdd is None:
        assert "exceeds the limit 1000000" in str(raised.value)
    else:
        assert raised.value.step > 100 and "is not finite" in str(raised.value)
    cli_messages, cli_metadata, _ = read(tmp_path / "cli.mcap")
    py_messages, py_metadata, _ = read(tmp_path / "py.mcap")
    assert py_metadata["plume.outcome"]["status"] == "diverged"
    assert py_metadata["plume.outcome"]["detail"] == str(raised.value)
    assert py_metadata == cli_metadata
    assert py_messages == cli_messages


def test_first_state_diverging_raises_from_record_and_leaves_a_finished_trace(tmp_path, double):
    double.qd = [1e200, 0.0]
    with pytest.raises(plume.DivergenceError):
        double.record(tmp_path / "t.mcap")
    messages, metadata, _ = read(tmp_path / "t.mcap")
    assert metadata["plume.outcome"]["status"] == "diverged"
    assert sum(topic == "/joint_states" for topic, *_ in messages) == 1
    double.qd = [0.0, 0.0]
    with double.record(tmp_path / "again.mcap"):  # nothing was left open
        double.step()


@pytest.mark.parametrize(
    "exception,status,detail",
    [
        (KeyboardInterrupt, "interrupted", "KeyboardInterrupt at t = 0.166667 s"),
        (ValueError("bad input"), "failed", "ValueError: bad input"),
    ],
)
def test_outcome_follows_the_exception(tmp_path, double, exception, status, detail):
    with pytest.raises(exception if isinstance(exception, type) else type(exception)):
        with double.record(tmp_path / "t.mcap"):
            double.step(10)
            raise exception
    _, metadata, _ = read(tmp_path / "t.mcap")
    assert metadata["plume.outcome"] == {"status": status, "detail": detail, "frames": "11"}


def test_recording_handle(tmp_path, double):
    path = tmp_path / "t.mcap"
    rec = double.record(path)
    assert rec.path == path and not rec.closed and rec.frames == 1
    assert "open" in repr(rec)
    double.step(5)
    assert rec.frames == 6
    with pytest.raises(RuntimeError, match="already recording"):
        double.record(tmp_path / "other.mcap")
    with pytest.raises(RuntimeError, match="cannot reset while recording"):
        double.reset()
    rec.close()
    assert rec.closed and rec.frames == 6 and "closed" in repr(rec)
    rec.close()  # closing twice does nothing
    double.reset()  # allowed again
    double.step(2)  # no trace: nothing written
    messages, metadata, _ = read(path)
    assert sum(topic == "/joint_states" for topic, *_ in messages) == 6
    assert metadata["plume.outcome"]["status"] == "completed"


def test_a_stale_recording_does_not_close_a_newer_one(tmp_path, double):
    first = double.record(tmp_path / "first.mcap")
    first.close()
    second = double.record(tmp_path / "second.mcap")
    first.close()
    with first:
        pass
    assert not second.closed
    double.step(3)
    second.close()
    assert second.frames == 4


def test_an_unwritable_path_raises_os_error(tmp_path, double):
    with pytest.raises(OSError, match="missing"):
        double.record(tmp_path / "missing" / "t.mcap")
    with double.record(tmp_path / "t.mcap"):  # the failed attempt left nothing open
        double.step()


def test_recording_a_long_run_writes_every_step(tmp_path, double):
    with double.record(tmp_path / "t.mcap") as rec:
        double.step(100)  # more than the inline threshold: the GIL-free path
        double.step()
    messages, _, _ = read(tmp_path / "t.mcap")
    times = [t for topic, _, t, _ in messages if topic == "/joint_states"]
    assert len(times) == rec.frames == 102
    assert times == sorted(times) and len(set(times)) == len(times)


def test_joint_states_of_a_free_root_then_hinges_follow_q_and_qd(tmp_path):
    # A free root followed by 1-dof joints: the first 7 entries are the root's
    # configuration (position only), the next 6 its velocity coordinates (no
    # position), then one entry per hinge with all four numbers; positions in entry
    # order are q and velocities are q̇, to the bit.
    from foxglove_schemas_protobuf.JointStates_pb2 import JointStates

    world = plume.load(str(SCENES / "arm.urdf"), floating_base=True)
    with world.record(tmp_path / "free.mcap"):
        world.step(5)
    messages, _, _ = read(tmp_path / "free.mcap")
    last = JointStates.FromString([body for topic, _, _, body in messages if topic == "/joint_states"][-1])
    kinds = [(j.HasField("position"), j.HasField("velocity")) for j in last.joints]
    hinges = world.nv - 6
    assert kinds == [(True, False)] * 7 + [(False, True)] * 6 + [(True, True)] * hinges
    assert [j.position for j in last.joints if j.HasField("position")] == list(world.q)
    assert [j.velocity for j in last.joints if j.HasField("velocity")] == list(world.qd)
    # The free root's velocity entries are named as World.dof_names names them.
    names = [j.name for j in last.joints if j.HasField("velocity")]
    assert names[:6] == list(world.dof_names)[:6] == [f"base_link.{s}" for s in ("vx", "vy", "vz", "wx", "wy", "wz")]
