"""plume.World: loading, stepping, state arrays, and the dynamics queries."""

import math
from pathlib import Path

import numpy as np
import pytest

import plume
from support import DOUBLE, SCENES

# The thesis double pendulum: two unit cubes hung corner to corner.
MASS, INERTIA, COM, LENGTH, G = 1.0, 1.0 / 6.0, math.sqrt(0.5), math.sqrt(2.0), 9.81


def double_pendulum_m(q2):
    """M(q) of the thesis double pendulum, from the planar two-link equations by hand."""
    m22 = INERTIA + MASS * COM * COM
    m12 = m22 + MASS * LENGTH * COM * math.cos(q2)
    m11 = 2 * m22 + MASS * LENGTH * LENGTH + 2 * MASS * LENGTH * COM * math.cos(q2)
    return np.array([[m11, m12], [m12, m22]])


def double_pendulum_gravity(q1, q2):
    """The gravity torques G(q) of the same pendulum (τ needed to hold it still)."""
    g2 = MASS * COM * G * math.sin(q1 + q2)
    g1 = (MASS * COM + MASS * LENGTH) * G * math.sin(q1) + g2
    return np.array([g1, g2])


# Quantities computed two ways in float64 from O(1) inputs (M entries ≤ 6, torques ≤ 30)
# agree to a few ulps of their magnitude; 1e-12 absolute leaves a wide margin over that
# and is still far below any modelling error.
ROUND_OFF = 1e-12


def test_load_accepts_str_and_path_and_reads_the_scene(double):
    for world in (plume.load(str(DOUBLE)), plume.load(Path(DOUBLE)), double):
        assert world.dof == 2
        assert world.joint_names == ["upper", "lower"]
        assert world.link_names == ["upper", "lower"]
        assert world.dt == pytest.approx(1 / 60, rel=0, abs=0)  # exactly the file's value
        assert world.integrator == "semi-implicit-euler"
        assert world.time == 0.0
        np.testing.assert_array_equal(world.gravity, [0.0, -9.81, 0.0])
        assert world.scene_text == DOUBLE.read_text()
    assert plume.load(str(DOUBLE)).scene_file == str(DOUBLE)
    assert "dof=2" in repr(double) and "double_pendulum_45.toml" in repr(double)


def test_from_toml_and_from_urdf_build_from_text():
    world = plume.World.from_toml(DOUBLE.read_text())
    assert world.scene_file == "<string>"
    np.testing.assert_array_equal(world.q, [math.pi / 4, 0.0])
    named = plume.World.from_toml(DOUBLE.read_text(), file="mine.toml")
    assert named.scene_file == "mine.toml"

    arm = plume.World.from_urdf((SCENES / "arm.urdf").read_text())
    from_file = plume.load(SCENES / "arm.urdf")
    assert arm.joint_names == from_file.joint_names
    assert arm.dof == from_file.dof > 0
    np.testing.assert_array_equal(arm.gravity, [0.0, 0.0, -9.81])  # URDF convention: z up


def test_an_effort_limit_clamps_tau_and_counts_the_clamps():
    q = "q = 0.7853981633974483"
    weak = DOUBLE.read_text().replace(q, q + "\neffort = 1.5", 1)
    limited, free = plume.World.from_toml(weak), plume.World.from_toml(DOUBLE.read_text())
    for world, tau in ((limited, [4.0, 0.2]), (free, [1.5, 0.2])):
        world.tau = tau
        for _ in range(20):
            world.step()
    # Clamped to 1.5 before the passes: the same motion, bit for bit, as τ = 1.5.
    np.testing.assert_array_equal(limited.q, free.q)
    np.testing.assert_array_equal(limited.tau, [4.0, 0.2])  # what was commanded
    assert (limited.effort_clamps, free.effort_clamps) == (1, 0)


