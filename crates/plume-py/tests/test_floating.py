"""Free and ball joints from Python: nq ≠ nv, dof names, momentum, external forces,
and a URDF robot on a floating base."""

import numpy as np
import pytest

import plume
from support import SCENES

FREE_BOX = """
[world]
gravity = [0.0, 0.0, 0.0]
dt = 0.001
duration = 1.0
integrator = "rk4"

[[link]]
name = "box"
parent = "world"
mass = 2.0
com = [0.0, 0.0, 0.0]
inertia = [0.1, 0.2, 0.3, 0.0, 0.0, 0.0]
[link.joint]
type = "free"
qd = [0.0, 0.0, 0.0, 0.1, 2.0, 0.1]

[[link]]
name = "ball"
parent = "box"
mass = 0.5
com = [0.0, -0.1, 0.0]
inertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]
[link.joint]
type = "spherical"
xyz = [0.0, -0.2, 0.0]
damping = 0.1
"""


def test_sizes_and_names_follow_the_coordinates():
    w = plume.World.from_toml(FREE_BOX)
    assert (w.nq, w.nv, w.dof) == (11, 9, 9)
    assert w.q.shape == (11,) and w.qd.shape == (9,) and w.tau.shape == (9,)
    assert w.joint_names == ["box", "ball"]
    assert w.dof_names == [
        "box.vx", "box.vy", "box.vz", "box.wx", "box.wy", "box.wz",
        "ball.wx", "ball.wy", "ball.wz",
    ]
    np.testing.assert_array_equal(w.q, [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1])
    with pytest.raises(ValueError, match="q"):
        w.q = np.zeros(9)
    with pytest.raises(ValueError, match="norm"):
        w.q = [0, 0, 0, 0, 0, 0, 1.5, 0, 0, 0, 1]


def test_momentum_is_conserved_in_zero_gravity():
    w = plume.World.from_toml(FREE_BOX)
    lin0, ang0 = w.momentum()
    w.step(1000)
    lin, ang = w.momentum()
    # Internal damping only: RK4 at 1 ms keeps it to ~1e-12 over 1 s.
    np.testing.assert_allclose(lin, lin0, atol=1e-10)
    np.testing.assert_allclose(ang, ang0, atol=1e-10)
    q = w.q
    assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-12
    assert abs(np.linalg.norm(q[7:11]) - 1.0) < 1e-12


def test_an_external_force_pushes_the_box_at_f_over_m():
    w = plume.World.from_toml(FREE_BOX)
    w.qd = np.zeros(9)
    w.set_external_force("box", [5.0, 0.0, 0.0])
    w.forward()
    # 2.5 kg in all (box and ball), at rest: the com accelerates at F/m along x.
    lin0, _ = w.momentum()
    w.step(100)
    lin, _ = w.momentum()
    np.testing.assert_allclose(lin - lin0, [5.0 * 0.1, 0.0, 0.0], rtol=1e-9, atol=1e-12)
    w.clear_external_forces()
    with pytest.raises(ValueError, match="link_name"):
        w.set_external_force("nowhere", [1.0, 0.0, 0.0])


def test_batch_columns_and_per_copy_forces():
    b = plume.Batch(plume.World.from_toml(FREE_BOX), 3)
    assert b.q.shape == (3, 11) and b.qd.shape == (3, 9) and (b.nq, b.nv) == (11, 9)
    assert b.dof_names[0] == "box.vx"
    b.qd = np.zeros(9)
    b.set_external_force("box", np.array([[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]]))
    b.forward()
    ax = b.qdd[:, 0]
    np.testing.assert_allclose(ax / ax[0], [1.0, 2.0, 3.0], rtol=1e-12)


def test_a_urdf_robot_on_a_floating_base_falls():
    fixed = plume.load(SCENES / "arm.urdf")
    free = plume.load(SCENES / "arm.urdf", floating_base=True)
    assert free.nv == fixed.nv + 6 and free.nq == fixed.nq + 7
    z0 = free.q[2]
    free.step(24)
    # Falling freely under gravity (0, 0, −9.81) for 0.1 s: the centre of mass drops
    # ½·g·t² ≈ 0.049 m, and the root with it (the joints' forces are internal).
    assert free.q[2] < z0 - 0.01


def test_the_floating_scenes_run():
    for name in ["ragdoll", "tumbling_box", "space_arm"]:
        w = plume.load(SCENES / f"{name}.toml")
        w.step(50)
        assert np.all(np.isfinite(w.q))
