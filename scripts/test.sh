#!/usr/bin/env bash
# Every test of the project, Rust and Python: the README's test command.
# Needs the Rust toolchain, Python ≥ 3.9 with pip, and maturin; installs the rest
# (numpy, pytest, mcap with its protobuf decoder and Foxglove's protobuf schemas for
# reading traces back, websockets and jsonschema for the live view and the robot file,
# matplotlib, Pinocchio's `pin` with `example-robot-data` for the robot-file
# comparison, and Ray and tqdm for the sweeps and progress bars) into .venv.
set -euo pipefail
cd "$(dirname "$0")/.."
# rapier's single-precision build (the f32 feature; f64 is the default) in the same run:
# a separate `cargo test -p plume-rapier --features f32` resolves the dependencies'
# features for that package alone and recompiled plume-core and most of the tree
# (~11 min of a cold run).
cargo test --workspace --features plume-rapier/f32
# The Python tests compare with the `plume` command: the one the CLI's tests just built
# (test profile), instead of building it again in the dev profile.
export PLUME_BIN="$(realpath "${CARGO_TARGET_DIR:-target}")/debug/plume"
# Python: build the wheel into a local virtual environment, then run the bindings'
# tests and the CLI's trace tests (MCAP read back by PyPI's independent `mcap` reader).
python3 -m venv .venv
VIRTUAL_ENV="$PWD/.venv" maturin develop --release --quiet -E test,plot -m crates/plume-py/Cargo.toml
# --durations: the slowest tests, for the record of where a cold run spends its time.
.venv/bin/python -m pytest -q --durations=10 crates/plume-cli/tests/python crates/plume-py/tests
