#!/usr/bin/env bash
# Every test of the project, Rust and Python: the README's test command.
# Needs the Rust toolchain, Python ≥ 3.9 with pip, and maturin; installs the rest
# (numpy, pytest, mcap, matplotlib, and Pinocchio's `pin` with `example-robot-data` for
# the robot-file comparison) into .venv.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
# rapier's single-precision build, tested once (f64 is the default feature).
cargo test -p plume-rapier --features f32
# Python: build the wheel into a local virtual environment, then run the bindings'
# tests and the CLI's trace tests (MCAP read back by PyPI's independent `mcap` reader).
python3 -m venv .venv
VIRTUAL_ENV="$PWD/.venv" maturin develop --release --quiet -E test,plot -m crates/plume-py/Cargo.toml
.venv/bin/python -m pytest -q crates/plume-cli/tests/python crates/plume-py/tests
