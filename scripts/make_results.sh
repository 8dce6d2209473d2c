#!/usr/bin/env bash
# docs/results.md's tables and figures: every scheme (the learned ones with the committed models in
# assets/models), PSNR 10-50 dB, on the test split of out/evaldata; the effect-of-T/delta_l rows of
# scripts/effect_T_delta.sh when they exist; then `isc3 report`.
#   scripts/make_results.sh [OUT_DIR]     (default out/results)
# Environment: ISC3_BIN (build/bin/isc3), SEEDS (2), SLOTS (1200), EFFECT (out/effect/effect.csv).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
OUT=${1:-out/results}
SEEDS=${SEEDS:-2}
SLOTS=${SLOTS:-1200}
EFFECT=${EFFECT:-out/effect/effect.csv}
mkdir -p "$OUT"
# seed 1: 5 train and 2 test files of 50 s at 120 Hz (the SCPC and SemCCC models were fitted on train/)
[ -f out/evaldata/manifest.json ] || "$BIN" data generate --out out/evaldata --samples 48000 --test-fraction 0.25
"$BIN" --progress eval --schemes all --psnr 10,20,30,40,50 --trajectories out/evaldata/test --seeds "$SEEDS" \
  --slots "$SLOTS" --threads 2 --traces "$OUT/traces" --out "$OUT/results.csv"
if [ -f "$EFFECT" ]; then
  { cat "$OUT/results.csv"; tail -n +2 "$EFFECT"; } > "$OUT/results_with_effect.csv.tmp"
  mv "$OUT/results_with_effect.csv.tmp" "$OUT/results_with_effect.csv"
  "$BIN" report --results "$OUT/results_with_effect.csv" --traces "$OUT/traces" --out "$OUT/report"
else
  "$BIN" report --results "$OUT/results.csv" --traces "$OUT/traces" --out "$OUT/report"
fi
echo "wrote $OUT/results.csv and $OUT/report/"