def test_mimic_joints_are_no_dofs_and_joint_positions_names_every_joint():
    panda = plume.load(SCENES / "panda_grip.toml")
    assert panda.dof == 8 and "panda_rightfinger" not in panda.joint_names
    panda.step(60)
    q = panda.joint_positions()
    assert list(q)[-2:] == ["panda_leftfinger", "panda_rightfinger"]
    assert q["panda_rightfinger"] == q["panda_leftfinger"]  # multiplier 1, exactly
    assert q["panda_leftfinger"] == panda.q[7]
    assert len(q) == 9 and all(isinstance(v, float) for v in q.values())
    # A ball or free joint's configuration is a list.
    ragdoll = plume.load(SCENES / "ragdoll.toml")
    values = ragdoll.joint_positions().values()
    assert any(isinstance(v, list) and len(v) == 7 for v in values)


def test_state_arrays_are_float64_copies_in_joint_order(double):
    for name in ("q", "qd", "qdd", "tau"):
        value = getattr(double, name)
        assert isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (2,)
    np.testing.assert_array_equal(double.q, [math.pi / 4, 0.0])
    np.testing.assert_array_equal(double.qd, [0.0, 0.0])
    np.testing.assert_array_equal(double.tau, [0.0, 0.0])
    q = double.q
    q[0] = 3.0  # a copy: the world is unchanged
    assert double.q[0] == math.pi / 4


def test_q_qd_tau_accept_any_float_array_like(double):
    double.q = [0.1, 0.2]
    np.testing.assert_array_equal(double.q, [0.1, 0.2])
    double.qd = (1, 2)  # ints are converted
    np.testing.assert_array_equal(double.qd, [1.0, 2.0])
    double.tau = np.array([3, 4], dtype=np.int32)
    np.testing.assert_array_equal(double.tau, [3.0, 4.0])
    double.q = np.arange(4.0)[::2]  # a strided view
    np.testing.assert_array_equal(double.q, [0.0, 2.0])
    double.qd = np.float32([0.5, 0.25])
    np.testing.assert_array_equal(double.qd, [0.5, 0.25])


@pytest.mark.parametrize("name", ["q", "qd", "tau"])
@pytest.mark.parametrize(
    "value",
    [[1.0], [1.0, 2.0, 3.0], [[1.0, 2.0]], 1.0, np.zeros((2, 1)), []],
    ids=["short", "long", "row", "scalar", "column", "empty"],
)
def test_assigning_the_wrong_shape_raises_value_error(double, name, value):
    before = getattr(double, name)
    with pytest.raises(ValueError, match=rf"^{name}: expected an array of shape \(2,\), got shape"):
        setattr(double, name, value)
    np.testing.assert_array_equal(getattr(double, name), before)


@pytest.mark.parametrize("name", ["q", "qd", "tau"])
def test_assigning_non_finite_or_non_numbers_raises_value_error(double, name):
    with pytest.raises(ValueError, match=rf"^{name}\[1\]: not finite"):
        setattr(double, name, [0.0, math.nan])
    with pytest.raises(ValueError, match=rf"^{name}\[0\]: not finite"):
        setattr(double, name, [math.inf, 0.0])
    with pytest.raises(ValueError):
        setattr(double, name, ["a", "b"])


def test_qdd_is_read_only(double):
    with pytest.raises(AttributeError):
        double.qdd = [0.0, 0.0]


def test_forward_computes_qdd_without_advancing_time(double):
    double.forward()
    q1, q2 = double.q
    expected = np.linalg.solve(double_pendulum_m(q2), -double_pendulum_gravity(q1, q2))
    np.testing.assert_allclose(double.qdd, expected, rtol=0, atol=ROUND_OFF)
    assert double.time == 0.0
    np.testing.assert_array_equal(double.q, [math.pi / 4, 0.0])


def test_step_advances_by_dt_and_step_n_equals_n_single_steps(double):
    other = plume.load(DOUBLE)
    double.step()
    assert double.time == double.dt
    assert double.q[0] < math.pi / 4  # it swings back towards the bottom
    for _ in range(99):
        double.step()
    other.step(100)
    # The same code path in the same order: bit for bit.
    np.testing.assert_array_equal(double.q, other.q)
    np.testing.assert_array_equal(double.qd, other.qd)
    np.testing.assert_array_equal(double.qdd, other.qdd)
    assert double.time == other.time
    double.step(0)  # no step at all
    assert double.time == other.time
    with pytest.raises(ValueError, match="n: must be ≥ 0"):
        double.step(-1)


