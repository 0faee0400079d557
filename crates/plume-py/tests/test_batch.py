"""plume.Batch: copies of one scene stepped together, state as (count, dof) arrays."""

import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import plume
from support import DOUBLE

# Each copy must follow the one-articulation World. plume-core steps copies of one
# topology in SIMD lanes with the same operations in the same order as the scalar path,
# so today they agree bit for bit; 1e-12 rad over 100 steps of the chaotic pendulum
# still pins any real difference (a wrong lane is off by 1e-3 or more).
LANE_TOLERANCE = 1e-12


def world_at(q, qd=(0.0, 0.0), tau=(0.0, 0.0)):
    world = plume.load(DOUBLE)
    world.q, world.qd, world.tau = q, qd, tau
    return world


def test_construction_from_path_world_or_text():
    for scene in (DOUBLE, str(DOUBLE), plume.load(DOUBLE)):
        batch = plume.Batch(scene, 3)
        assert (batch.count, batch.dof, len(batch)) == (3, 2, 3)
        assert batch.joint_names == ["upper", "lower"]
        assert batch.dt == 1 / 60 and batch.integrator == "semi-implicit-euler"
        np.testing.assert_array_equal(batch.q, [[math.pi / 4, 0.0]] * 3)
    batch = plume.Batch.from_toml(DOUBLE.read_text(), 2)
    assert batch.count == 2 and "count=2" in repr(batch)
    # A World gives its scene, at the scene's initial state, not the world's state.
    moved = plume.load(DOUBLE)
    moved.step(10)
    np.testing.assert_array_equal(plume.Batch(moved, 1).q, [[math.pi / 4, 0.0]])


def test_bad_construction_arguments():
    for count in (0, -1):
        with pytest.raises(ValueError, match="count: must be ≥ 1"):
            plume.Batch(DOUBLE, count)
    with pytest.raises(TypeError, match="scene: expected a scene file path"):
        plume.Batch(3.5, 2)


def test_state_arrays_have_shape_count_by_dof():
    batch = plume.Batch(DOUBLE, 4)
    for name in ("q", "qd", "qdd", "tau"):
        value = getattr(batch, name)
        assert value.shape == (4, 2) and value.dtype == np.float64
    energy = batch.energy()
    assert energy.shape == (4, 2)
    np.testing.assert_array_equal(energy, [plume.load(DOUBLE).energy()] * 4)


def test_every_copy_follows_its_own_world():
    rng = np.random.default_rng(7)
    count = 9  # two full lanes of four and a remainder
    q0, qd0, tau0 = (rng.uniform(-1, 1, (count, 2)) for _ in range(3))
    batch = plume.Batch(DOUBLE, count)
    batch.q, batch.qd, batch.tau = q0, qd0, tau0
    np.testing.assert_array_equal(batch.q, q0)
    np.testing.assert_array_equal(batch.qd, qd0)
    np.testing.assert_array_equal(batch.tau, tau0)
    batch.step(100)
    assert batch.time == pytest.approx(100 / 60, rel=1e-12)
    for i in range(count):
        world = world_at(q0[i], qd0[i], tau0[i])
        world.step(100)
        np.testing.assert_allclose(batch.q[i], world.q, rtol=0, atol=LANE_TOLERANCE)
        np.testing.assert_allclose(batch.qd[i], world.qd, rtol=0, atol=LANE_TOLERANCE)
        np.testing.assert_allclose(batch.qdd[i], world.qdd, rtol=0, atol=LANE_TOLERANCE)
        np.testing.assert_allclose(batch.energy()[i], world.energy(), rtol=0, atol=LANE_TOLERANCE)


def test_forward_and_reset():
    batch = plume.Batch(DOUBLE, 3)
    batch.q = [[0.1, 0.0], [0.2, 0.0], [0.3, 0.0]]
    batch.forward()
    assert batch.time == 0.0
    for i, q1 in enumerate((0.1, 0.2, 0.3)):
        world = world_at([q1, 0.0])
        world.forward()
        np.testing.assert_allclose(batch.qdd[i], world.qdd, rtol=0, atol=LANE_TOLERANCE)
    batch.dt, batch.integrator = 0.01, "rk4"
    batch.step(5)
    batch.reset()
    np.testing.assert_array_equal(batch.q, [[math.pi / 4, 0.0]] * 3)
    assert batch.time == 0.0 and (batch.dt, batch.integrator) == (0.01, "rk4")


def test_a_single_row_is_given_to_every_copy():
    batch = plume.Batch(DOUBLE, 3)
    batch.qd = [0.5, -0.5]
    np.testing.assert_array_equal(batch.qd, [[0.5, -0.5]] * 3)


