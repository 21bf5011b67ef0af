#!/usr/bin/env bash
# All the tests: installs what is missing, checks formatting and lints (rustfmt, clippy with
# warnings as errors), then runs the Rust tests (release: the FMUs are release
# binaries and the closed-loop tests are faster), the reliability runs (valgrind memcheck of both
# packaged FMUs, a short run of every fuzz target) and the fmpy tests (pytest) against the built CLI.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export TSFMU_PYTHON="$PWD/.venv/bin/python"
cargo fmt --all --check
cargo clippy --release --workspace --all-targets -- -D warnings
cargo build --release -p tsfmu
cargo test --release --workspace
scripts/reliability.sh
.venv/bin/python -m pytest -q tests
