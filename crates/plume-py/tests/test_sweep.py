"""plume.sweep: variations of one scene over worker processes or Ray, compared bit for
bit with a serial loop that steps each variation alone in a World."""

import sys

import numpy as np
import pytest

import plume
import plume.sweep
from support import DOUBLE

STEPS = 120
RECORD = ("q", "qd")


def variations():
    """Angles × integrators × two dt, one variation held at a τ that diverges, one with
    a τ row per step, one adaptive integrator and one implicit (each run alone)."""
    out = []
    for a in np.linspace(0.1, 2.5, 4):
        for integrator in ("semi-implicit-euler", "rk4"):
            out.append({"q": [a, -a / 2], "integrator": integrator})
            out.append({"q": [a, 0.3], "integrator": integrator, "dt": 1e-3})
    out.append({"tau": [1e9, 0.0]})  # |q̈| over the 1e6 bound at once
    rng = np.random.default_rng(4)
    out.append({"qd": [0.5, -0.5], "tau": rng.uniform(-1, 1, (STEPS, 2))})
    out.append({"q": [1.0, 1.0], "integrator": "dopri5"})
    # The implicit solve fails partway: a divergence that names no link or copy.
    out.append({"q": [2.5, -2.0], "integrator": "implicit-midpoint", "dt": 0.1})
    return out


def alone(v):
    """One variation stepped alone in a World: the reference."""
    w = plume.load(DOUBLE)
    if "dt" in v:
        w.dt = v["dt"]
    if "integrator" in v:
        w.integrator = v["integrator"]
    w.q = v.get("q", w.q)
    w.qd = v.get("qd", w.qd)
    tau = np.broadcast_to(np.asarray(v.get("tau", w.tau), dtype=float), (STEPS, 2))
    rows = {name: np.full((STEPS + 1, 2), np.nan) for name in RECORD}
    for name in RECORD:
        rows[name][0] = getattr(w, name)
    status = "completed"
    for t in range(STEPS):
        w.tau = tau[t]
        try:
            w.step()
        except plume.DivergenceError as e:
            status = str(e)
            break
        for name in RECORD:
            rows[name][t + 1] = getattr(w, name)
    return rows, status


@pytest.fixture(scope="module")
def reference():
    vs = variations()
    runs = [alone(v) for v in vs]
    out = {name: np.stack([r[name] for r, _ in runs]) for name in RECORD}
    out["status"] = [s for _, s in runs]
    return vs, out


def check_identical(got, want):
    assert got["status"] == want["status"]
    for name in RECORD:
        assert got[name].shape == (len(want["status"]), STEPS + 1, 2)
        # NaN rows (after a divergence) compare equal as NaN; every other bit must match.
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)


def test_the_reference_has_a_divergence_and_completions(reference):
    _, want = reference
    assert want["status"].count("completed") == len(want["status"]) - 2
    diverged = want["status"][16]
    assert diverged.startswith("step 0 (t = 0 s): link ") and "exceeds the limit" in diverged
    # Where the solve gives up depends on the Newton iteration (step 35 of 120 here).
    gave_up = want["status"][-1]
    assert gave_up.startswith("step ") and "implicit solve did not converge" in gave_up


@pytest.mark.parametrize("chunk", [None, 3])
def test_local_backend_is_the_serial_loop_bit_for_bit(reference, chunk):
    vs, want = reference
    got = plume.sweep.run(DOUBLE, vs, STEPS, backend="local", record=RECORD, chunk=chunk, workers=2)
    check_identical(got, want)


def test_toml_text_is_a_scene(reference):
    vs, want = reference
    got = plume.sweep.run(DOUBLE.read_text(), vs[:3], STEPS, record=RECORD, workers=1)
    assert got["status"] == want["status"][:3]
    np.testing.assert_array_equal(got["q"], want["q"][:3])


def test_ray_backend_is_the_serial_loop_bit_for_bit(reference):
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'plume[ray]')")
    vs, want = reference
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        got = plume.sweep.run(DOUBLE, vs, STEPS, backend="ray", record=RECORD, chunk=4)
    finally:
        ray.shutdown()
    check_identical(got, want)


def test_without_ray_the_ray_backend_is_an_import_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r'backend="ray" needs Ray: pip install "plume\[ray\]"'):
        plume.sweep.run(DOUBLE, [{}], 2, backend="ray")


@pytest.mark.parametrize(
    ("variation", "message"),
    [
        ({"v": [0.0, 0.0]}, r"variations\[0\]: unknown key 'v'"),
        ({"q": [0.0]}, r"variations\[0\]\.q: expected shape \(2,\), got \(1,\)"),
        ({"tau": np.zeros((3, 2))}, r"variations\[0\]\.tau: expected shape \(2,\) or \(4, 2\), got \(3, 2\)"),
        ({"dt": -1.0}, r"variations\[0\]\.dt: must be finite and > 0"),
        ({"integrator": "leapfrog"}, r"variations\[0\]\.integrator: unknown integrator"),
    ],
)
def test_bad_variations_are_value_errors_naming_the_field(variation, message):
    with pytest.raises(ValueError, match=message):
        plume.sweep.run(DOUBLE, [variation], 4)


def test_bad_arguments():
    with pytest.raises(ValueError, match="backend: expected 'local' or 'ray'"):
        plume.sweep.run(DOUBLE, [{}], 2, backend="dask")
    with pytest.raises(ValueError, match="steps: expected an integer ≥ 0"):
        plume.sweep.run(DOUBLE, [{}], -1)
    with pytest.raises(ValueError, match="record: unknown quantity 'x'"):
        plume.sweep.run(DOUBLE, [{}], 2, record=("x",))
    with pytest.raises(ValueError, match="chunk: expected an integer ≥ 1"):
        plume.sweep.run(DOUBLE, [{}], 2, chunk=0)


def test_ctrl_c_stops_a_local_sweep_with_the_result_so_far():
    import os
    import signal
    import threading
    import time

    # Eight chunks of ~minutes each: only Ctrl-C ends this within the test. A real
    # SIGINT to this process, as a terminal's Ctrl-C sends (interrupt_main would not
    # wake the wait for the workers).
    vs = [{"q": [0.1 * k, 0.0], "dt": 1e-3} for k in range(8)]
    timer = threading.Timer(2.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt) as raised:
        plume.sweep.run(DOUBLE, vs, 10**8, record=(), chunk=1, workers=2)
    timer.cancel()
    assert time.monotonic() - started < 15
    assert raised.value.partial["status"] == ["not run"] * 8