def test_step_applies_tau():
    pendulum = plume.load(SCENES / "pendulum_0.toml")  # hanging straight down, at rest
    assert pendulum.dof == 1
    pendulum.forward()
    assert pendulum.qdd[0] == 0.0
    pendulum.tau = [2.0]
    pendulum.forward()
    # At rest at the bottom only τ acts: q̈ = τ / M.
    m = pendulum.mass_matrix()[0, 0]
    assert pendulum.qdd[0] == pytest.approx(2.0 / m, rel=ROUND_OFF)
    pendulum.step()
    assert pendulum.qd[0] > 0.0


def test_reset_restores_the_initial_state_and_keeps_settings(double):
    double.dt = 0.001
    double.integrator = "rk4"
    double.max_qdd = 1e5
    double.tau = [1.0, 0.0]
    double.step(10)
    double.reset()
    np.testing.assert_array_equal(double.q, [math.pi / 4, 0.0])
    np.testing.assert_array_equal(double.qd, [0.0, 0.0])
    np.testing.assert_array_equal(double.tau, [0.0, 0.0])
    assert double.time == 0.0
    assert (double.dt, double.integrator, double.max_qdd) == (0.001, "rk4", 1e5)
    fresh = plume.load(DOUBLE)
    fresh.dt, fresh.integrator = 0.001, "rk4"
    double.step(5)
    fresh.step(5)
    np.testing.assert_array_equal(double.q, fresh.q)


def test_energy_is_kinetic_and_potential(double):
    kinetic, potential = double.energy()
    assert kinetic == 0.0
    # With q2 = 0 both coms lie on one line from the upper joint, tilted by q1: the upper
    # at distance c, the lower at L + c.
    q1 = math.pi / 4
    heights = [-COM * math.cos(q1), -(LENGTH + COM) * math.cos(q1)]
    assert potential == pytest.approx(MASS * G * sum(heights), rel=0, abs=ROUND_OFF)
    double.qd = [0.3, -0.7]
    kinetic, _ = double.energy()
    qd = double.qd
    assert kinetic == pytest.approx(0.5 * qd @ double.mass_matrix() @ qd, rel=ROUND_OFF)


