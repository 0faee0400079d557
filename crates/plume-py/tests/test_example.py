"""examples/energy_plot.py runs and writes a PNG (needs matplotlib, which the README's
test command installs; skipped where it is missing)."""

import subprocess
import sys

import pytest

from support import REPO

pytest.importorskip("matplotlib")


def test_energy_plot_writes_a_png(tmp_path):
    out = tmp_path / "energy.png"
    result = subprocess.run(
        [sys.executable, str(REPO / "examples" / "energy_plot.py"), "--out", str(out), "--duration", "2"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {out}" in result.stdout


def test_sweep_ray_writes_a_heat_map(tmp_path):
    pytest.importorskip("ray", reason="Ray is not installed (pip install 'plume[ray]')")
    out = tmp_path / "sweep.png"
    result = subprocess.run(
        [
            sys.executable,
            str(REPO / "examples" / "sweep_ray.py"),
            "--out",
            str(out),
            "--grid",
            "3",
            "--duration",
            "1",
            "--num-cpus",
            "2",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "27 variations × 60 steps" in result.stdout and f"wrote {out}" in result.stdout
