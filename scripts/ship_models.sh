#!/usr/bin/env bash
# Reproduces every shipped learned model of assets/models/ that docs/shipped.md describes, from a fresh
# clone (after scripts/build.sh), resumable: re-running the same command skips finished steps and
# resumes unfinished trainings from their checkpoints.
#   1. data: the project's operator dataset (train/, val/, test/; seed 1) and fast handwriting, a kind
#      of path no choice is made on (test/ only);
#   2. the gain schedule: Case 1's best gain per PSNR on val/ -> assets/models/gain_schedule.toml;
#   3. training: the rate points hr-madrl-dc15, -dc30, -dc50 and case3 (scripts/ship/*.toml with the
#      schedule), 5 seeds each, JOBS at a time;
#   4. choice on val/: each run with its learned gain free, never above the schedule (trust_above=0)
#      and held to it (trust=0); the option with the lowest error, then the median seed of the five ->
#      assets/models/<name>_*.isc3nn and <name>.scheme.toml;
#   5. report, once: the shipped models on test/ and on fast handwriting beside the fixed designs ->
#      docs/results/shipped/*.csv and the model cards assets/models/<name>.md; the short check that
#      tests/eval/test_shipped_models.cpp repeats -> assets/models/<name>.check.csv.
#   scripts/ship_models.sh            (STEPS="1 2 3" to run some steps; JOBS=2)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
OUT=${OUT:-out/ship}
DATA=${DATA:-out/rl/data}
UNSEEN=${UNSEEN:-out/unseen/fast-text}
JOBS=${JOBS:-2}
STEPS=${STEPS:-"1 2 3 4 5"}
SEEDS=${SEEDS:-"1 2 3 4 5"}
NAMES=${NAMES:-"hr-madrl-dc15 hr-madrl-dc50 hr-madrl-dc30 case3"}
PY=/usr/bin/python3
start=$(date +%s)
mkdir -p "$OUT"
has_step() { [[ " $STEPS " == *" $1 "* ]]; }
base_of() { case "$1" in case3) echo case3 ;; *) echo hr-madrl ;; esac; }
stamp() { echo "ship: $1 ($(( $(date +%s) - start )) s so far)"; }

# 1. Data. A dataset of an earlier layout (no val/) is made again.
if has_step 1; then
  grep -q '"val"' "$DATA/manifest.json" 2>/dev/null || "$BIN" data generate --out "$DATA" --seed 1
  grep -q '"val"' "$UNSEEN/manifest.json" 2>/dev/null ||
    "$BIN" --config scripts/sweeps/fast_text.toml data generate --kind text --out "$UNSEEN" --seed 77 \
      --samples 80000 --test-fraction 0.9 --val-fraction 0
  stamp "data in $DATA and $UNSEEN"
fi

# 2. The gain schedule, chosen on val/.
GAINS="1 1.5 2 3 3.75 5 7.5 10 12.5 15 17.5 20 25"
SCHED_PSNR="10,15,20,30,40,50"
if has_step 2; then
  if [ ! -f "$OUT/schedule/val.csv" ]; then
    mkdir -p "$OUT/schedule"
    schemes=$(for g in $GAINS; do printf 'case1:gain=%s,' "$g"; done)
    "$BIN" eval --schemes "${schemes%,}" --psnr "$SCHED_PSNR" --trajectories "$DATA/val" --seeds 4 --slots 1200 \
      --threads "$JOBS" --out "$OUT/schedule/val.csv" > "$OUT/schedule/eval.txt"
  fi
  $PY scripts/ship_select.py schedule --results "$OUT/schedule/val.csv" \
    --command "scripts/ship_models.sh (step 2): isc3 eval --schemes case1:gain=K --psnr $SCHED_PSNR --trajectories $DATA/val --seeds 4" \
    --out assets/models/gain_schedule.toml
  stamp "wrote assets/models/gain_schedule.toml"
fi

# 3. Training: every (name, seed), breadth first, JOBS at a time, from a copy of the binary.
if has_step 3; then
  mkdir -p "$OUT/configs" "$OUT/bin"
  for name in $NAMES; do
    cat "scripts/ship/$name.toml" assets/models/gain_schedule.toml > "$OUT/configs/$name.toml.tmp"
    mv "$OUT/configs/$name.toml.tmp" "$OUT/configs/$name.toml"
  done
  [ -x "$OUT/bin/isc3" ] && cmp -s "$BIN" "$OUT/bin/isc3" || cp "$BIN" "$OUT/bin/isc3"
  runs=""
  for seed in $SEEDS; do for name in $NAMES; do runs="$runs $name:$seed"; done; done
  train_one() {
    local name=${1%%:*} seed=${1##*:}
    local dir="$OUT/runs/$name/seed$seed"
    local base
    case "$name" in case3) base=case3 ;; *) base=hr-madrl ;; esac
    mkdir -p "$dir"
    if [ -f "$dir/$base.md" ]; then echo "ship: $dir finished"; return 0; fi
    "$OUT/bin/isc3" --config "$OUT/configs/$name.toml" train "$base" --seed "$seed" --trajectories "$DATA/train" \
      --eval-episodes 0 --out "$dir" > "$dir/train.log" 2>&1
    echo "ship: $dir: $(grep -m1 'episodes in' "$dir/train.log" || tail -n 1 "$dir/train.log")"
  }
  export -f train_one
  export OUT DATA
  printf '%s\n' $runs | xargs -P "$JOBS" -I{} bash -c 'train_one {}'
  stamp "trained $(echo $runs | wc -w) runs"
fi

# 4. The choice on val/: the gain bound and the shipped seed.
if has_step 4; then
  for name in $NAMES; do
    base=$(base_of "$name")
    for seed in $SEEDS; do
      dir="$OUT/runs/$name/seed$seed"
      [ -f "$dir/val.summary.csv" ] && continue
      "$BIN" --config "$OUT/configs/$name.toml" eval --models "$dir" --schemes "$base,$base:trust_above=0,$base:trust=0" \
        --psnr 10,20,30,40,50 --trajectories "$DATA/val" --seeds 2 --slots 1200 --threads "$JOBS" \
        --strict --out "$dir/val.csv" > /dev/null
    done
  done
  [ -f "$OUT/val_reference.csv" ] ||
    "$BIN" eval --schemes case1:sched=1 --psnr 10,20,30,40,50 --trajectories "$DATA/val" --seeds 2 --slots 1200 \
      --threads "$JOBS" --out "$OUT/val_reference.csv" > /dev/null
  for name in $NAMES; do
    $PY scripts/ship_select.py choose --name "$name" --base "$(base_of "$name")" --runs "$OUT/runs/$name" \
      --seeds $SEEDS --reference "$OUT/val_reference.csv" --models assets/models
  done
  stamp "chose the shipped seeds on val/"
fi

# 5. Report once: test/ and fast handwriting; the cards and the stored checks.
if has_step 5; then
  ISC3_BIN="$BIN" OUT="$OUT" DATA="$DATA" UNSEEN="$UNSEEN" NAMES="$NAMES" scripts/ship_report.sh
  stamp "wrote the model cards"
fi
echo "ship: done in $(( $(date +%s) - start )) s"
