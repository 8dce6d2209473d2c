#!/usr/bin/env bash
# Soak of the C ABI (tests/soak/soak_capi.c): N slots natively (default 10^6) with the resident set
# sampled every 10^4 slots, then 2*10^4 slots under valgrind's leak checker (valgrind is ~50x slower).
# Fails on any failed call, non-finite output, RSS growth after warm-up, or a leak valgrind reports.
# Usage: scripts/soak.sh [slots] [valgrind slots]. Docs: docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
SLOTS=${1:-1000000}
VG_SLOTS=${2:-20000}
BUILD_DIR=${ISC3_BUILD_DIR:-build}
JOBS=${ISC3_JOBS:-$(nproc)}
scripts/install-deps.sh --reliability
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=${ISC3_BUILD_TYPE:-Release} >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS" --target soak_capi
mkdir -p "$BUILD_DIR/soak"

echo "soak: $SLOTS slots natively (RSS samples in $BUILD_DIR/soak/rss.txt)"
"$BUILD_DIR/bin/soak_capi" --slots "$SLOTS" >"$BUILD_DIR/soak/rss.txt"
tail -1 "$BUILD_DIR/soak/rss.txt"

echo "soak: $VG_SLOTS slots under valgrind (log in $BUILD_DIR/soak/valgrind.txt)"
# RSS under valgrind is valgrind's own: only the leak check counts there.
valgrind --leak-check=full --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect \
  --error-exitcode=9 --log-file="$BUILD_DIR/soak/valgrind.txt" \
  "$BUILD_DIR/bin/soak_capi" --slots "$VG_SLOTS" --sample 2000 --episode 1000 --recreate 5000 --max-growth-kb 100000000 \
  >"$BUILD_DIR/soak/valgrind_rss.txt"
tail -1 "$BUILD_DIR/soak/valgrind_rss.txt"
grep -E 'definitely lost|indirectly lost|possibly lost|still reachable|ERROR SUMMARY' "$BUILD_DIR/soak/valgrind.txt"
echo "soak: passed"
