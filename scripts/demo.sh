#!/usr/bin/env bash
# The main job on built-in defaults: installs packages, builds, then runs `isc3 demo`
# (generate data, train or load models, evaluate, render). Output in out/demo/.
# Usage: scripts/demo.sh [isc3 demo args...]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
exec build/bin/isc3 --progress demo --out out/demo "$@"
