"""Shared fixtures of the plume Python tests.

Run from the repository root, inside the virtual environment the wheel is installed in:
`python -m pytest crates/plume-py/tests`. The tests that compare with the `plume` command
build it with cargo unless PLUME_BIN names one (as crates/plume-cli/tests/python does).
"""

import os
import subprocess
from pathlib import Path

import pytest

import plume
from support import DOUBLE, REPO


@pytest.fixture
def double():
    """The thesis double pendulum started at 45°, semi-implicit Euler at dt = 1/60 s."""
    return plume.load(DOUBLE)


@pytest.fixture(scope="session")
def plume_cli():
    """Path to the `plume` command, for comparing messages and traces with it."""
    if "PLUME_BIN" in os.environ:
        return os.environ["PLUME_BIN"]
    subprocess.run(["cargo", "build", "-q", "-p", "plume-cli"], cwd=REPO, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return str(target / "debug" / "plume")
