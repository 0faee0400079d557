"""Derivatives of forward dynamics from Python: `World.derivatives()` and
`Batch.derivatives()` against central differences of `forward()`, and against
Pinocchio's `computeABADerivatives` on real robots (PyPI's `pin` and
`example-robot-data`, the `test` extra)."""

import numpy as np
import pytest

import plume
from support import SCENES


def central_differences(world, h=1e-6):
    """∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ of `world.forward()` by central differences (1-dof
    joints only: q moves by adding)."""
    q0, qd0, tau0 = world.q, world.qd, world.tau
    n = world.nv
    out = [np.zeros((n, n)) for _ in range(3)]
    for j in range(n):
        for which, base in enumerate((q0, qd0, tau0)):
            cols = []
            for sign in (1.0, -1.0):
                x = base.copy()
                x[j] += sign * h
                world.q, world.qd, world.tau = [x if k == which else b for k, b in enumerate((q0, qd0, tau0))]
                world.forward()
                cols.append(world.qdd)
            out[which][:, j] = (cols[0] - cols[1]) / (2 * h)
    world.q, world.qd, world.tau = q0, qd0, tau0
    return out


def test_world_derivatives_match_central_differences():
    world = plume.load(SCENES / "motorised_arm.toml")
    rng = np.random.default_rng(7)
    world.q = rng.uniform(-1.0, 1.0, world.nq)
    world.qd = rng.uniform(-1.0, 1.0, world.nv)
    world.tau = rng.uniform(-1.0, 1.0, world.nv)
    dq, dqd, minv = world.derivatives()
    assert dq.shape == dqd.shape == minv.shape == (world.nv, world.nv)
    for got, fd, name in zip((dq, dqd, minv), central_differences(world), ("ddq_dq", "ddq_dqd", "minv")):
        # Step 1e-6: truncation ~1e-12, rounding ~1e-10·|q̈|; 1e-6 relative leaves
        # margin, a wrong term is off by far more.
        err = np.abs(got - fd).max() / max(np.abs(fd).max(), 1e-12)
        assert err < 1e-6, f"{name} off central differences by {err:.1e}"
    assert np.allclose(minv, minv.T, rtol=0, atol=1e-12 * np.abs(minv).max())


def test_batch_derivatives_are_each_copys():
    batch = plume.Batch(SCENES / "double_pendulum_135.toml", 3)
    # The second joint bent: straight, a double pendulum's velocity products vanish.
    batch.q = np.array([0.4, 0.9])
    batch.qd = np.array([[0.0, 0.0], [1.0, -2.0], [3.0, 0.5]])
    dq, dqd, minv = batch.derivatives()
    assert dq.shape == dqd.shape == minv.shape == (3, 2, 2)
    world = plume.load(SCENES / "double_pendulum_135.toml")
    for copy in range(3):
        world.qd = batch.qd[copy]
        world.q = batch.q[copy]
        for got, want in zip((dq, dqd, minv), world.derivatives()):
            np.testing.assert_array_equal(got[copy], want)
    # At rest the pendulum's q̈ does not depend on q̇ (velocity products are quadratic).
    np.testing.assert_allclose(dqd[0], 0.0, atol=1e-12)
    assert np.abs(dqd[1]).max() > 0.1


def test_derivatives_of_a_floating_scene_are_in_the_tangent_space():
    world = plume.load(SCENES / "tumbling_box.toml")
    dq, dqd, minv = world.derivatives()
    assert dq.shape == (world.nv, world.nv) and world.nq == world.nv + 1
    assert np.all(np.isfinite(dq)) and np.all(np.isfinite(dqd))


# --- Pinocchio ------------------------------------------------------------------------

pin = pytest.importorskip("pinocchio", reason="needs `pin` from PyPI (the `test` extra)")
robots = pytest.importorskip("test_robots", reason="shares the robot-file helpers")

# Robots without mimic joints, fixed and floating: two arms, two quadrupeds.
ROBOT_CASES = [
    ("ur_description/urdf/ur5_robot.urdf", False),
    ("kinova_description/robots/kinova.urdf", False),
    ("solo_description/robots/solo12.urdf", True),
    ("anymal_b_simple_description/robots/anymal.urdf", True),
]


@pytest.mark.parametrize(("rel", "floating_base"), ROBOT_CASES, ids=[f"{r}{'+free' if f else ''}" for r, f in ROBOT_CASES])
def test_derivatives_match_pinocchio_on_robots(rel, floating_base):
    path = robots.ROBOTS / rel
    assert path.exists(), f"{rel} is in example-robot-data 6.0.0 (the pinned test extra)"
    follows = robots.followers(path)
    model = robots.pinocchio_model(path, floating_base)
    assert model is not None and not follows and not robots.has_mimic(model), f"{rel} loads without mimic joints"
    world = plume.load(path, floating_base=floating_base)
    world.max_qdd = np.inf
    root = world.joint_names[0] if floating_base else None
    layout = robots.plume_layout(world, model, root)
    # Pinocchio's index of each plume velocity coordinate.
    pin_of = np.concatenate([np.arange(jm.idx_v, jm.idx_v + jm.nv) for jm, _, _ in layout])
    data = model.createData()
    damping = np.asarray(model.damping)
    rng = np.random.default_rng(len(rel))
    for _ in range(3):
        q, v, tau = robots.random_state(model, rng, follows)
        world.q, world.qd, world.tau = robots.to_plume(layout, q, v, tau, world.nq, world.nv)
        dq, dqd, minv = world.derivatives()
        # Pinocchio's aba leaves out URDF damping, which plume applies as τ − d·q̇:
        # Pinocchio gets that τ, and ∂/∂q̇ of it, −M⁻¹·diag(d), is added to its result.
        pin.computeABADerivatives(model, data, q, v, tau - damping * v)
        minv_pin = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        want = [
            data.ddq_dq,
            data.ddq_dv - minv_pin * damping[None, :],
            minv_pin,
        ]
        for got, ref, name in zip((dq, dqd, minv), want, ("ddq_dq", "ddq_dqd", "minv")):
            ref = ref[np.ix_(pin_of, pin_of)]
            err = np.abs(got - ref).max() / max(np.abs(ref).max(), 1e-6)
            # Two float64 evaluations of the same expressions: rounding times cond(M).
            assert err < 1e-9, f"{rel}: {name} differs from Pinocchio's by {err:.1e}"
