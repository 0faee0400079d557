"""Helpers shared by the plume Python tests: paths, and the Pinocchio fixtures as scenes."""

import json
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
SCENES = REPO / "scenes"
FIXTURES = REPO / "tests" / "fixtures"
DOUBLE = SCENES / "double_pendulum_45.toml"


def toml_number(x):
    """A float as TOML reads it back exactly (Python's repr round-trips)."""
    return repr(float(x))


def toml_vector(v):
    return "[" + ", ".join(toml_number(x) for x in v) + "]"


def fixture_scene_toml(scene):
    """A fixture scene (tests/fixtures/README.md) as a plume TOML scene.

    Parent -1 is the world, otherwise the index of an earlier link; `origin_xyz/rpy` are
    URDF's, as TOML's `xyz`/`rpy` are; inertia entries are [ixx, iyy, izz, ixy, ixz, iyz]
    in both formats.
    """
    lines = [
        "[world]",
        f"gravity = {toml_vector(scene['gravity'])}",
        f"dt = {toml_number(scene.get('dt', 0.01))}",
        f"duration = {toml_number(scene.get('duration', 1.0))}",
    ]
    links = scene["links"]
    for link in links:
        joint = link["joint"]
        parent = "world" if link["parent"] == -1 else links[link["parent"]]["name"]
        lines += [
            "",
            "[[link]]",
            f"name = {json.dumps(link['name'])}",
            f"parent = {json.dumps(parent)}",
            f"mass = {toml_number(link['mass'])}",
            f"com = {toml_vector(link['com'])}",
            f"inertia = {toml_vector(link['inertia'])}",
            "[link.joint]",
            f"type = {json.dumps(joint['type'])}",
            f"axis = {toml_vector(joint['axis'])}",
            f"xyz = {toml_vector(joint['origin_xyz'])}",
            f"rpy = {toml_vector(joint['origin_rpy'])}",
            f"q = {toml_number(link.get('q0', 0.0))}",
            f"qd = {toml_number(link.get('qd0', 0.0))}",
        ]
    return "\n".join(lines) + "\n"


def aba_fixtures():
    """Every tests/fixtures/aba/*.json as (file name, parsed JSON), sorted."""
    paths = sorted((FIXTURES / "aba").glob("*.json"))
    return [(p.name, json.loads(p.read_text())) for p in paths]
