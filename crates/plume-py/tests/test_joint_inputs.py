"""World.set_damping, set_spring, set_limit, set_effort_limit, set_armature: each changes
the joint's q̈ as its law says, None removes it, reset() returns to the scene's, and bad
values are ValueErrors naming the field."""

import pytest

import plume

# A rotor in zero gravity: a 2 kg body centred on its revolute joint (z), I_zz = 0.5, so
# the joint's inertia is I_zz alone and q̈ = (τ + joint forces) / (I_zz + armature).
ROTOR = """
[world]
gravity = [0.0, 0.0, 0.0]
dt = 0.01
duration = 1.0

[[link]]
name = "rotor"
parent = "world"
mass = 2.0
com = [0.0, 0.0, 0.0]
inertia = [0.3, 0.4, 0.5, 0.0, 0.0, 0.0]
[link.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
q = 0.3
qd = 2.0
"""
I_ZZ = 0.5

# q̈ is one division of sums of a few O(1) products: equal to a few ulps, so 1e-12
# absolute is round-off with a wide margin, yet far below any missing term (≥ 0.1 here).
ROUND_OFF = 1e-12


def rotor():
    return plume.World.from_toml(ROTOR)


def qdd(world):
    world.forward()
    return float(world.qdd[0])


def test_the_rotor_spins_freely_without_inputs():
    assert qdd(rotor()) == 0.0


def test_damping_brakes_the_joint_and_none_removes_it():
    world = rotor()
    world.set_damping("rotor", 0.25)
    assert abs(qdd(world) - (-0.25 * 2.0 / I_ZZ)) < ROUND_OFF
    world.set_damping("rotor", None)
    assert qdd(world) == 0.0


def test_a_spring_pulls_towards_its_rest_position():
    world = rotor()
    world.set_spring("rotor", 4.0, rest=0.1)
    assert abs(qdd(world) - (-4.0 * (0.3 - 0.1) / I_ZZ)) < ROUND_OFF
    world.set_spring("rotor", None)
    assert qdd(world) == 0.0


def test_armature_adds_to_the_joint_inertia():
    world = rotor()
    world.tau = [1.5]
    world.set_armature("rotor", 0.25)
    assert abs(qdd(world) - 1.5 / (I_ZZ + 0.25)) < ROUND_OFF
    world.set_armature("rotor", None)
    assert abs(qdd(world) - 1.5 / I_ZZ) < ROUND_OFF


def test_an_effort_limit_clamps_the_applied_force():
    world = rotor()
    world.tau = [3.0]
    world.set_effort_limit("rotor", 1.0)
    assert abs(qdd(world) - 1.0 / I_ZZ) < ROUND_OFF
    world.tau = [-3.0]
    assert abs(qdd(world) - (-1.0 / I_ZZ)) < ROUND_OFF
    world.set_effort_limit("rotor", None)
    assert abs(qdd(world) - (-3.0 / I_ZZ)) < ROUND_OFF


def test_a_limit_stops_the_joint_past_its_end_and_not_inside():
    world = rotor()
    world.qd = [0.0]
    # q = 0.3 inside the range: the stop costs nothing.
    world.set_limit("rotor", (-1.0, 1.0), stiffness=100.0, damping=0.0)
    assert qdd(world) == 0.0
    # Past the upper end by 0.2: the stop pushes back.
    world.set_limit("rotor", (-1.0, 0.1), stiffness=100.0, damping=0.0)
    assert qdd(world) < -1.0
    # Driven into the default stop (critically damped, time constant ~2·dt), the joint
    # comes to rest on it: 2 s is 100 time constants.
    world.set_limit("rotor", (-1.0, 0.1))
    world.q = [0.0]
    world.qd = [2.0]
    world.step(200)
    assert abs(float(world.q[0]) - 0.1) < 0.05
    assert abs(float(world.qd[0])) < 0.01
    world.set_limit("rotor", None)
    assert qdd(world) == 0.0


def test_reset_returns_to_the_scenes_joints():
    world = rotor()
    world.set_damping("rotor", 1.0)
    world.reset()
    assert qdd(world) == 0.0


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda w: w.set_damping("rotor", -1.0), "damping"),
        (lambda w: w.set_spring("rotor", -1.0), "stiffness"),
        (lambda w: w.set_armature("rotor", float("nan")), "armature"),
        (lambda w: w.set_limit("rotor", (1.0, -1.0)), "lower"),
        (lambda w: w.set_effort_limit("rotor", 0.0), "effort"),
        (lambda w: w.set_damping("nobody", 1.0), "link_name"),
    ],
)
def test_bad_values_are_value_errors_naming_the_field(call, field):
    world = rotor()
    with pytest.raises(ValueError, match=field):
        call(world)
    assert qdd(world) == 0.0  # nothing was set
