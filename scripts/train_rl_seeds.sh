#!/usr/bin/env bash
# Train the learned schemes over several training seeds (docs/experiments/seeds.md):
# each run in OUT/<scheme>/seed<S>/ (checkpoint, curve.csv, policy files, model card), JOBS runs at a
# time. Re-running the same command resumes every unfinished run from its checkpoint and skips the
# finished ones. Evaluate them with scripts/eval_rl_seeds.sh.
#   RUNS="hr-madrl:1 hr-madrl:2" JOBS=2 scripts/train_rl_seeds.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
DATA=${DATA:-out/rl/data}
OUT=${OUT:-out/seeds}
JOBS=${JOBS:-2}
CONFIG=${CONFIG:-out/rl/train.toml}
# Breadth first: every scheme's first seed before any scheme's later ones.
RUNS=${RUNS:-"hr-madrl:1 case5:1 hr-madrl:2 case3:1 hr-madrl:3 case6:1 case7:1 hr-madrl:4 hr-madrl:5
case5:2 case3:2 case6:2 case7:2 case5:3 case3:3 case6:3 case7:3"}
mkdir -p "$OUT"
if [ ! -f "$CONFIG" ]; then
  mkdir -p "$(dirname "$CONFIG")"
  printf '[env]\nsfe_model = "assets/models/sfe_mine.isc3nn"\nsfr_model = "assets/models/sfr_lstm.isc3nn"\n' > "$CONFIG"
fi
[ -f "$DATA/manifest.json" ] || "$BIN" data generate --out "$DATA" --seed 1
# The runs use a copy of the binary, so that rebuilding the project while they train changes nothing.
mkdir -p "$OUT/bin"
[ -x "$OUT/bin/isc3" ] || cp "$BIN" "$OUT/bin/isc3"
run_one() {
  local scheme=${1%%:*} seed=${1##*:}
  local dir="$OUT/$scheme/seed$seed"
  mkdir -p "$dir"
  if [ -f "$dir/$scheme.md" ]; then echo "$dir: finished"; return 0; fi
  "$OUT/bin/isc3" --config "$CONFIG" train "$scheme" --seed "$seed" --trajectories "$DATA/train" \
    --eval-episodes 0 --out "$dir" > "$dir/train.log" 2>&1
  /usr/bin/python3 scripts/plot_rl.py "$dir/curve.csv" "$dir/curve.png" > /dev/null 2>&1 || true
  echo "$dir: $(tail -n 2 "$dir/train.log" | head -n 1)"
}
export -f run_one
export OUT CONFIG DATA
printf '%s\n' $RUNS | xargs -P "$JOBS" -I{} bash -c 'run_one {}'
