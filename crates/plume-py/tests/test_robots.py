"""Every robot of PyPI's `example-robot-data` that Pinocchio loads, loaded by plume with
and without a floating base, and plume's q̈ compared with Pinocchio's `aba` at random
states.

Both packages are test dependencies (`pip install pin example-robot-data`, done by
scripts/test.sh through the `test` extra); the URDFs come from the installed package,
nothing is downloaded at run time. Pinocchio is an independent implementation (C++,
its own URDF parser and its own welding of fixed joints), so agreement checks plume's
import (frames, axes, inertials, welding, damping) as well as its ABA.

Conventions bridged here:
- joints are matched by name, Pinocchio's free flyer `root_joint` being plume's joint
  named after the root link;
- a continuous joint is (cos θ, sin θ) in Pinocchio's q and θ in plume's;
- Pinocchio's `aba` ignores `model.damping`, plume simulates URDF damping as
  τ − d·q̇, so Pinocchio gets τ − d·q̇.
"""

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest

import plume

pin = pytest.importorskip("pinocchio", reason="needs `pin` from PyPI (the `test` extra)")


def _robots_dir():
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("needs `example-robot-data` from PyPI (the `test` extra)", allow_module_level=True)
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


ROBOTS = _robots_dir()
URDFS = sorted(ROBOTS.rglob("*.urdf"))

# Files plume refuses, each with the reason its message must give. Mimic joints are the
# open part of the robot-files issue; when plume loads one of these, this test fails
# until the entry is removed (a refusal list that cannot go stale).
REFUSED = {
    "alex_description/urdf/alex_psyonic_hands.urdf": "mimic",
    "baxter_description/urdf/baxter.urdf": "mimic",
    "panda_description/urdf/panda.urdf": "mimic",
    "panda_description/urdf/panda_collision.urdf": "mimic",
    "pr2_description/urdf/pr2.urdf": "mimic",
    "romeo_description/urdf/romeo.urdf": "mimic",
    "talos_data/robots/talos_full_v2.urdf": "mimic",
    "talos_data/robots/talos_full_v2_box.urdf": "mimic",
    "talos_data/robots/talos_left_arm.urdf": "mimic",
    "talos_data/robots/talos_reduced.urdf": "mimic",
    "talos_data/robots/talos_reduced_box.urdf": "mimic",
    "talos_data/robots/talos_reduced_corrected.urdf": "mimic",
    "tiago_pro_description/robots/tiago_pro.urdf": "mimic",
    # Two rotational inertias with a negative eigenvalue (LHipPitch_link: ixx·izz < ixz²),
    # so some motions would have negative kinetic energy. Pinocchio computes with them
    # regardless; plume refuses what makes the dynamics meaningless, naming file:line.
    "romeo_description/urdf/romeo_laas_small.urdf": (
        r'romeo_laas_small\.urdf:\d+: link "\w+"\.inertia: not positive semi-definite'
    ),
}

# q̈ agreement, relative to max(1, |q̈|∞). Both sides run an O(n) recursion in f64;
# most robots agree to ~1e-14, and the worst-conditioned one, iCub (gram-scale links
# and point masses with round-off inertias beside 30 kg of body), to 4.3e-12 (seen with
# pin 4.1.0 on x86-64). 1e-10 leaves 20× for other instruction sets' rounding and is
# ten times tighter than the robot-files issue asks.
RTOL = 1e-10
STATES = 3


def pinocchio_model(path, floating_base):
    """Pinocchio's model, or None when Pinocchio itself refuses the file."""
    try:
        if floating_base:
            return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        return pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError):
        return None


def random_state(model, rng):
    """A Pinocchio (q, q̇, τ) inside the joint and effort limits: Pinocchio's `aba`
    knows neither, and plume's joint stops push only past an end (`World.forward`
    engages a stop only where the joint already is past it)."""
    q = pin.neutral(model)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        iq, nq = jm.idx_q, jm.nq
        if nq == 7:  # free flyer: a position and a unit quaternion (x, y, z, w)
            q[iq : iq + 3] = rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            q[iq + 3 : iq + 7] = quat / np.linalg.norm(quat)
        elif nq == 4:  # spherical
            quat = rng.normal(size=4)
            q[iq : iq + 4] = quat / np.linalg.norm(quat)
        elif nq == 2:  # continuous: (cos θ, sin θ)
            theta = rng.uniform(-np.pi, np.pi)
            q[iq : iq + 2] = [np.cos(theta), np.sin(theta)]
        else:
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                lo, hi = -np.pi, np.pi
            q[iq] = rng.uniform(lo, hi)
    qd = rng.normal(size=model.nv)
    # Pinocchio marks "no limit" with DBL_MAX (a free flyer's wrench) or 0.
    effort = np.asarray(model.effortLimit)
    bounded = (effort > 0) & (effort < 1e6)
    scaled = rng.uniform(-1.0, 1.0, model.nv) * np.where(bounded, effort, 1.0)
    tau = np.where(bounded, scaled, rng.normal(size=model.nv))
    return q, qd, tau


