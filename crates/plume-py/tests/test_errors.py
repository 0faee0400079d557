"""Errors: bad scenes say what the CLI says, divergence is a DivergenceError that names
the step and link, and no Rust panic reaches Python whatever the input."""

import math
import subprocess

import numpy as np
import pytest

import plume
from support import DOUBLE, SCENES

BASE = DOUBLE.read_text()
INERTIA = "inertia = [0.16666666666666666, 0.16666666666666666, 0.16666666666666666, 0.0, 0.0, 0.0]"

# (case, file name, text): each is a scene the CLI rejects with exit code 2.
BAD_SCENES = [
    ("inertia", "bad.toml", BASE.replace(INERTIA, "inertia = [0.1, 0.1, 0.1, 0.3, 0.0, 0.0]", 1)),
    ("syntax", "bad.toml", BASE.replace("gravity = [0.0, -9.81, 0.0]", "gravity = [0.0, -9.81, 0.0")),
    ("unknown-key", "bad.toml", BASE.replace('name = "lower"', 'name = "lower"\ncolour = 1')),
    ("dt", "bad.toml", BASE.replace("dt = 0.016666666666666666", "dt = -1.0")),
    ("integrator", "bad.toml", BASE.replace('"semi-implicit-euler"', '"euler"')),
    ("parent", "bad.toml", BASE.replace('parent = "upper"', 'parent = "uper"')),
    ("nan", "bad.toml", BASE.replace("mass = 1.0", "mass = nan", 1)),
    ("axis", "bad.toml", BASE.replace("axis = [0.0, 0.0, 1.0]", "axis = [0.0, 0.0, 0.0]", 1)),
    ("urdf", "bad.urdf", (SCENES / "arm.urdf").read_text().replace("<mass value=", "<mass valeur=", 1)),
]


@pytest.mark.parametrize("case,name,text", BAD_SCENES, ids=[c[0] for c in BAD_SCENES])
def test_bad_scene_raises_value_error_with_the_cli_message(plume_cli, tmp_path, case, name, text):
    path = tmp_path / name
    path.write_text(text)
    cli = subprocess.run([plume_cli, "check", str(path)], capture_output=True, text=True)
    assert cli.returncode == 2, cli.stdout
    assert cli.stderr.startswith("error: ")
    message = cli.stderr[len("error: ") :].rstrip("\n")
    assert ":" in message and message.startswith(str(path))

    with pytest.raises(ValueError) as raised:
        plume.load(path)
    assert str(raised.value) == message
    # From text the file name is whatever the caller says it is.
    from_text = plume.World.from_urdf if name.endswith(".urdf") else plume.World.from_toml
    with pytest.raises(ValueError) as raised:
        from_text(text, file=str(path))
    assert str(raised.value) == message
    with pytest.raises(ValueError) as raised:
        plume.Batch(path, 3)
    assert str(raised.value) == message


def test_field_path_and_line_in_the_message():
    text = BASE.replace(INERTIA, "inertia = [0.1, 0.1, 0.1, 0.3, 0.0, 0.0]", 1)
    line = next(i for i, s in enumerate(text.splitlines(), 1) if s.startswith("inertia = [0.1,"))
    with pytest.raises(ValueError, match=rf'^<string>:{line}: link "upper"\.inertia: not positive semi-definite'):
        plume.World.from_toml(text)


def test_a_missing_file_is_file_not_found_with_the_cli_message(plume_cli, tmp_path):
    path = tmp_path / "missing.toml"
    cli = subprocess.run([plume_cli, "check", str(path)], capture_output=True, text=True)
    with pytest.raises(FileNotFoundError) as raised:
        plume.load(path)
    assert "error: " + str(raised.value) + "\n" == cli.stderr
    with pytest.raises(FileNotFoundError):
        plume.Batch(str(path), 2)


def test_non_finite_step_raises_divergence_error_and_keeps_the_state(double):
    double.step(3)
    q, qd, qdd, t = double.q, double.qd, double.qdd, double.time
    # Centripetal terms ~ q̇² overflow to inf, and inf − inf is NaN.
    double.qd = [1e200, 0.0]
    with pytest.raises(plume.DivergenceError) as raised:
        double.step(10)
    e = raised.value
    assert isinstance(e, RuntimeError)
    assert (e.step, e.time, e.link, e.quantity) == (3, t, "upper", "qdd")
    assert str(e).startswith(f'step 3 (t = {t!r} s): link "upper": qdd is not finite')
    np.testing.assert_array_equal(double.q, q)
    np.testing.assert_array_equal(double.qd, [1e200, 0.0])
    np.testing.assert_array_equal(double.qdd, qdd)  # q̈ of the last good step
    assert double.time == t
    # Back to a sane velocity, the world steps on.
    double.qd = qd
    double.step()
    assert double.time > t


def test_forward_raises_divergence_error_too(double):
    double.qd = [1e200, 0.0]
    with pytest.raises(plume.DivergenceError, match='step 0 .*link "upper": qdd is not finite'):
        double.forward()


