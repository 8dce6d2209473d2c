#!/usr/bin/env bash
# Reproduce the trained policies of assets/models/ (docs/rl.md): the default configuration, the
# project's synthetic operator dataset (seed 1), seed 1 for training. Each scheme writes out/rl/<scheme>/
# (checkpoint, curve.csv, curve.png, eval.csv, policy files, the model card <scheme>.md); the policies
# and the card are copied to assets/models/. Re-running resumes any interrupted training from its checkpoint.
#   SCHEMES="hr-madrl case5" scripts/train_rl_models.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
DATA=${DATA:-out/rl/data}
OUT=${OUT:-out/rl}
SEED=${SEED:-1}
EVAL_EPISODES=${EVAL_EPISODES:-6}
mkdir -p "$OUT" assets/models
# The env hosts the learned SFE and SFR while the agents train (the evaluation loads the same files).
CONFIG=${CONFIG:-$OUT/train.toml}
if [ ! -f "$CONFIG" ]; then
  printf '[env]\nsfe_model = "assets/models/sfe_mine.isc3nn"\nsfr_model = "assets/models/sfr_lstm.isc3nn"\n' > "$CONFIG"
fi
[ -f "$DATA/manifest.json" ] || "$BIN" data generate --out "$DATA" --seed 1
for scheme in ${SCHEMES:-hr-madrl case5 case3 case6 case7}; do
  cmd=("$BIN" --config "$CONFIG" train "$scheme" --seed "$SEED" --trajectories "$DATA/train" --eval-trajectories "$DATA/test"
       --eval-episodes "$EVAL_EPISODES" --out "$OUT/$scheme" ${EXTRA_ARGS:-})
  mkdir -p "$OUT/$scheme"
  "${cmd[@]}" | tee "$OUT/$scheme/train.log"
  /usr/bin/python3 scripts/plot_rl.py "$OUT/$scheme/curve.csv" "$OUT/$scheme/curve.png" || true
  for f in "$OUT/$scheme/${scheme}"_update.isc3nn "$OUT/$scheme/${scheme}"_gain.isc3nn; do
    if [ -f "$f" ]; then cp "$f" assets/models/; fi
  done
  cp "$OUT/$scheme/curve.csv" "assets/models/${scheme}.curve.csv"
  if [ -f "$OUT/$scheme/curve.png" ]; then cp "$OUT/$scheme/curve.png" "assets/models/${scheme}.curve.png"; fi
  # The trainer writes the model card (with the evaluation) into the run's directory.
  card="assets/models/${scheme}.md"
  cp "$OUT/$scheme/${scheme}.md" "$card"
  echo "wrote $card"
done
