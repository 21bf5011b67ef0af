#!/usr/bin/env bash
# The main job: installs what is missing, then design -> export both FMUs -> co-simulate -> out/fig1.png.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release -- fig1 "$@"
