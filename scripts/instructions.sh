#!/usr/bin/env bash
# Instructions (callgrind's Ir: independent of the machine's load) of one Fig. 1 run, by component,
# at two commits side by side (BENCHMARKS.md "Restructuring before and after"). Not part of CI.
#   scripts/instructions.sh BEFORE [AFTER]     AFTER defaults to the working tree
# Each side is built in its own worktree under target/instructions/ (AFTER = the working tree is
# built in place), its FMUs exported, their stripped binaries replaced by the same build with
# symbols (target/release/libtsfmu_*.so, so that functions have names), and profiled twice:
#   whole: `tsfmu simulate` of Fig. 1 (10 s, h = 1 ms), plant RK4 dt = 5e-4 on both sides;
#   step:  bench example prof_fmu (200 replays of Fig. 1 through the controller FMU).
# Needs valgrind; a side from nothing builds in ~15 min on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
OUT=$ROOT/target/instructions
mkdir -p "$OUT"
[ $# -ge 1 ] || { echo "usage: scripts/instructions.sh BEFORE [AFTER]" >&2; exit 2; }

side() { # name rev-or-empty -> prints the source folder
    local name=$1 rev=$2 dir=$ROOT
    if [ -n "$rev" ]; then
        dir=$OUT/src-$name
        [ -d "$dir" ] || git worktree add -f --detach "$dir" "$rev" >/dev/null
        git -C "$dir" checkout -q --detach "$rev"
        [ -e "$dir/.venv" ] || ln -s "$ROOT/.venv" "$dir/.venv"
    fi
    echo "$dir"
}

profile() { # name dir
    local name=$1 dir=$2 fmus=$OUT/fmus-$1
    (cd "$dir" && cargo build --release -q -p tsfmu -p fmu-controller -p fmu-plant \
        && cargo build --release -q -p tsfmu-bench --example prof_fmu)
    rm -rf "$fmus" && mkdir -p "$fmus/binaries/linux64"
    "$dir/target/release/tsfmu" export --out "$fmus" >/dev/null
    for k in controller plant; do
        cp "$dir/target/release/libtsfmu_$k.so" "$fmus/binaries/linux64/tsfmu_$k.so"
        (cd "$fmus" && zip -q "$k.fmu" "binaries/linux64/tsfmu_$k.so")
    done
    (cd "$dir" && valgrind -q --tool=callgrind --callgrind-out-file="$OUT/whole-$name.out" \
        target/release/tsfmu simulate "$fmus/controller.fmu" "$fmus/plant.fmu" \
        --set-plant dt=5e-4 --quiet >/dev/null)
    (cd "$dir" && valgrind -q --tool=callgrind --callgrind-out-file="$OUT/step-$name.out" \
        target/release/examples/prof_fmu "$fmus" >/dev/null)
}

BEFORE_DIR=$(side before "$1")
AFTER_DIR=$(side after "${2:-}")
profile before "$BEFORE_DIR"
profile after "$AFTER_DIR"
PY=python3
[ -x .venv/bin/python ] && PY=.venv/bin/python
for run in whole step; do
    echo "### $run: $1 -> ${2:-working tree}"
    echo
    $PY bench/python/callgrind_groups.py "$OUT/$run-before.out" "$OUT/$run-after.out"
    echo
done | tee "$OUT/RESULTS.md"
