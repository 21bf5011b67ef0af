#!/usr/bin/env bash
# All the tests: installs what is missing, builds the workspace (release: the FMUs are release
# binaries and the closed-loop tests are faster), runs the Rust tests, then the fmpy tests (pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export TSFMU_PYTHON="$PWD/.venv/bin/python"
cargo build --release --workspace --all-targets
cargo test --release --workspace
.venv/bin/python -m pytest -q tests
