"""Energy of the thesis double pendulum, simulated from Python, plotted as a PNG.

    pip install matplotlib   # plus the plume wheel: see the README
    python examples/energy_plot.py [--scene SCENE] [--out energy_plot.png] [--duration 60]

Top: kinetic, potential and total energy under the scene's integrator (semi-implicit
Euler at dt = 1/60 s). Bottom: the drift of the total energy, E(t) − E(0), for the same
step with three integrators, on a symmetric-log axis: semi-implicit Euler gains energy
on this non-separable system (about 2.3·m·g·L over 60 s, a property of the map — see
tests/fixtures/README.md); RK4 and implicit midpoint drift by orders of magnitude less.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import plume  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def energies(world, duration):
    """(t, kinetic, potential) sampled at every step for `duration` seconds."""
    steps = int(round(duration / world.dt))
    out = np.empty((steps + 1, 3))
    out[0] = (world.time, *world.energy())
    for k in range(1, steps + 1):
        world.step()
        out[k] = (world.time, *world.energy())
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", type=Path, default=REPO / "scenes" / "double_pendulum_45.toml")
    parser.add_argument("--out", type=Path, default=Path("energy_plot.png"))
    parser.add_argument("--duration", type=float, default=60.0, help="simulated seconds (default 60)")
    args = parser.parse_args()

    world = plume.load(args.scene)
    main_run = energies(world, args.duration)

    drifts = {}
    for integrator in ("semi-implicit-euler", "rk4", "implicit-midpoint"):
        world.reset()
        world.integrator = integrator
        run = energies(world, args.duration)
        total = run[:, 1] + run[:, 2]
        drifts[integrator] = (run[:, 0], total - total[0])

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    t, kinetic, potential = main_run.T
    top.plot(t, kinetic, label="kinetic", linewidth=0.8)
    top.plot(t, potential, label="potential", linewidth=0.8)
    top.plot(t, kinetic + potential, label="total", color="black", linewidth=1.2)
    top.set_ylabel("energy (J)")
    top.set_title(f"{args.scene.name}: {world.dof}-dof, dt = {world.dt:.4g} s, semi-implicit Euler")
    top.legend(loc="upper right")
    for integrator, (t, drift) in drifts.items():
        bottom.plot(t, drift, label=integrator, linewidth=0.8)
    bottom.axhline(0.0, color="gray", linewidth=0.5)
    bottom.set_yscale("symlog", linthresh=1e-6)
    bottom.set_xlabel("simulated time (s)")
    bottom.set_ylabel("E(t) − E(0) (J)")
    bottom.legend(loc="lower right")
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