def plume_layout(world, model, root):
    """For each plume joint in order: (Pinocchio joint, plume q slice, plume v slice)."""
    out, iq, iv = [], 0, 0
    for name in world.joint_names:
        pin_name = "root_joint" if name == root and model.existJointName("root_joint") else name
        assert model.existJointName(pin_name), f"plume joint {name!r} is not in Pinocchio's model"
        jm = model.joints[model.getJointId(pin_name)]
        nq = 1 if jm.nq == 2 else jm.nq  # plume keeps a continuous joint's angle
        out.append((jm, slice(iq, iq + nq), slice(iv, iv + jm.nv)))
        iq, iv = iq + nq, iv + jm.nv
    assert (iq, iv) == (world.nq, world.nv)
    return out


def to_plume(layout, q, v, tau, nq, nv):
    pq, pv, pt = np.empty(nq), np.empty(nv), np.empty(nv)
    for jm, sq, sv in layout:
        qj = q[jm.idx_q : jm.idx_q + jm.nq]
        pq[sq] = np.arctan2(qj[1], qj[0]) if jm.nq == 2 else qj
        pv[sv] = v[jm.idx_v : jm.idx_v + jm.nv]
        pt[sv] = tau[jm.idx_v : jm.idx_v + jm.nv]
    return pq, pv, pt


def from_plume(layout, qdd, nv):
    out = np.empty(nv)
    for jm, _, sv in layout:
        out[jm.idx_v : jm.idx_v + jm.nv] = qdd[sv]
    return out


def joint_of(model, iv):
    """The name of the Pinocchio joint that velocity coordinate `iv` belongs to."""
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.idx_v <= iv < jm.idx_v + jm.nv:
            return model.names[j]
    raise IndexError(iv)


CASES = [
    pytest.param(path, floating, id=f"{path.relative_to(ROBOTS).as_posix()}{'+free' if floating else ''}")
    for path in URDFS
    for floating in (False, True)
]


@pytest.mark.parametrize(("path", "floating_base"), CASES)
def test_robot_loads_and_matches_pinocchio(path, floating_base):
    rel = path.relative_to(ROBOTS).as_posix()
    model = pinocchio_model(path, floating_base)
    if model is None:
        pytest.skip(f"skipped: Pinocchio itself refuses {rel}")
    if model.nv == 0:
        # A robot without a moving joint, bolted to the world: nothing to simulate.
        with pytest.raises(ValueError, match="nothing moves|no moving joint"):
            plume.load(path, floating_base=floating_base)
        print(f"robot {rel}: nothing moves (refused)")
        return
    if rel in REFUSED:
        with pytest.raises(ValueError, match=REFUSED[rel]):
            plume.load(path, floating_base=floating_base)
        print(f"robot {rel}: refused ({REFUSED[rel][:40]})")
        return
    world = plume.load(path, floating_base=floating_base)
    root = world.joint_names[0] if floating_base else None  # plume names the free joint after the root link
    layout = plume_layout(world, model, root)
    assert world.nv == model.nv
    data = model.createData()
    rng = np.random.default_rng(len(rel))
    damping = np.asarray(model.damping)
    worst = 0.0
    for _ in range(STATES):
        q, v, tau = random_state(model, rng)
        expected = pin.aba(model, data, q, v, tau - damping * v).copy()
        world.q, world.qd, world.tau = to_plume(layout, q, v, tau, world.nq, world.nv)
        world.forward()
        got = from_plume(layout, world.qdd, world.nv)
        scale = max(1.0, np.abs(expected).max())
        diff = np.abs(got - expected)
        err = diff.max() / scale
        worst = max(worst, err)
        where = joint_of(model, int(diff.argmax()))
        assert err <= RTOL, f"{rel}: q̈ differs from Pinocchio's by {err:.2e} (relative) at {where}"
    print(f"robot {rel}: matched (largest relative difference {worst:.1e})")


def test_notes_name_the_link_whose_inertia_no_body_has():
    # romeo_small.urdf's RShoulderYawLink: principal moments that break I₁ + I₂ ≥ I₃
    # (Pinocchio and plume simulate it as given; plume says so).
    world = plume.load(ROBOTS / "romeo_description/urdf/romeo_small.urdf")
    notes = [n for n in world.notes if "RShoulderYawLink" in n]
    assert len(notes) == 1 and "triangle inequality" in notes[0], world.notes
    assert notes[0].startswith("line 547: link \"RShoulderYawLink\".inertial: principal moments"), notes[0]


def test_the_refusal_list_names_real_files():
    missing = [rel for rel in REFUSED if not (ROBOTS / rel).exists()]
    assert not missing, f"not in example-robot-data: {missing}"
    print(f"{len(URDFS)} robot files; {len(REFUSED)} refused (mimic joints, one inertia no body has)")
