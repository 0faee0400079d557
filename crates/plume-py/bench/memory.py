"""Memory per link of a large batch, as the operating system sees it.

    python crates/plume-py/bench/memory.py [--count 100000]

Builds `plume.Batch(double pendulum, count)` in a fresh process, steps it once (which
builds the chain buffers and sizes every integrator buffer) and reads the process's
resident set size (RSS, /proc/self/statm) before and after: the difference is what the
batch costs, ECS components, chain constants, state, scratch and integrator buffers
included, plus whatever the allocator keeps from building it. Prints bytes per link
(the double pendulum has two). Target: ≤ 1 KiB per link.

`tests/memory.rs` counts the same world's live heap bytes exactly (a counting
allocator); this script shows what a Python user pays in resident memory.
"""

import argparse
import os
from pathlib import Path

import plume

SCENE = Path(__file__).resolve().parents[3] / "scenes" / "double_pendulum_45.toml"


def rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=100_000)
    args = parser.parse_args()
    before = rss_bytes()
    batch = plume.Batch(str(SCENE), args.count)
    batch.step()
    after = rss_bytes()
    links = 2 * args.count
    print(
        f"plume.Batch(double pendulum, {args.count}): {(after - before) / links:.0f} bytes "
        f"per link (RSS {before / 2**20:.1f} -> {after / 2**20:.1f} MiB)"
    )


if __name__ == "__main__":
    main()
