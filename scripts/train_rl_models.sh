#!/usr/bin/env bash
# Reproduce the trained policies of assets/models/ (docs/rl.md): the seed-1 run of each scheme of
# scripts/train_rl_seeds.sh (the default configuration, the project's synthetic operator dataset, seed 1),
# evaluated on the dataset's held-out test split (the model card gets the evaluation), then its
# policies, curve and card copied to assets/models/. Re-running resumes an interrupted training.
#   SCHEMES="hr-madrl case5" scripts/train_rl_models.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
DATA=${DATA:-out/rl/data}
OUT=${OUT:-out/seeds}
CONFIG=${CONFIG:-out/rl/train.toml}
EVAL_EPISODES=${EVAL_EPISODES:-6}
SCHEMES=${SCHEMES:-hr-madrl case5 case3 case6 case7}
runs=""
for scheme in $SCHEMES; do runs="$runs $scheme:1"; done
RUNS="$runs" OUT="$OUT" DATA="$DATA" CONFIG="$CONFIG" ISC3_BIN="$BIN" scripts/train_rl_seeds.sh
mkdir -p assets/models
for scheme in $SCHEMES; do
  dir="$OUT/$scheme/seed1"
  # The run is finished: this only evaluates it and writes the model card with the evaluation.
  "$BIN" --config "$CONFIG" train "$scheme" --seed 1 --trajectories "$DATA/train" --eval-trajectories "$DATA/test" \
    --eval-episodes "$EVAL_EPISODES" --out "$dir"
  /usr/bin/python3 scripts/plot_rl.py "$dir/curve.csv" "$dir/curve.png"
  for f in "$dir/${scheme}"_update.isc3nn "$dir/${scheme}"_gain.isc3nn; do
    if [ -f "$f" ]; then cp "$f" assets/models/; fi
  done
  cp "$dir/curve.csv" "assets/models/${scheme}.curve.csv"
  cp "$dir/curve.png" "assets/models/${scheme}.curve.png"
  cp "$dir/${scheme}.md" "assets/models/${scheme}.md"
  echo "wrote assets/models/${scheme}.md"
done
