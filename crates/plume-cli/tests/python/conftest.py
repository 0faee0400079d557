"""The `plume` binary under test: PLUME_BIN, or the one cargo builds."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[4]


@pytest.fixture(scope="session")
def plume():
    if "PLUME_BIN" in os.environ:
        return os.environ["PLUME_BIN"]
    subprocess.run(["cargo", "build", "-q", "-p", "plume-cli"], cwd=REPO, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return str(target / "debug" / "plume")
