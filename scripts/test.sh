#!/usr/bin/env bash
# Every test of the project, Rust and Python: the README's test command.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
# rapier's single-precision build, tested once (f64 is the default feature).
cargo test -p plume-rapier --features f32
# The CLI's MCAP traces, read by an independent reader: the `mcap` package from PyPI.
python3 -c "import mcap" 2>/dev/null ||
    python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore mcap
python3 -m pytest -q crates/plume-cli/tests/python
