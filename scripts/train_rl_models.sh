#!/usr/bin/env bash
# Reproduce the trained policies of assets/models/ (docs/rl.md): the seed-1 run of each scheme of
# scripts/train_rl_seeds.sh (the default configuration, the project's synthetic operator dataset, seed 1),
# then its policies, curve (CSV, and PNG per PSNR band) and model card copied to assets/models/; the card
# gets the curve per PSNR band (`isc3 curve`) and evaluations (`isc3 eval`) on the held-out test split and
# on fast handwriting, a kind of path unlike the training data (scripts/make_results.sh generates it).
# Re-running resumes an interrupted training.
#   SCHEMES="hr-madrl case5" scripts/train_rl_models.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
DATA=${DATA:-out/rl/data}
OUT=${OUT:-out/seeds}
CONFIG=${CONFIG:-out/rl/train.toml}
SCHEMES=${SCHEMES:-hr-madrl case5 case3 case6 case7}
UNSEEN=${UNSEEN:-out/unseen/fast-text/test}
runs=""
for scheme in $SCHEMES; do runs="$runs $scheme:1"; done
RUNS="$runs" OUT="$OUT" DATA="$DATA" CONFIG="$CONFIG" ISC3_BIN="$BIN" scripts/train_rl_seeds.sh
mkdir -p assets/models
for scheme in $SCHEMES; do
  dir="$OUT/$scheme/seed1"
  /usr/bin/python3 scripts/plot_rl.py "$dir/curve.csv" "$dir/curve.png"
  "$BIN" --config "$CONFIG" eval --models "$dir" --schemes "$scheme,case1" --psnr 20,30 --trajectories "$DATA/test" \
    --seeds 3 --out "$dir/eval.csv" > "$dir/eval.txt"
  "$BIN" --config "$CONFIG" eval --models "$dir" --schemes "$scheme,case1" --psnr 20,30 --trajectories "$UNSEEN" \
    --seeds 1 --out "$dir/eval_unseen.csv" > "$dir/eval_unseen.txt"
  for f in "$dir/${scheme}"_update.isc3nn "$dir/${scheme}"_gain.isc3nn; do
    if [ -f "$f" ]; then cp "$f" assets/models/; fi
  done
  cp "$dir/curve.csv" "assets/models/${scheme}.curve.csv"
  cp "$dir/curve.png" "assets/models/${scheme}.curve.png"
  {
    sed '/^Training per PSNR band/,$d' "$dir/${scheme}.md"
    printf '\nTraining per PSNR band (`isc3 curve`: the first and the last 20 %% of the episodes, exploring; docs/rl.md):\n\n'
    "$BIN" curve "$dir/curve.csv"
    printf '\nEvaluation (`isc3 eval --models %s --schemes %s,case1 --psnr 20,30 --trajectories %s --seeds 3`:\n' "$dir" "$scheme" "$DATA/test"
    printf 'deterministic policies, held-out trajectories; DC includes the warm-up):\n\n```\n'
    sed -n '/^scheme /,/^wrote/p' "$dir/eval.txt" | grep -v '^wrote'
    printf '```\n'
    printf '\nOn paths unlike the training data (fast handwriting, docs/experiments/unseen.md; `isc3 eval ... --trajectories %s --seeds 1`):\n\n```\n' "$UNSEEN"
    sed -n '/^scheme /,/^wrote/p' "$dir/eval_unseen.txt" | grep -v '^wrote'
    printf '```\n\nAll training seeds of this scheme: docs/experiments/seeds.md.\n'
  } > "assets/models/${scheme}.md.tmp"
  mv "assets/models/${scheme}.md.tmp" "assets/models/${scheme}.md"
  echo "wrote assets/models/${scheme}.md"
done
