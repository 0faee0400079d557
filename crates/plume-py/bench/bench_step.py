"""What the Python bindings cost on top of plume's Rust step.

    python crates/plume-py/bench/bench_step.py [--rounds 3]

Run it in the virtual environment holding a release build of the wheel (`maturin develop
--release -m crates/plume-py/Cargo.toml`); it builds and runs the Rust side itself with
`cargo run --release -p plume-py --example batch_rust` (same workspace, same release
profile), so run it from the repository with cargo on PATH.

1. `World.step()` call overhead, on the thesis double pendulum: the time per call of
   `world.step()` in a Python loop, minus the time per step of one `world.step(n)` call
   with large n (the same build stepping in Rust with no Python in between). The
   difference is what Python adds per call: the interpreter's loop, the method call,
   argument parsing, the borrow of the object. Target: ≤ 1 µs.
2. `Batch(scene, 4096).step()` against Rust: the time per step of a 4096-copy batch
   stepped from Python — one `step()` call per step, and one `step(n)` call — against a
   Rust program stepping the same 4096-copy world in a plain loop (examples/batch_rust.rs).
   Target: within 10 %.

Times are the thread's CPU time (time.thread_time here, the same clock in the Rust
program), the best of several interleaved runs: on a shared machine, time spent
preempted does not count, and the minimum is the run least disturbed by other work. dt = 1 ms (a step costs the same at
any dt; a small one keeps the chaotic pendulum far from divergence over long runs).
"""

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

# One thread on both sides, whatever the caller's PLUME_THREADS: the clock is one
# thread's CPU time, which would not count the work a batch step hands to plume's other
# threads (`Batch.threads`). Set before the first World is made, and inherited by the
# Rust program.
os.environ["PLUME_THREADS"] = "1"

import plume  # noqa: E402

REPO = Path(__file__).resolve().parents[3]
SCENE = REPO / "scenes" / "double_pendulum_45.toml"
DT = 1e-3
BATCH = 4096


def fresh_world():
    world = plume.load(SCENE)
    world.dt = DT
    world.step()  # builds the chain groups, outside the timing
    return world


def fresh_batch():
    batch = plume.Batch(SCENE, BATCH)
    batch.dt = DT
    batch.step()
    return batch


def per_call(make, steps):
    """Seconds per step, taking the steps with one `step()` call each from Python."""
    step = make().step
    started = time.thread_time()
    for _ in range(steps):
        step()
    return (time.thread_time() - started) / steps


def per_step(make, steps):
    """Seconds per step of one `step(steps)` call (a Rust loop, without the GIL)."""
    sim = make()
    started = time.thread_time()
    sim.step(steps)
    return (time.thread_time() - started) / steps


def empty_loop(steps):
    started = time.thread_time()
    for _ in range(steps):
        pass
    return (time.thread_time() - started) / steps


def rust(count, steps, runs):
    """Seconds per step of the best of `runs` runs in the Rust program."""
    cmd = ["cargo", "run", "-q", "--release", "-p", "plume-py", "--example", "batch_rust", "--"]
    args = [str(SCENE), str(count), str(steps), str(DT), str(runs)]
    out = subprocess.run([*cmd, *args], cwd=REPO, capture_output=True, text=True, env=os.environ)
    if out.returncode != 0:
        sys.exit(f"batch_rust failed:\n{out.stderr}")
    return float(out.stdout.split()[1]) * 1e-9


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    parser.add_argument("--runs", type=int, default=5, help="timed runs per round and kind (default 5)")
    parser.add_argument("--world-steps", type=int, default=20_000, help="steps per World run")
    parser.add_argument("--batch-steps", type=int, default=20, help="steps per Batch run")
    args = parser.parse_args()
    s, b, r = args.world_steps, args.batch_steps, args.runs

    t = {k: [] for k in ("call", "step", "loop", "rust", "b_call", "b_step", "b_rust")}
    for _ in range(args.rounds):
        t["rust"].append(rust(1, s, r))
        t["b_rust"].append(rust(BATCH, b, r))
        for _ in range(r):
            t["call"].append(per_call(fresh_world, s))
            t["step"].append(per_step(fresh_world, s))
            t["loop"].append(empty_loop(s))
            t["b_call"].append(per_call(fresh_batch, b))
            t["b_step"].append(per_step(fresh_batch, b))
    best = {k: min(v) for k, v in t.items()}

    ns = 1e9
    print(f"plume {plume.__version__}, {SCENE.name}, dt = {DT} s, best of {args.rounds} x {r} runs")
    print(f"World.step() on the double pendulum ({s} steps per run):")
    print(f"  pure Rust program (batch_rust)    {best['rust'] * ns:8.0f} ns per step")
    print(f"  one world.step(n)                 {best['step'] * ns:8.0f} ns per step")
    print(f"  Python loop of world.step()       {best['call'] * ns:8.0f} ns per call")
    print(f"  overhead per call vs step(n)      {(best['call'] - best['step']) * ns:8.0f} ns  (target <= 1000 ns)")
    print(f"  overhead per call vs pure Rust    {(best['call'] - best['rust']) * ns:8.0f} ns")
    print(f"    of which the empty Python loop  {best['loop'] * ns:8.0f} ns")
    rust_ms = best["b_rust"]
    print(f"Batch of {BATCH} double pendulums ({b} steps per run):")
    print(f"  pure Rust program (batch_rust)    {rust_ms * 1e3:8.3f} ms per step")
    for key, label in (("b_call", "batch.step() once per step"), ("b_step", "one batch.step(n)")):
        print(f"  {label:<32}  {best[key] * 1e3:8.3f} ms per step  ({best[key] / rust_ms - 1:+.1%})")
    print("  target: within 10 % of Rust")


if __name__ == "__main__":
    main()
