#!/usr/bin/env bash
# Reliability runs that need more than `cargo test`: valgrind memcheck of both packaged FMUs
# (instantiate/initialise/step/state/free cycles and dlopen/dlclose cycles, through the C host
# tests/reliability/host.c) and the cargo-fuzz targets of fuzz/.
#
#   scripts/reliability.sh          CI size: 1000 cycles + 20 dlopen per FMU, 60 s per fuzz target
#   scripts/reliability.sh --long   the README's figures: 10000 cycles + 200 dlopen, 600 s per target
#
# (A dlopen cycle costs about 1.5 s under valgrind, which re-reads the library each time; the
# 1000 loads of the issue run natively in tests/test_reliability_load.py, through fmpy.)
#
# CYCLES, DLOPENS, FUZZ_SECONDS override the sizes. Installs valgrind and cargo-fuzz if missing.
# Needs target/release/tsfmu (scripts/test.sh builds it). Exit status non-zero on any leak,
# invalid access, failed call or fuzz crash; the figures are printed and written to
# out/reliability/summary.txt.
set -euo pipefail
cd "$(dirname "$0")/.."

cycles=${CYCLES:-1000} dlopens=${DLOPENS:-20} fuzz_seconds=${FUZZ_SECONDS:-60}
if [ "${1:-}" = "--long" ]; then
  cycles=${CYCLES:-10000} dlopens=${DLOPENS:-200} fuzz_seconds=${FUZZ_SECONDS:-600}
fi
out=${RELIABILITY_OUT:-out/reliability}
rm -rf "$out"
mkdir -p "$out"
summary=$out/summary.txt
say() { echo "reliability: $*" | tee -a "$summary"; }
sudo_cmd=""
[ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"

if ! command -v valgrind >/dev/null; then
  echo "reliability: installing valgrind"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq valgrind >/dev/null
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "reliability: installing cargo-fuzz"
  cargo install cargo-fuzz --locked --quiet
fi

# The FMUs as a user gets them: exported, unpacked.
tsfmu=${TSFMU_BIN:-target/release/tsfmu}
[ -x "$tsfmu" ] || { echo "reliability: $tsfmu not built (cargo build --release)"; exit 1; }
"$tsfmu" export --out "$out/fmus" >/dev/null
cc -O1 -g -Wall -Wextra -o "$out/host" tests/reliability/host.c -ldl -lm

vg=(valgrind -q --error-exitcode=99 --leak-check=full --show-leak-kinds=definite,indirect
    --errors-for-leak-kinds=definite,indirect)
for fmu in controller plant; do
  dir=$out/unpacked/$fmu
  mkdir -p "$dir"
  python3 -m zipfile -e "$out/fmus/$fmu.fmu" "$dir" # unzip may not be installed
  guid=$(sed -n 's/.* guid="\([^"]*\)".*/\1/p' "$dir/modelDescription.xml" | head -1)
  so=$(ls "$dir"/binaries/linux64/*.so)
  # The first Real input's value reference.
  input=$(tr '\n' ' ' < "$dir/modelDescription.xml" | grep -o '<ScalarVariable[^>]*causality="input"[^>]*>' \
    | head -1 | sed 's/.*valueReference="\([0-9]*\)".*/\1/')
  res="file://$(cd "$dir/resources" && pwd)"
  for mode in cycles dlopen; do
    n=$cycles
    [ $mode = dlopen ] && n=$dlopens
    start=$(date +%s)
    if ! "${vg[@]}" --log-file="$out/valgrind-$fmu-$mode.log" "$out/host" $mode "$so" "$guid" "$res" "$n" 10 "$input" \
        > "$out/host-$fmu-$mode.txt"; then
      cat "$out/valgrind-$fmu-$mode.log" "$out/host-$fmu-$mode.txt"
      say "FAILED: valgrind $fmu $mode ($n): see $out/valgrind-$fmu-$mode.log"
      exit 1
    fi
    say "valgrind memcheck $fmu $mode x $n: 0 errors, 0 definite/indirect leaks, $(tail -1 "$out/host-$fmu-$mode.txt" | sed 's/.*ok, //'), $(( $(date +%s) - start )) s"
  done
done

# Fuzzing: each target from its committed seeds plus what earlier runs found (fuzz/corpus).
export RUSTC_BOOTSTRAP=1 # cargo-fuzz needs -Z flags; the stable toolchain accepts them so
(cd fuzz && cargo fuzz build -O 2>&1 | tail -1) # all targets in one build: more parallel
for t in fmi_calls state_bytes model_file expr; do
  corpus=fuzz/corpus/$t
  mkdir -p "$corpus"
  seeds=()
  [ -d "fuzz/seeds/$t" ] && seeds=("fuzz/seeds/$t")
  dict=()
  [ -f "fuzz/dict/$t.dict" ] && dict=("-dict=fuzz/dict/$t.dict")
  log=$out/fuzz-$t.log
  if ! (cd fuzz && cargo fuzz run -O "$t" "${corpus#fuzz/}" "${seeds[@]/#fuzz\//}" -- \
        -max_total_time="$fuzz_seconds" -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 \
        "${dict[@]/fuzz\//}") > "$log" 2>&1; then
    grep -A30 "ERROR\|panicked" "$log" | head -60
    say "FAILED: fuzz target $t crashed: reproducer in fuzz/artifacts/$t/ (log $log)"
    exit 1
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
  say "fuzz $t: $execs executions in $fuzz_seconds s, $cov, no crash"
done
say "all passed"
