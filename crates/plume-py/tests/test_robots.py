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
  τ − d·q̇, so Pinocchio gets τ − d·q̇;
- mimic joints: Pinocchio's reduced model (`mimic=True`), whose `aba` refuses them, so
  its q̈ is `M⁻¹·(τ − h)` with M from `crba` and h from `rnea` (as the project's mimic
  fixtures are made). A follower's URDF damping acts on the follower, `−d_f·q̇_f` with
  `q̇_f = m·q̇_leader`: Pinocchio's side gets `m²·d_f·q̇_leader` more on the leader.
"""

import importlib.metadata
import math
import xml.etree.ElementTree as ET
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

# Files plume refuses, each with the reason its message must give; when plume loads one
# of these, this test fails until the entry is removed (a refusal list that cannot go
# stale).
REFUSED = {
    # Its fingers' <mimic joint="index_q1"> (and the like) name joints the file does not
    # have (they are "Left_index_q1", …). Pinocchio's reduced model refuses it too.
    "alex_description/urdf/alex_psyonic_hands.urdf": r'mimic\.joint: no joint "\w+"',
    # Every link of each hand is massless (the leader LHand's LFinger11Link and all
    # the fingers that mimic it): the hand joint moves no mass, so its row of the mass
    # matrix is zero, coupled or not, and q̈ is undefined. Pinocchio's full model loads
    # the file and its `aba` returns non-finite q̈ there (tested below); its reduced
    # model refuses the file.
    "romeo_description/urdf/romeo.urdf": (
        r'link "[LR]\w+Link"\.mass: the joint moves only massless links'
    ),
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


def pinocchio_model(path, floating_base, mimic=True):
    """Pinocchio's model (with `mimic`, its reduced model where the file has mimic
    joints), or None when Pinocchio itself refuses the file."""
    try:
        if floating_base:
            return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer(), mimic=mimic)
        return pin.buildModelFromUrdf(str(path), mimic=mimic)
    except (RuntimeError, ValueError):
        return None


def followers(path):
    """The file's moving mimic joints, resolved to their first leader that is no
    follower: {follower: (leader, multiplier, offset, damping, (lower, upper))}. Read from
    the URDF itself, independently of both libraries' parsers."""
    # Direct children only: a <transmission> names joints in <joint> elements of its own.
    joints = {j.get("name"): j for j in ET.parse(path).getroot().findall("joint")}

    def mimic_of(j):
        m = j.find("mimic")
        if m is None or j.get("type") == "fixed":
            return None
        return m.get("joint"), float(m.get("multiplier", 1)), float(m.get("offset", 0))

    out = {}
    for name, j in joints.items():
        first = mimic_of(j)
        if first is None:
            continue
        leader, mult, off = first
        while leader in joints and mimic_of(joints[leader]) is not None:
            up, m2, o2 = mimic_of(joints[leader])
            leader, mult, off = up, mult * m2, mult * o2 + off
        dyn, lim = j.find("dynamics"), j.find("limit")
        damping = float(dyn.get("damping", 0)) if dyn is not None else 0.0
        rng = (float(lim.get("lower", 0)), float(lim.get("upper", 0))) if lim is not None else (0.0, 0.0)
        out[name] = (leader, mult, off, damping, rng)
    return out


def has_mimic(model):
    return any(model.joints[j].shortname() == "JointModelMimic" for j in range(1, model.njoints))


def leader_range(model, jid, follows):
    """The leader `jid`'s range narrowed so that each of its followers stays inside its
    own (a URDF revolute or prismatic joint's range; both 0 is none)."""
    iq = model.joints[jid].idx_q
    lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
    name = model.names[jid]
    for leader, m, o, _, (f_lo, f_hi) in follows.values():
        if leader != name or (f_lo == 0 and f_hi == 0) or m == 0:
            continue
        a, b = sorted(((f_lo - o) / m, (f_hi - o) / m))
        lo, hi = max(lo, a), min(hi, b)
    return lo, hi


def expected_qdd(model, data, q, v, tau, follows):
    """Pinocchio's q̈ with plume's URDF damping taken from τ: `aba` where it can, the
    reduced `M⁻¹·(τ − h)` with mimic joints."""
    tau = tau - np.asarray(model.damping) * v
    if not has_mimic(model):
        return pin.aba(model, data, q, v, tau).copy()
    for leader, m, _, d, _ in follows.values():
        iv = model.joints[model.getJointId(leader)].idx_v
        tau[iv] -= m * m * d * v[iv]
    mass = pin.crba(model, data, q).copy()
    mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
    h = pin.rnea(model, data, q, v, np.zeros(model.nv)).copy()
    return np.linalg.solve(mass, tau - h)


def full_tree_qdd(model, data, q, v, tau, follows):
    """For a file whose mimic joints Pinocchio's reduced model refuses: Pinocchio's full
    model (every mimic joint a joint of its own) with the coupling applied here. The
    followers of (q, v) are put on their leaders, then `Gᵀ·M·G·q̈ = Gᵀ·(τ − d∘v − h)`
    with M from `crba`, h from `rnea` and d the damping of every joint, followers'
    included. Returns (q, v, the full q̈ = G·q̈)."""
    idx = {model.names[j]: model.joints[j] for j in range(1, model.njoints)}
    q, v, tau = q.copy(), v.copy(), tau.copy()
    g = np.eye(model.nv)
    for name, (leader, m, o, _, _) in follows.items():
        f, lead = idx[name], idx[leader]
        assert f.nq == 1 and lead.nq == 1, f"{name}: a 1-dof mimic joint"
        q[f.idx_q] = m * q[lead.idx_q] + o
        v[f.idx_v] = m * v[lead.idx_v]
        tau[f.idx_v] = 0.0
        g[:, f.idx_v] = 0.0
        g[f.idx_v, lead.idx_v] = m
    keep = [c for c in range(model.nv) if g[:, c].any()]
    g = g[:, keep]
    mass = pin.crba(model, data, q).copy()
    mass = np.triu(mass) + np.triu(mass, 1).T
    h = pin.rnea(model, data, q, v, np.zeros(model.nv)).copy()
    rhs = tau - np.asarray(model.damping) * v - h
    reduced = np.linalg.solve(g.T @ mass @ g, g.T @ rhs)
    return q, v, g @ reduced


