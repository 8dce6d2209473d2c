#!/usr/bin/env bash
# Reproduce the trained policies of assets/models/ (docs/rl.md): the default configuration, the
# project's synthetic operator dataset (seed 1), seed 1 for training. Each scheme writes out/rl/<scheme>/
# (checkpoint, curve.csv, curve.png, eval.csv, policy files); the policies and a model card are copied
# to assets/models/. Re-running resumes any interrupted training from its checkpoint.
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
  printf '[env]\nsfe_model = "%s"\nsfr_model = "%s"\n' "$PWD/assets/models/sfe_mine.isc3nn" "$PWD/assets/models/sfr_lstm.isc3nn" > "$CONFIG"
fi
[ -f "$DATA/manifest.json" ] || "$BIN" data generate --out "$DATA" --seed 1
for scheme in ${SCHEMES:-hr-madrl case5 case3 case6 case7}; do
  start=$(date +%s)
  cmd=("$BIN" --config "$CONFIG" train "$scheme" --seed "$SEED" --trajectories "$DATA/train" --eval-trajectories "$DATA/test"
       --eval-episodes "$EVAL_EPISODES" --out "$OUT/$scheme" ${EXTRA_ARGS:-})
  mkdir -p "$OUT/$scheme"
  "${cmd[@]}" | tee "$OUT/$scheme/train.log"
  secs=$(( $(date +%s) - start ))
  /usr/bin/python3 scripts/plot_rl.py "$OUT/$scheme/curve.csv" "$OUT/$scheme/curve.png" || true
  for f in "$OUT/$scheme/${scheme}"_update.isc3nn "$OUT/$scheme/${scheme}"_gain.isc3nn; do
    if [ -f "$f" ]; then cp "$f" assets/models/; fi
  done
  cp "$OUT/$scheme/curve.csv" "assets/models/${scheme}.curve.csv"
  if [ -f "$OUT/$scheme/curve.png" ]; then cp "$OUT/$scheme/curve.png" "assets/models/${scheme}.curve.png"; fi
  card="assets/models/${scheme}.md"
  {
    echo "# Model card: ${scheme}"
    echo
    echo "- Trained by: \`${cmd[*]}\` (scripts/train_rl_models.sh)"
    echo "- Data: synthetic operator dataset \`isc3 data generate --out $DATA --seed 1\` (default [data] sizes), train/ split; evaluation on test/"
    echo "- Configuration: defaults (\`isc3 config --defaults\`) plus \`$CONFIG\`: $(tr '\n' ' ' < "$CONFIG"); training PSNR uniform in [channel] train range, seed $SEED"
    echo "- Wall time: ${secs} s on $(nproc) cores (shared machine), $(date -u +%Y-%m-%dT%H:%MZ)"
    echo "- Files: $(cd assets/models && ls ${scheme}_*.isc3nn 2>/dev/null | tr '\n' ' ')"
    echo
    echo "Evaluation (deterministic policies, held-out trajectories; DC includes the warm-up):"
    echo
    echo '```'
    cat "$OUT/$scheme/eval.csv"
    echo '```'
    echo
    echo "Last line of training:"
    echo
    echo '```'
    grep '^train ' "$OUT/$scheme/train.log" | tail -1 || true
    echo '```'
  } > "$card"
  echo "wrote $card"
done
