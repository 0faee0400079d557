"""The Pinocchio fixtures (tests/fixtures/aba, format in tests/fixtures/README.md) through
the Python API: each fixture scene becomes a TOML scene, loaded with World.from_toml."""

import numpy as np
import pytest

import plume
from support import aba_fixtures, fixture_scene_toml

FIXTURES = aba_fixtures()


def rel_err(got, want):
    """max |Δ| / max |want|: the fixtures' own measure (README: rel_err_*)."""
    return np.max(np.abs(np.asarray(got) - want)) / max(np.max(np.abs(want)), 1e-300)


def world_for(fixture):
    world = plume.World.from_toml(fixture_scene_toml(fixture["scene"]), file=fixture["scene"]["name"])
    world.q, world.qd, world.tau = fixture["q"], fixture["qd"], fixture["tau"]
    return world


def test_every_fixture_is_present():
    assert len(FIXTURES) == 83


@pytest.mark.parametrize("name,fixture", FIXTURES, ids=[n for n, _ in FIXTURES])
def test_forward_matches_the_extended_precision_reference(name, fixture):
    world = world_for(fixture)
    assert world.dof == len(fixture["q"])
    world.forward()
    # The fixture authors' bound: 1e-10 relative for random scenes, looser only where
    # M is badly conditioned (an O(n) ABA in f64 lands near 1e-13).
    err = rel_err(world.qdd, np.array(fixture["qdd_longdouble"]))
    assert err <= fixture["tol_rel_hint"], f"{name}: relative error {err:e}"


@pytest.mark.parametrize("name,fixture", FIXTURES, ids=[n for n, _ in FIXTURES])
def test_energy_inverse_dynamics_and_mass_matrix_match(name, fixture):
    world = world_for(fixture)
    kinetic, potential = world.energy()
    want = fixture["energy"]
    # Energies are sums of O(1e4) terms in f64: 1e-12 of their scale is round-off plus
    # margin (the same bound as the Rust fixture test).
    scale = abs(want["kinetic"]) + abs(want["potential"])
    assert abs(kinetic - want["kinetic"]) <= 1e-12 * scale
    assert abs(potential - want["potential"]) <= 1e-12 * scale

    q, qd, tau = (np.array(fixture[k]) for k in ("q", "qd", "tau"))
    qdd = np.array(fixture["qdd_longdouble"])
    m = world.mass_matrix(q)
    h = world.inverse_dynamics(q, qd, np.zeros_like(q))
    rnea = world.inverse_dynamics(q, qd, qdd)
    # τ = M·q̈ + h, and RNEA(q̈) = τ, each in f64 from an exact q̈: the error is round-off
    # in sums of terms as large as |M|·|q̈| and |h|, so judge it on that scale: the worst
    # fixture is at 6e-16 of it, and 1e-13 leaves two orders of margin.
    size = max(np.max(np.abs(m)) * np.max(np.abs(qdd)), np.max(np.abs(h)), np.max(np.abs(tau)))
    assert np.max(np.abs(m @ qdd + h - tau)) <= 1e-13 * size
    assert np.max(np.abs(rnea - tau)) <= 1e-13 * size
    np.testing.assert_array_equal(m, m.T)
