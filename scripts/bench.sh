#!/usr/bin/env bash
# The benchmarks of BENCHMARKS.md: every peer measured in the same run, repeated in rounds,
# reported as ratios (not part of CI). Writes target/bench/RESULTS.md (and one JSON per section);
# BENCHMARKS.md quotes a run of it. About 4 minutes on 2 cores.
#   scripts/bench.sh                 all sections
#   scripts/bench.sh step design     only these (step whole design scaling accuracy scale)
#   scripts/bench.sh scale           design at scale, side by side with Python (section 4b;
#                                    BENCH_SCALE_NX, BENCH_SCALE_S: the grids, default 2,4,8,12 and 2,4,8,16)
#   BENCH_ROUNDS=3 scripts/bench.sh  fewer rounds for the step section (default 5)
#   BENCH_MAX_NX=20 scripts/bench.sh scaling up to n_x = 20 (the n_x = 20 design alone takes minutes)
#   BENCH_CRITERION=1 scripts/bench.sh   also the criterion benches (bench/benches, design/benches)
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/python ] || scripts/setup.sh
PY=.venv/bin/python
OUT=target/bench
mkdir -p "$OUT"
SECTIONS=("$@")
[ ${#SECTIONS[@]} -gt 0 ] || SECTIONS=(step whole design scaling accuracy)

cargo build --release -p tsfmu -p tsfmu-bench
cargo build --release -p tsfmu-bench --example design_point
target/release/tsfmu export --out "$OUT/fmus" >/dev/null
.venv/bin/pythonfmu build -f bench/python/tsfmu_py_controller.py --dest "$OUT" >/dev/null
B=target/release/tsfmu-bench

RESULTS="$OUT/RESULTS.md"
{
    echo "## Results of scripts/bench.sh"
    echo
    echo "- commit $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- . 2>/dev/null || echo ' (with local changes)'), $(date -u +%Y-%m-%dT%H:%MZ)"
    echo "- $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); load average at start $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "- $(rustc --version); $(cc --version | head -1); $($PY --version); fmpy $($PY -c 'import fmpy; print(fmpy.__version__)'), pythonfmu $($PY -c 'import pythonfmu; print(pythonfmu.__version__)'), cvxpy $($PY -c 'import cvxpy; print(cvxpy.__version__)')"
    echo
} > "$RESULTS"

for s in "${SECTIONS[@]}"; do
    echo "== $s" >&2
    case "$s" in
        step) $B step --rounds "${BENCH_ROUNDS:-5}" --fmus "$OUT/fmus" --py-fmu "$OUT/TsfmuPyController.fmu" ;;
        whole) $B whole --rounds 3 --fmus "$OUT/fmus" ;;
        design) $B design --rounds 3 ;;
        scaling) $B scaling --max-nx "${BENCH_MAX_NX:-12}" ;;
        accuracy) $B accuracy ;;
        scale) $PY bench/python/scale_bench.py --nx "${BENCH_SCALE_NX:-2,4,8,12}" --s "${BENCH_SCALE_S:-2,4,8,16}" ;;
        *) echo "unknown section $s (step whole design scaling accuracy scale)" >&2; exit 2 ;;
    esac >> "$RESULTS"
    echo >> "$RESULTS"
done
echo "- load average at the end $(cut -d' ' -f1-3 /proc/loadavg)" >> "$RESULTS"

if [ "${BENCH_CRITERION:-0}" = 1 ]; then
    TSFMU_BENCH_FMUS="$OUT/fmus" cargo bench -p tsfmu-bench --bench step
    cargo bench -p ts-design --bench design
    OPENBLAS_NUM_THREADS=1 $PY scripts/cvxpy_design.py 20
fi
echo "wrote $RESULTS" >&2
