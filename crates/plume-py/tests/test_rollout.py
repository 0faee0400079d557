"""Batch.rollout and plume.rollout: T steps in one call, τ in and the states out.

A rollout must give exactly (bit for bit) what the same loop of `tau = …; step(); read`
gives, since it runs the same steps on the same state; the tests compare with that loop.
"""

import _thread
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import plume
from support import DOUBLE

COUNT, NV = 5, 2


def random_tau(steps, count=COUNT, seed=1):
    return np.random.default_rng(seed).uniform(-2.0, 2.0, size=(steps, count, NV))


def looped(batch, tau, record):
    """What Batch.rollout returns, by a Python loop of per-step assignments."""
    rows = {name: [getattr(batch, name)] for name in record}
    for t in range(len(tau)):
        batch.tau = tau[t]
        batch.step()
        for name in record:
            rows[name].append(getattr(batch, name))
    return {name: np.array(v) for name, v in rows.items()}


def test_a_rollout_is_the_loop_of_steps_bit_for_bit():
    tau = random_tau(40)
    record = ("q", "qd", "qdd", "tau")
    batch, reference = plume.Batch(DOUBLE, COUNT), plume.Batch(DOUBLE, COUNT)
    # Start away from the scene's state, so that row 0 is the batch's own.
    for b in (batch, reference):
        b.qd = np.linspace(-1.0, 1.0, COUNT * NV).reshape(COUNT, NV)
        b.step(3)
    got = batch.rollout(tau, record=record)
    want = looped(reference, tau, record)
    assert set(got) == set(record)
    for name in record:
        assert got[name].shape == (41, COUNT, NV) and got[name].dtype == np.float64
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)
    # The batch ends in the last state, with τ at the last row.
    np.testing.assert_array_equal(batch.q, got["q"][-1])
    np.testing.assert_array_equal(batch.tau, tau[-1])
    assert batch.time == reference.time


def test_held_tau_and_the_default_record():
    batch, reference = plume.Batch(DOUBLE, COUNT), plume.Batch(DOUBLE, COUNT)
    held = random_tau(1)[0]
    got = batch.rollout(held, steps=25)
    assert sorted(got) == ["q", "qd"]
    want = looped(reference, np.broadcast_to(held, (25, COUNT, NV)), ("q", "qd"))
    for name in ("q", "qd"):
        np.testing.assert_array_equal(got[name], want[name])
    # Fortran order and another dtype are converted, with the same result.
    again = plume.Batch(DOUBLE, COUNT).rollout(np.asfortranarray(held).astype(np.float32), steps=3)
    np.testing.assert_array_equal(
        again["q"], plume.Batch(DOUBLE, COUNT).rollout(held.astype(np.float32).astype(np.float64), steps=3)["q"]
    )


@pytest.mark.parametrize(
    ("tau", "steps", "message"),
    [
        (np.zeros((COUNT, NV)), None, r"steps: required when tau is held \(shape \(5, 2\)\)"),
        (np.zeros((4, COUNT, NV)), 5, "steps: 5 does not match tau's 4 rows"),
        (np.zeros((4, COUNT, 3)), None, r"tau: expected an array of shape \(T, 5, 2\) or \(5, 2\), got shape \(4, 5, 3\)"),
        (np.zeros(NV), 3, r"tau: expected an array of shape \(T, 5, 2\) or \(5, 2\), got shape \(2,\)"),
        (np.zeros((COUNT, NV)), -1, r"steps: must be ≥ 0 \(got -1\)"),
    ],
)
def test_bad_arguments_are_value_errors_naming_the_field(tau, steps, message):
    batch = plume.Batch(DOUBLE, COUNT)
    with pytest.raises(ValueError, match=message):
        batch.rollout(tau, steps=steps)
    assert batch.time == 0.0


def test_bad_tau_values_and_record_names():
    batch = plume.Batch(DOUBLE, COUNT)
    tau = np.zeros((3, COUNT, NV))
    tau[2, 4, 1] = np.nan
    with pytest.raises(ValueError, match=r"tau\[2, 4, 1\]: not finite \(NaN\)"):
        batch.rollout(tau)
    with pytest.raises(ValueError, match="record: unknown quantity 'v'"):
        batch.rollout(tau[:1], record=("q", "v"))
    with pytest.raises(TypeError, match="record: expected a sequence of names"):
        batch.rollout(tau[:1], record=3)
    assert batch.time == 0.0
    # A single name is a record of one.
    assert list(batch.rollout(np.zeros((2, COUNT, NV)), record="qdd")) == ["qdd"]


