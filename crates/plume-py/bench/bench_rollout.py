"""Batch.rollout against the same loop in Rust.

    python crates/plume-py/bench/bench_rollout.py [--rounds 3] [--steps 1000]

`Batch(double pendulum, 4096).rollout(tau, steps, record=("q", "qd"))` with τ held,
against examples/batch_rust.rs in `rollout` mode: the same world stepped in a Rust loop
that copies q and q̇ of every copy into preallocated buffers each step. Both on one
thread (PLUME_THREADS=1: the clock is one thread's CPU time), interleaved rounds, the
best run of each. Target: within 5 %. Run it in the virtual environment holding a
release build of the wheel, from the repository, with cargo on PATH.
"""

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

os.environ["PLUME_THREADS"] = "1"  # before the first World; the Rust program inherits it

import numpy as np  # noqa: E402

import plume  # noqa: E402

REPO = Path(__file__).resolve().parents[3]
SCENE = REPO / "scenes" / "double_pendulum_45.toml"
DT = 1e-3
BATCH = 4096


def python_rollout(steps):
    batch = plume.Batch(SCENE, BATCH)
    batch.dt = DT
    batch.step()  # builds the chain groups, outside the timing (as the Rust side does)
    tau = np.zeros((BATCH, batch.nv))
    started = time.thread_time()
    out = batch.rollout(tau, steps=steps, record=("q", "qd"))
    elapsed = time.thread_time() - started
    assert out["q"].shape == (steps + 1, BATCH, 2)
    return elapsed / steps


def rust_rollout(steps, runs):
    cmd = ["cargo", "run", "-q", "--release", "-p", "plume-py", "--example", "batch_rust", "--"]
    args = [str(SCENE), str(BATCH), str(steps), str(DT), str(runs), "rollout"]
    out = subprocess.run([*cmd, *args], cwd=REPO, capture_output=True, text=True, env=os.environ)
    if out.returncode != 0:
        sys.exit(f"batch_rust failed:\n{out.stderr}")
    return float(out.stdout.split()[1]) * 1e-9


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--runs", type=int, default=3, help="timed runs per round and side")
    parser.add_argument("--steps", type=int, default=1000)
    args = parser.parse_args()
    py, rs = [], []
    for _ in range(args.rounds):
        rs.append(rust_rollout(args.steps, args.runs))
        py.extend(python_rollout(args.steps) for _ in range(args.runs))
    best_py, best_rs = min(py), min(rs)
    print(f"plume {plume.__version__}: rollout of {BATCH} double pendulums, {args.steps} steps, q and qd recorded")
    print(f"  Rust loop (batch_rust rollout)  {best_rs * 1e3:8.3f} ms per step")
    print(f"  Batch.rollout                   {best_py * 1e3:8.3f} ms per step  ({best_py / best_rs - 1:+.1%})")
    print("  target: within 5 % of Rust")


if __name__ == "__main__":
    main()