@pytest.mark.parametrize("value", [np.zeros((2, 2)), np.zeros((3, 3)), np.zeros(3), np.zeros((3, 2, 1)), 0.0])
def test_wrong_shapes_raise_value_error(value):
    batch = plume.Batch(DOUBLE, 3)
    with pytest.raises(ValueError, match=r"q: expected an array of shape \(3, 2\) or \(2,\)"):
        batch.q = value
    np.testing.assert_array_equal(batch.q, [[math.pi / 4, 0.0]] * 3)


def test_non_finite_values_raise_value_error():
    batch = plume.Batch(DOUBLE, 2)
    with pytest.raises(ValueError, match=r"tau\[3\]: not finite"):
        batch.tau = [[0.0, 0.0], [0.0, math.inf]]


def test_step_count_and_settings():
    batch = plume.Batch(DOUBLE, 2)
    batch.step(0)
    assert batch.time == 0.0
    with pytest.raises(ValueError, match="n: must be ≥ 0"):
        batch.step(-3)
    with pytest.raises(ValueError, match="dt: must be finite and > 0"):
        batch.dt = 0.0
    with pytest.raises(ValueError, match="unknown integrator"):
        batch.integrator = "leapfrog"
    batch.max_qdd = 1.0
    assert batch.max_qdd == 1.0
    with pytest.raises(plume.DivergenceError, match="exceeds the limit"):
        batch.step()


def test_divergence_of_one_copy_stops_all_and_keeps_the_state():
    batch = plume.Batch(DOUBLE, 4)
    batch.step(2)
    qd = batch.qd
    qd[2] = [1e200, 0.0]
    batch.qd = qd
    q = batch.q
    with pytest.raises(plume.DivergenceError) as raised:
        batch.step(5)
    assert raised.value.step == 2 and raised.value.link == "upper"
    np.testing.assert_array_equal(batch.q, q)
    assert batch.time == pytest.approx(2 / 60, rel=1e-12)


def test_step_releases_the_gil():
    batch = plume.Batch(DOUBLE, 1024)
    batch.dt = 1e-3
    batch.step(100)  # the first steps build the groups; time the ones after
    started = time.perf_counter()
    batch.step(100)
    steps = max(100, int(100 * 0.4 / (time.perf_counter() - started)))  # ~0.4 s of stepping
    # A loaded machine can make the calibration off by several times: until one call
    # lasts 0.1 s, run longer calls (the check needs a call long enough that a GIL held
    # through it would show as a gap of its length).
    for _ in range(6):
        gaps = []
        done = threading.Event()
        call = []

        def run():
            begin = time.perf_counter()
            batch.step(steps)
            call.append(time.perf_counter() - begin)
            done.set()

        worker = threading.Thread(target=run)
        last = time.perf_counter()
        worker.start()
        while not done.is_set():
            now = time.perf_counter()
            gaps.append(now - last)
            last = now
        worker.join()
        if call[0] > 0.1:
            break
        steps *= 4
    # Holding the GIL, the worker would freeze this loop for the whole call (one gap of
    # ~call). Without it, the loop only waits for Python's thread switch interval
    # (5 ms) and the worker's brief GIL visits between its 50 ms slices.
    assert call[0] > 0.1, call
    assert max(gaps) < 0.5 * call[0], (max(gaps), call[0])
    assert len(gaps) > 1000


def test_path_like_is_accepted():
    class Where:
        def __fspath__(self):
            return str(DOUBLE)

    assert plume.Batch(Where(), 1).count == 1
    assert plume.load(Where()).dof == 2
    assert plume.Batch(Path(DOUBLE), 1).dof == 2


def test_threads_give_the_bits_of_one_thread():
    # 1200 double pendulums, 2400 links: enough that a step goes to the threads
    # (plume-core's tests/threads.rs checks that it does, and the bits, per integrator).
    rng = np.random.default_rng(5)
    q0, qd0 = rng.uniform(-2, 2, (1200, 2)), rng.uniform(-2, 2, (1200, 2))
    runs = {}
    for threads in (1, 2):
        batch = plume.Batch(DOUBLE, 1200, threads=threads)
        assert batch.threads == threads
        batch.q, batch.qd = q0, qd0
        batch.step(50)
        runs[threads] = (batch.q, batch.qd, batch.qdd)
        batch.reset()
        assert batch.threads == threads  # reset keeps it, as it keeps dt
    for one, two in zip(runs[1], runs[2]):
        np.testing.assert_array_equal(one, two)
    batch = plume.Batch.from_toml(DOUBLE.read_text(), 2, threads=3)
    assert batch.threads == 3
    batch.threads = 1
    assert batch.threads == 1
    assert plume.Batch(DOUBLE, 2).threads >= 1


@pytest.mark.parametrize("bad", [0, -2])
def test_a_bad_thread_count_is_a_value_error(bad):
    with pytest.raises(ValueError, match=rf"threads: must be ≥ 1 \(got {bad}\)"):
        plume.Batch(DOUBLE, 2, threads=bad)
    batch = plume.Batch(DOUBLE, 2)
    with pytest.raises(ValueError, match="threads: must be ≥ 1"):
        batch.threads = bad