def test_limit_exceeded_is_a_divergence(double):
    double.max_qdd = 1.0  # the pendulum at 45° accelerates at ~5 rad/s²
    with pytest.raises(plume.DivergenceError, match=r'link "upper": \|qdd\| = .* exceeds the limit 1') as raised:
        double.step()
    assert raised.value.quantity == "qdd" and raised.value.link == "upper"
    assert double.time == 0.0


def test_an_absurd_torque_is_a_divergence_by_default_as_in_the_cli(double):
    """World and Batch start with `plume run`'s bound |q̈| ≤ 1e6 (`--max-qdd`), so a
    τ of 1e300 stops at its first step instead of carrying q ≈ 1e296 on; lifted, the
    step is taken (the result is finite, so only the bound can stop it)."""
    batch = plume.Batch(DOUBLE, 2)
    assert batch.max_qdd == double.max_qdd == 1e6
    for world in (double, batch):
        world.tau = [1e300, 0.0]
        with pytest.raises(plume.DivergenceError, match=r'link "upper": \|qdd\| = .* exceeds the limit'):
            world.step()
        assert world.time == 0.0
    double.reset()  # keeps the bound, as it keeps dt and the integrator
    assert double.max_qdd == 1e6
    double.tau = [1e300, 0.0]
    double.max_qdd = math.inf
    double.step()
    assert np.all(np.isfinite(double.q)) and abs(double.q[0]) > 1e290


def test_solver_failure_is_a_divergence_without_a_link():
    # Implicit midpoint at absurd steps: Newton gives up on at least one of these (which
    # one depends on the solver's predictor, so try a few rather than pin one).
    failures = []
    for dt, qd in ((0.5, 50.0), (5.0, 0.0), (50.0, 1e3), (50.0, 1e6)):
        world = plume.load(SCENES / "double_pendulum_135.toml")
        world.integrator, world.dt, world.qd = "implicit-midpoint", dt, [qd, -qd]
        try:
            world.step(5)
        except plume.DivergenceError as e:
            if "implicit solve did not converge" in str(e):
                failures.append(e)
    assert failures, "no configuration made the Newton solve fail"
    assert all(e.link is None and e.quantity is None and e.step >= 0 for e in failures)


def test_divergence_error_is_exported_as_a_runtime_error():
    assert issubclass(plume.DivergenceError, RuntimeError)
    assert plume.DivergenceError.__module__ == "plume"
    assert plume.DivergenceError.__doc__


def _calls(world):
    """Calls with bad arguments, each of which must raise an ordinary exception."""
    batch = plume.Batch(DOUBLE, 2)
    yield lambda: setattr(world, "q", None)
    yield lambda: setattr(world, "q", object())
    yield lambda: setattr(world, "q", "abc")
    yield lambda: setattr(world, "qd", {"a": 1})
    yield lambda: setattr(world, "tau", [[1, 2], [3]])
    yield lambda: setattr(world, "dt", "fast")
    yield lambda: setattr(world, "integrator", 3)
    yield lambda: delattr(world, "q")
    yield lambda: world.step("many")
    yield lambda: world.step(2**70)
    yield lambda: world.step(-(2**70))
    yield lambda: world.mass_matrix(np.zeros((2, 2)))
    yield lambda: world.inverse_dynamics(None, None, None)
    yield lambda: world.inverse_dynamics([1, 2], [1, 2], [1, 2, 3])
    yield lambda: world.record(None)
    yield lambda: plume.load(None)
    yield lambda: plume.load(SCENES)  # a directory
    yield lambda: plume.World.from_toml("")
    yield lambda: plume.World.from_toml("\x00")
    yield lambda: plume.World.from_urdf("<robot")
    yield lambda: plume.World.from_urdf("")
    yield lambda: plume.Batch(DOUBLE, 0)
    yield lambda: plume.Batch(DOUBLE, -5)
    yield lambda: plume.Batch(DOUBLE, 2**70)
    yield lambda: plume.Batch(42, 2)
    yield lambda: setattr(batch, "q", np.zeros((3, 2)))
    yield lambda: setattr(batch, "q", np.zeros((2, 2, 1)))
    yield lambda: setattr(batch, "qd", [math.nan, 0])
    yield lambda: batch.step(-1)
    yield lambda: plume.World()


def test_no_rust_panic_reaches_python(double):
    for call in _calls(double):
        with pytest.raises(Exception) as raised:  # noqa: PT011 - any ordinary exception
            call()
        kind = type(raised.value)
        # pyo3 turns a panic into PanicException, which derives from BaseException only.
        assert kind.__name__ != "PanicException", raised.value
        assert isinstance(raised.value, (ValueError, TypeError, OSError, AttributeError, OverflowError)), (
            kind,
            raised.value,
        )
    # The world is still usable afterwards.
    double.step()
    assert double.time > 0.0
