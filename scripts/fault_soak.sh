#!/usr/bin/env bash
# Physics faults at benchmark size: the random-action runs of tests/envs/test_panda_faults.cpp with
# 10^6 slots over the default PSNR range and 10^5 slots at -20 dB (CI runs 10^5 + 10^5). Fails on any
# fault. Usage: scripts/fault_soak.sh [slots] [slots at -20 dB]. Docs: docs/panda.md, "Known gaps".
set -euo pipefail
cd "$(dirname "$0")/.."
SLOTS=${1:-1000000}
LOW_PSNR_SLOTS=${2:-100000}
BUILD_DIR=${ISC3_BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=${ISC3_BUILD_TYPE:-Release} >/dev/null
cmake --build "$BUILD_DIR" -j "${ISC3_JOBS:-$(nproc)}" --target test_envs
ISC3_FAULT_SLOTS=$SLOTS ISC3_FAULT_SLOTS_LOW_PSNR=$LOW_PSNR_SLOTS \
  "$BUILD_DIR/bin/test_envs" --gtest_filter='PandaFaults.*'