def test_link_poses_are_homogeneous_world_transforms(double):
    double.q = [0.3, -0.5]
    poses = double.link_poses()
    assert poses.shape == (2, 4, 4) and poses.dtype == np.float64
    np.testing.assert_array_equal(poses[:, 3, :], [[0, 0, 0, 1]] * 2)
    for pose in poses:
        np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=ROUND_OFF)

    def rot_z(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    np.testing.assert_allclose(poses[0, :3, :3], rot_z(0.3), atol=ROUND_OFF)
    np.testing.assert_allclose(poses[0, :3, 3], [0, 0, 0], atol=ROUND_OFF)
    np.testing.assert_allclose(poses[1, :3, :3], rot_z(-0.2), atol=ROUND_OFF)
    np.testing.assert_allclose(poses[1, :3, 3], rot_z(0.3) @ [0, -LENGTH, 0], atol=ROUND_OFF)


def test_mass_matrix_matches_the_closed_form(double):
    np.testing.assert_allclose(double.mass_matrix(), double_pendulum_m(0.0), rtol=0, atol=ROUND_OFF)
    m = double.mass_matrix([0.0, 1.1])
    assert m.shape == (2, 2) and m.dtype == np.float64
    np.testing.assert_allclose(m, double_pendulum_m(1.1), rtol=0, atol=ROUND_OFF)
    np.testing.assert_array_equal(m, m.T)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    with pytest.raises(ValueError, match=r"q: expected an array of shape \(2,\)"):
        double.mass_matrix([0.0])


def test_inverse_dynamics_inverts_forward_dynamics(double):
    double.q = [0.4, -1.2]
    double.qd = [0.8, 2.5]
    double.tau = [0.7, -0.3]
    double.forward()
    q, qd, qdd = double.q, double.qd, double.qdd
    tau = double.inverse_dynamics(q, qd, qdd)
    assert tau.shape == (2,) and tau.dtype == np.float64
    # RNEA(ABA(τ)) = τ, two O(n) recursions in f64 on O(10) values.
    np.testing.assert_allclose(tau, [0.7, -0.3], rtol=0, atol=ROUND_OFF)
    # τ = M(q)·q̈ + h(q, q̇), h = RNEA(q, q̇, 0).
    h = double.inverse_dynamics(q, qd, [0.0, 0.0])
    np.testing.assert_allclose(double.mass_matrix(q) @ qdd + h, tau, rtol=0, atol=ROUND_OFF)
    # At rest, τ holds the pendulum against gravity.
    hold = double.inverse_dynamics([0.4, -1.2], [0, 0], [0, 0])
    np.testing.assert_allclose(hold, double_pendulum_gravity(0.4, -1.2), rtol=0, atol=ROUND_OFF)
    for bad in ([0.0], [0.0, 0.0, 0.0]):
        with pytest.raises(ValueError, match=r"expected an array of shape \(2,\)"):
            double.inverse_dynamics(bad, qd, qdd)
    with pytest.raises(ValueError, match=r"^qdd\[0\]: not finite"):
        double.inverse_dynamics(q, qd, [math.nan, 0.0])


def test_settings_dt_integrator_and_limits(double):
    double.dt = 0.002
    assert double.dt == 0.002
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="dt: must be finite and > 0"):
            double.dt = bad
    assert double.dt == 0.002
    for name in ("semi-implicit-euler", "explicit-euler", "rk4", "dopri5", "implicit-midpoint", "implicit-euler", "gauss4"):
        double.integrator = name
        assert double.integrator == name
        double.step()
    with pytest.raises(ValueError, match='unknown integrator "euler"'):
        double.integrator = "euler"
    assert double.max_qd == math.inf and double.max_qdd == 1e6  # the CLI's defaults
    double.max_qd, double.max_qdd = 50.0, 1e4
    assert (double.max_qd, double.max_qdd) == (50.0, 1e4)
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="max_qdd: must be > 0"):
            double.max_qdd = bad


def test_semi_implicit_euler_follows_the_pinocchio_trajectory():
    """The thesis double pendulum through the Python API against semi-implicit Euler
    driven by Pinocchio's ABA (tests/fixtures/traj), for 10 s."""
    import json

    from support import FIXTURES, fixture_scene_toml

    scene = json.loads((FIXTURES / "scenes" / "pendulum2_045deg.json").read_text())
    world = plume.World.from_toml(fixture_scene_toml(scene))
    world.integrator = "semi-implicit-euler"
    world.dt = scene["dt"]
    rows = np.loadtxt(FIXTURES / "traj" / "pendulum2_045deg__pin_semi_euler_dt60.csv", delimiter=",", skiprows=1)
    for row in rows[1:601]:
        world.step()
        # The fixture README: an engine implementing the same map matches to ~1e-9 for
        # several seconds (the pendulum is chaotic, so round-off grows along the way).
        np.testing.assert_allclose(world.q, row[1:3], rtol=0, atol=1e-9)
        np.testing.assert_allclose(world.qd, row[3:5], rtol=0, atol=1e-9)
        assert world.time == pytest.approx(row[0], rel=1e-12)


def test_a_world_stepping_in_another_thread_is_refused_not_torn(double):
    import threading
    import time

    double.dt = 1e-4
    worker = threading.Thread(target=lambda: double.step(1_000_000))  # ~0.3 s without the GIL
    worker.start()
    refused = None
    while refused is None and worker.is_alive():
        try:
            double.q = [0.0, 0.0]  # succeeds only before the worker has begun
        except RuntimeError as e:
            refused = e
        time.sleep(0.001)
    worker.join()
    assert refused is not None and "already borrowed" in str(refused).lower()
    assert double.time == pytest.approx(100.0, rel=1e-9)
