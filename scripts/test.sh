#!/usr/bin/env bash
# The test command: installs the Debian packages, builds everything and runs every test with ctest.
# Usage: scripts/test.sh [ctest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
cd "${ISC3_BUILD_DIR:-build}"
ctest --output-on-failure -j "${ISC3_JOBS:-$(nproc)}" "$@"