def random_state(model, rng, follows):
    """A Pinocchio (q, q̇, τ) inside the joint and effort limits, mimic joints' too:
    Pinocchio's `aba` knows neither, and plume's joint stops push only past an end
    (`World.forward` engages a stop only where the joint already is past it)."""
    q = pin.neutral(model)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        iq, nq = jm.idx_q, jm.nq
        if nq == 0:  # a mimic joint: no coordinate of its own
            continue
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
            lo, hi = leader_range(model, j, follows)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                lo, hi = -np.pi, np.pi
            # PR2's grippers: followers at ±q narrow the leader's range to the point 0.
            q[iq] = rng.uniform(lo, hi) if hi > lo else lo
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
    out = np.zeros(nv)  # mimic joints' entries stay 0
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
    follows = followers(path)
    model = pinocchio_model(path, floating_base)
    # Pinocchio's reduced model refuses some mimic joints ("The parent joint of the mimic
    # joint is not in the kinematic tree"): its full model, with the coupling applied
    # here, is the reference then.
    full = model is None and follows
    if full:
        model = pinocchio_model(path, floating_base, mimic=False)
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
    # Random states at up to full effort and speed drive light links past the default
    # divergence bound (|q̈| ≤ 1e6, up to ~3e6 here); this compares q̈, bounds aside.
    world.max_qdd = math.inf
    root = world.joint_names[0] if floating_base else None  # plume names the free joint after the root link
    layout = plume_layout(world, model, root)
    assert world.nv == model.nv - (len(follows) if full else 0)
    dofs = [iv for jm, _, _ in layout for iv in range(jm.idx_v, jm.idx_v + jm.nv)]
    data = model.createData()
    rng = np.random.default_rng(len(rel))
    worst = 0.0
    for _ in range(STATES):
        q, v, tau = random_state(model, rng, follows)
        if full:
            q, v, expected = full_tree_qdd(model, data, q, v, tau, follows)
        else:
            expected = expected_qdd(model, data, q, v, tau, follows)
        world.q, world.qd, world.tau = to_plume(layout, q, v, tau, world.nq, world.nv)
        world.forward()
        got = from_plume(layout, world.qdd, model.nv)[dofs]
        expected = expected[dofs]
        positions = world.joint_positions()
        for name, (leader, m, o, _, _) in follows.items():
            assert positions[name] == m * positions[leader] + o, f"{rel}: {name} is off its leader"
        scale = max(1.0, np.abs(expected).max())
        diff = np.abs(got - expected)
        err = diff.max() / scale
        worst = max(worst, err)
        where = joint_of(model, dofs[int(diff.argmax())])
        assert err <= RTOL, f"{rel}: q̈ differs from Pinocchio's by {err:.2e} (relative) at {where}"
    kind = f", {len(follows)} mimic joints" + (" against the full tree" if full else "") if follows else ""
    print(f"robot {rel}: matched (largest relative difference {worst:.1e}{kind})")


def test_notes_name_the_link_whose_inertia_no_body_has():
    # romeo_small.urdf's RShoulderYawLink: principal moments that break I₁ + I₂ ≥ I₃
    # (Pinocchio and plume simulate it as given; plume says so).
    world = plume.load(ROBOTS / "romeo_description/urdf/romeo_small.urdf")
    notes = [n for n in world.notes if "RShoulderYawLink" in n]
    assert len(notes) == 1 and "triangle inequality" in notes[0], world.notes
    assert notes[0].startswith("line 547: link \"RShoulderYawLink\".inertial: principal moments"), notes[0]


def test_romeos_hands_move_no_mass_in_pinocchio_either():
    # The reason romeo.urdf is refused holds for the reference too: in Pinocchio's full
    # model the hand joints' rows of M are exactly zero (with every finger coupled to
    # them, G^T M G has the same zero row) and its aba has no finite q̈.
    model = pin.buildModelFromUrdf(str(ROBOTS / "romeo_description/urdf/romeo.urdf"))
    data = model.createData()
    q = pin.neutral(model)
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    follows = followers(ROBOTS / "romeo_description/urdf/romeo.urdf")
    for hand in ("LHand", "RHand"):
        rows = [model.joints[model.getJointId(n)].idx_v for n, f in follows.items() if f[0] == hand]
        rows.append(model.joints[model.getJointId(hand)].idx_v)
        assert len(rows) == 12, rows  # the hand and its eleven fingers
        assert np.all(mass[rows] == 0.0), f"{hand}: some coupled joint moves mass"
    qdd = pin.aba(model, data, q, np.zeros(model.nv), np.zeros(model.nv))
    assert not np.isfinite(qdd).all()


def test_the_refusal_list_names_real_files():
    missing = [rel for rel in REFUSED if not (ROBOTS / rel).exists()]
    assert not missing, f"not in example-robot-data: {missing}"
    print(f"{len(URDFS)} robot files; {len(REFUSED)} refused (see REFUSED for why)")
