"""plume.sweep.run on a local Ray (and on local processes) against the serial loop.

    python crates/plume-py/bench/bench_sweep.py [--variations 256] [--steps 300000]

The thesis double pendulum over `--variations` initial angles, `--steps` steps each at
dt = 1 ms, q recorded: first the serial loop a user would write without the sweep
(one World per variation at dt = 1 ms, `World.rollout`, one after another in this process), then
`plume.sweep.run(..., backend="ray")` on a Ray started here with `ray.init(num_cpus=N)`
(its start-up is not timed: a cluster is up before a sweep is sent to it), then
`backend="local"`. Prints wall times and the ratios. Target: Ray ≥ 1.6× the serial
loop for ≥ 20 s of serial work, on 2 CPUs. Needs a release build of the wheel and Ray.
"""

import argparse
import os
import time
from pathlib import Path

import numpy as np

import plume
import plume.sweep

REPO = Path(__file__).resolve().parents[3]
SCENE = REPO / "scenes" / "double_pendulum_45.toml"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variations", type=int, default=256)
    parser.add_argument("--steps", type=int, default=300_000)
    parser.add_argument("--cpus", type=int, default=os.cpu_count())
    args = parser.parse_args()
    # dt = 1 ms: at the scene's 1/60 s semi-implicit Euler's energy gain makes the
    # violent starts diverge within the run.
    angles = np.linspace(0.1, 1.5, args.variations)
    variations = [{"q": [a, -a / 3], "dt": 1e-3} for a in angles]

    started = time.perf_counter()
    serial = []
    for v in variations:
        w = plume.load(SCENE)
        w.q, w.dt = v["q"], v["dt"]
        serial.append(w.rollout(w.tau, steps=args.steps, record=("q",))["q"])
    t_serial = time.perf_counter() - started

    import ray

    ray.init(num_cpus=args.cpus, include_dashboard=False, log_to_driver=False)
    try:
        started = time.perf_counter()
        out = plume.sweep.run(SCENE, variations, args.steps, backend="ray", record=("q",))
        t_ray = time.perf_counter() - started
    finally:
        ray.shutdown()
    started = time.perf_counter()
    local = plume.sweep.run(SCENE, variations, args.steps, backend="local", record=("q",), workers=args.cpus)
    t_local = time.perf_counter() - started

    same = all(np.array_equal(out["q"][k], serial[k]) and np.array_equal(local["q"][k], serial[k]) for k in range(len(serial)))
    print(f"plume {plume.__version__}: {args.variations} double pendulums x {args.steps} steps, q recorded, {args.cpus} CPUs")
    print(f"  serial loop of World.rollout   {t_serial:7.2f} s")
    print(f"  plume.sweep.run, Ray           {t_ray:7.2f} s  ({t_serial / t_ray:.2f}x the serial loop)")
    print(f"  plume.sweep.run, local         {t_local:7.2f} s  ({t_serial / t_local:.2f}x)")
    print(f"  identical to the serial loop: {same}")
    print("  target: Ray >= 1.6x the serial loop")


if __name__ == "__main__":
    main()
