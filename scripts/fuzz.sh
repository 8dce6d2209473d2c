#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, build-fuzz, -DISC3_FUZZ=ON) and runs each for N seconds
# (default 60), one after the other, at low priority. A crash, sanitizer report, leak, timeout or
# out-of-memory fails the run; the input is kept in build-fuzz/artifacts/<target>/.
# Usage: scripts/fuzz.sh [seconds] [target...]   targets: trajectory_csv config_toml model_file urdf capi
# New coverage goes to build-fuzz/corpus/<target>/; the committed seeds (tests/fuzz/corpus/) are only
# read. Docs: docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-60}
shift || true
TARGETS=("$@")
[[ ${#TARGETS[@]} -eq 0 ]] && TARGETS=(trajectory_csv config_toml model_file urdf capi)
BUILD_DIR=${ISC3_FUZZ_BUILD_DIR:-build-fuzz}
JOBS=${ISC3_JOBS:-$(nproc)}

scripts/install-deps.sh --reliability
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_CXX_FLAGS=-g1 -DISC3_FUZZ=ON -DISC3_BUILD_TESTS=OFF -DISC3_BUILD_BENCHMARKS=OFF -DISC3_WITH_MPI=OFF \
  -DISC3_WITH_TORCH=OFF -DISC3_WITH_MUJOCO=OFF >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS" --target "${TARGETS[@]/#/fuzz_}"

declare -A dict=([config_toml]=tests/fuzz/config.dict [capi]=tests/fuzz/config.dict [urdf]=tests/fuzz/urdf.dict)
summary=()
status=0
for t in "${TARGETS[@]}"; do
  mkdir -p "$BUILD_DIR/corpus/$t" "$BUILD_DIR/artifacts/$t" "$BUILD_DIR/logs"
  log="$BUILD_DIR/logs/$t.log"
  args=("$BUILD_DIR/corpus/$t" "tests/fuzz/corpus/$t" -max_total_time="$SECS" -timeout=30 -rss_limit_mb=2048
        -artifact_prefix="$BUILD_DIR/artifacts/$t/" -print_final_stats=1)
  [[ -n "${dict[$t]:-}" ]] && args+=(-dict="${dict[$t]}")
  echo "fuzz: $t for $SECS s ($log)"
  rc=0
  LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/lsan.supp} ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} nice -n 10 "$BUILD_DIR/bin/fuzz_$t" "${args[@]}" >"$log" 2>&1 || rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || echo "?")
  corpus=$(ls "$BUILD_DIR/corpus/$t" | wc -l)
  if [[ $rc -ne 0 ]]; then
    status=1
    echo "fuzz: $t FOUND A PROBLEM (exit $rc):"
    grep -E 'ERROR|SUMMARY|fuzz_[a-z_]+:|Test unit written' "$log" | head -20
  fi
  summary+=("$(printf '%-16s %6s s %12s execs %8s exec/s  cov %6s  corpus %5s  %s' "$t" "$SECS" "$execs" \
    "$(( ${execs//\?/0} / (SECS > 0 ? SECS : 1) ))" "$cov" "$corpus" "$([[ $rc -eq 0 ]] && echo ok || echo FINDING)")")
done
printf '%s\n' "${summary[@]}"
exit $status