def test_a_diverging_copy_is_named_and_the_finished_rows_are_kept():
    tau = random_tau(10)
    tau[6:, 3, 0] = 1e300  # copy 3 blows up at step 6
    batch = plume.Batch(DOUBLE, COUNT)
    with pytest.raises(plume.DivergenceError) as raised:
        batch.rollout(tau, record=("q", "qd"))
    e = raised.value
    assert e.copy == 3 and e.link == "upper" and e.step == 6
    assert str(e).startswith("copy 3: step 6")
    # Rows 0..6 are valid: the initial state and six steps; the batch is at row 6.
    assert e.rows_valid == 7
    assert e.rollout["q"].shape == (7, COUNT, NV)
    np.testing.assert_array_equal(batch.q, e.rollout["q"][-1])
    reference = plume.Batch(DOUBLE, COUNT)
    np.testing.assert_array_equal(e.rollout["q"], looped(reference, tau[:6], ("q",))["q"])
    # Batch.step names the copy too.
    with pytest.raises(plume.DivergenceError, match="^copy 3: ") as raised:
        batch.step()
    assert raised.value.copy == 3


def test_ctrl_c_stops_a_rollout_with_the_rows_so_far():
    batch = plume.Batch(DOUBLE, 64)
    held = np.zeros((64, NV))
    steps = 10**7  # minutes of work: only Ctrl-C ends it within the test
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt) as raised:
        batch.rollout(held, steps=steps, record=("q",))
    timer.cancel()
    assert time.monotonic() - started < 5.0
    e = raised.value
    assert 1 < e.rows_valid < steps + 1
    assert e.rollout["q"].shape == (e.rows_valid, 64, NV)
    np.testing.assert_array_equal(batch.q, e.rollout["q"][-1])
    assert batch.time == pytest.approx((e.rows_valid - 1) * batch.dt, rel=1e-9)


def test_progress_shows_a_tqdm_bar(capsys):
    pytest.importorskip("tqdm")
    plume.Batch(DOUBLE, 2).rollout(np.zeros((2, NV)), steps=50, progress=True)
    err = capsys.readouterr().err
    assert "rollout" in err and "50/50" in err


def test_plume_rollout_of_one_world():
    tau = random_tau(30, count=1)[:, 0]
    world, reference = plume.load(DOUBLE), plume.load(DOUBLE)
    got = plume.rollout(world, tau, record=("q", "qd", "qdd"))
    rows = {"q": [reference.q], "qd": [reference.qd], "qdd": [reference.qdd]}
    for t in range(30):
        reference.tau = tau[t]
        reference.step()
        for name in rows:
            rows[name].append(getattr(reference, name))
    for name, v in rows.items():
        assert got[name].shape == (31, NV)
        np.testing.assert_array_equal(got[name], np.array(v), err_msg=name)
    np.testing.assert_array_equal(world.q, got["q"][-1])
    # From a path: a fresh world; held τ with steps.
    from_path = plume.rollout(DOUBLE, np.zeros(NV), steps=4)
    np.testing.assert_array_equal(from_path["q"], plume.load(DOUBLE).rollout(np.zeros(NV), steps=4)["q"])
    with pytest.raises(ValueError, match=r"tau: expected an array of shape \(T, 2\) or \(2,\)"):
        plume.rollout(world, np.zeros((3, 1, NV)))


def test_a_world_rollout_refuses_an_open_recording(tmp_path):
    world = plume.load(DOUBLE)
    with world.record(tmp_path / "t.mcap"):
        with pytest.raises(RuntimeError, match="a recording is open"):
            world.rollout(np.zeros(NV), steps=2)


MEMORY_LIMITED = """
import resource, sys
import numpy as np
import plume
limit = 3 * 2**30
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
for make in (lambda: plume.Batch(sys.argv[1], 10**8),
             lambda: plume.Batch(sys.argv[1], 1000).rollout(np.zeros((1000, 2)), steps=10**6)):
    try:
        make()
    except MemoryError as e:
        print("MemoryError:", e)
    else:
        print("built")
print(plume.Batch(sys.argv[1], 1000).rollout(np.zeros((1000, 2)), steps=10)["q"].shape)
"""


def test_too_large_for_memory_is_a_memory_error_not_an_abort():
    # A 3 GiB address-space limit: 10⁸ copies would need ~200 GB, the rollout's q alone
    # 16 GB. Both must raise MemoryError and leave the process able to go on.
    run = subprocess.run(
        [sys.executable, "-c", MEMORY_LIMITED, str(DOUBLE)], capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0].startswith("MemoryError: 100000000 copies of 2 links need about"), lines
    assert lines[1].startswith("MemoryError: rollout: recording q for 1000001 rows"), lines
    assert lines[2] == "(11, 1000, 2)"
