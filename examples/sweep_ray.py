"""Energy drift of the thesis double pendulum over a grid of initial angles × integrators,
swept with Ray, plotted as heat maps (PNG).

    pip install "plume[ray,plot]"   # or: pip install ray matplotlib, plus the wheel
    python examples/sweep_ray.py [--grid 16] [--duration 10] [--out sweep_ray.png]
    python examples/sweep_ray.py --address ray://head-node:10001   # a real cluster

Each variation starts the pendulum at rest at (θ₁, θ₂) from the grid and runs it for
`--duration` seconds at the scene's dt = 1/60 s under one integrator; `plume.sweep.run`
spreads the variations over Ray tasks (on this machine unless `--address` names a
cluster; `--backend local` uses worker processes instead, without Ray). The plot shows
log₁₀ |E(T) − E(0)| in J per grid point, one panel per integrator: semi-implicit Euler
drifts where the motion is violent, RK4 and implicit midpoint far less.
"""

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import plume  # noqa: E402
import plume.sweep  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
INTEGRATORS = ("semi-implicit-euler", "rk4", "implicit-midpoint")


def total_energy(world, q, qd):
    world.q, world.qd = q, qd
    return sum(world.energy())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", type=Path, default=REPO / "scenes" / "double_pendulum_45.toml")
    parser.add_argument("--grid", type=int, default=16, help="angles per axis")
    parser.add_argument("--duration", type=float, default=10.0, help="seconds simulated")
    parser.add_argument("--out", type=Path, default=Path("sweep_ray.png"))
    parser.add_argument("--backend", choices=("ray", "local"), default="ray")
    parser.add_argument("--address", help="a Ray cluster to connect to (default: start one here)")
    parser.add_argument("--num-cpus", type=int, help="CPUs of the local Ray (default: all)")
    args = parser.parse_args()

    world = plume.load(args.scene)
    steps = int(round(args.duration / world.dt))
    angles = np.linspace(-np.pi * 0.9, np.pi * 0.9, args.grid)
    grid = [(a, b) for a in angles for b in angles]
    variations = [{"q": [a, b], "qd": [0.0, 0.0], "integrator": i} for i in INTEGRATORS for a, b in grid]

    if args.backend == "ray":
        import ray

        ray.init(address=args.address, num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
    started = time.perf_counter()
    out = plume.sweep.run(args.scene, variations, steps, backend=args.backend, record=("q", "qd"))
    elapsed = time.perf_counter() - started
    diverged = [s for s in out["status"] if s != "completed"]
    print(f"{len(variations)} variations × {steps} steps in {elapsed:.2f} s ({args.backend}); {len(diverged)} diverged")

    drift = np.full(len(variations), np.nan)
    for k in range(len(variations)):
        if out["status"][k] == "completed":
            e0 = total_energy(world, out["q"][k, 0], out["qd"][k, 0])
            e1 = total_energy(world, out["q"][k, -1], out["qd"][k, -1])
            drift[k] = np.log10(max(abs(e1 - e0), 1e-16))
    drift = drift.reshape(len(INTEGRATORS), args.grid, args.grid)

    fig, axes = plt.subplots(1, len(INTEGRATORS), figsize=(4.2 * len(INTEGRATORS), 4), constrained_layout=True)
    extent = [angles[0], angles[-1], angles[0], angles[-1]]
    lo, hi = np.nanmin(drift), np.nanmax(drift)
    for ax, name, d in zip(axes, INTEGRATORS, drift):
        image = ax.imshow(d.T, origin="lower", extent=extent, vmin=lo, vmax=hi, cmap="viridis")
        ax.set(title=name, xlabel="θ₁(0) (rad)", ylabel="θ₂(0) (rad)")
    fig.colorbar(image, ax=axes, label=f"log₁₀ |E({args.duration:g} s) − E(0)| (J)")
    fig.suptitle(f"double pendulum, dt = {world.dt:.4g} s: energy drift over initial angles")
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
