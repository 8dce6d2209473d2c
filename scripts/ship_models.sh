#!/usr/bin/env bash
# Reproduces every shipped learned model of assets/models/ that docs/shipped.md describes, from a fresh
# clone (after scripts/build.sh), resumable: re-running the same command skips finished steps and
# resumes unfinished trainings from their checkpoints.
#   1. data: the project's operator dataset (train/, val/, test/; seed 1) and two kinds of path that
#      nothing is trained on (test/ only): fast handwriting, and gestures with a strong slow tremor, on
#      which no choice is made at all;
#   2. the gain schedule: Case 1's best gain per PSNR on val/, never above the paper's K = 15 1/s ->
#      assets/models/gain_schedule.toml;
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
GESTURES=${GESTURES:-out/unseen/gestures-tremor}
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
  grep -q '"val"' "$GESTURES/manifest.json" 2>/dev/null ||
    "$BIN" --config scripts/ship/gestures_tremor.toml data generate --out "$GESTURES" --seed 78 \
      --samples 80000 --test-fraction 0.9 --val-fraction 0
  stamp "data in $DATA, $UNSEEN and $GESTURES"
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
  $PY scripts/ship_select.py schedule --results "$OUT/schedule/val.csv" --max-gain 15 \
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
    base=$(base_of "$name")
    mkdir -p "$dir"
    if [ -f "$dir/$base.md" ]; then echo "ship: $dir finished"; return 0; fi
    "$OUT/bin/isc3" --config "$OUT/configs/$name.toml" train "$base" --seed "$seed" --trajectories "$DATA/train" \
      --eval-episodes 0 --out "$dir" > "$dir/train.log" 2>&1
    echo "ship: $dir: $(grep -m1 ' episodes, ' "$dir/train.log" || tail -n 1 "$dir/train.log")"
  }
  export -f train_one base_of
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

# 5. Report once: the shipped models on test/ and on fast handwriting beside the fixed designs
#    (docs/results/shipped/), every training seed, the reports, the short checks that
#    tests/eval/test_shipped_models.cpp repeats (assets/models/<name>.check.csv), the model cards and
#    docs/results.md.
if has_step 5; then
  RES=docs/results/shipped
  mkdir -p "$RES" "$OUT/cards"

  # Every scheme of the catalogue ("all": the shipped, the paper's and the reference schemes) and the
  # fixed designs beside them: Case 1 and the Kalman receiver with the shipped schedule, and every s-th
  # sample with the SFR, or with the Kalman receiver, with the paper's gain and with the schedule.
  PAPER_NAMES=${PAPER_NAMES:-"hr-madrl case5 case6 case7 scpc semccc"}
  fixed="case1:sched=1,kalman:sched=1"
  for s in 2 3 6 10 14; do fixed="$fixed,every_s_sfr:s=$s"; done
  for s in 2 3 4 5 6 7 8 10 12 14; do fixed="$fixed,every_s_sfr:s=$s,sched=1,kalman:s=$s,sched=1"; done
  ARGS="--psnr 10,20,30,40,50 --seeds 2 --slots 1200 --threads 2 --strict"
  split_dir() { case "$1" in test) echo "$DATA/test" ;; unseen) echo "$UNSEEN/test" ;; gestures) echo "$GESTURES/test" ;; esac; }
  SPLITS="test unseen gestures"
  for split in $SPLITS; do
    dir=$(split_dir "$split")
    if [ ! -f "$RES/$split.summary.csv" ]; then
      "$BIN" --progress eval --schemes "all,$fixed" $ARGS --trajectories "$dir" --out "$RES/$split.csv" \
        --traces "$OUT/traces_$split" --trace-psnr 20 > "$OUT/$split.txt"
      "$BIN" --progress eval --tune every_s_sfr:sched=1 --param s --values 1,2,3,4,5,6,8,10,14,20 $ARGS --trajectories "$dir" \
        --out "$RES/${split}_tune.csv" > "$OUT/$split.tuning.txt"
    fi
  done

  # Every training seed of the rate points with the option chosen on val/: the spread over seeds.
  for name in $NAMES; do
    base=$(base_of "$name")
    params=$(sed -n 's/^params = "\(.*\)"$/\1/p' "assets/models/$name.scheme.toml")
    spec=$base${params:+:$params}
    for run in "$OUT"/runs/"$name"/seed*; do
      for split in $SPLITS; do
        dir=$(split_dir "$split")
        [ -f "$run/$split.summary.csv" ] && continue
        "$BIN" --config "$OUT/configs/$name.toml" eval --models "$run" --schemes "$spec" $ARGS --trajectories "$dir" \
          --out "$run/$split.csv" > /dev/null
      done
    done
    for split in $SPLITS; do
      $PY scripts/ship_select.py seeds --name "$name" --runs "$OUT/runs/$name" --split "$split" --out "$RES/${split}_seeds_$name.csv"
    done
  done

  # The reports (figures) of both splits.
  for split in $SPLITS; do
    "$BIN" report --results "$RES/$split.csv" --tuning "$RES/${split}_tune.tuning.csv" --traces "$OUT/traces_$split" \
      --out "$RES/report_$split" > /dev/null
  done

  # The short checks: one generated trajectory, 2 seeds, 20 and 40 dB, every shipped learned scheme.
  CHECK_SCHEMES="hr-madrl-dc15 hr-madrl-dc30 hr-madrl-dc50 hr-madrl case3 case5 case6 case7 scpc semccc
    classic-dc15 classic-dc30 classic-dc50 classic-dc100 classic-fb-dc15 classic-fb-dc30 classic-fb-dc50"
  [ -f "$OUT/check-data/manifest.json" ] ||
    "$BIN" data generate --out "$OUT/check-data" --seed 5 --samples 14400 --test-fraction 0.5 --val-fraction 0 > /dev/null
  "$BIN" eval --schemes "$(echo $CHECK_SCHEMES | tr ' ' ',')" --psnr 20,40 --trajectories "$OUT/check-data/test" --seeds 2 \
    --slots 1200 --threads 2 --strict --out "$OUT/check.csv" > /dev/null
  for name in $CHECK_SCHEMES; do
    { echo "scheme,psnr_db,dc,se_mm"
      awk -F, -v n="$name" 'NR > 1 && $1 == n { printf "%s,%s,%s,%s\n", $1, $2, $4, $8 }' "$OUT/check.summary.csv"
    } > "assets/models/$name.check.csv.tmp"
    mv "assets/models/$name.check.csv.tmp" "assets/models/$name.check.csv"
  done

  # The cards of the paper's models: their training part as it is, the evaluations new.
  for name in $PAPER_NAMES; do
    awk '/^Evaluation \(|^## The choice|^## On test|^The paper.s configuration, shipped|^Shipped as trained above/ { exit } { print }' \
      "assets/models/$name.md" > "$OUT/cards/$name.head.md"
    $PY scripts/ship_select.py card --name "$name" --test "$RES/test.csv" --unseen "$RES/unseen.csv" --gestures "$RES/gestures.csv" --models assets/models \
      --header "$OUT/cards/$name.head.md" \
      --command "isc3 eval --schemes <the shipped and fixed schemes> $ARGS --trajectories $DATA/test | $UNSEEN/test | $GESTURES/test"
  done

  # The cards of the models trained here.
  for name in $NAMES; do
    base=$(base_of "$name")
    seed=$(grep -o 'seed [0-9]*: .*<- shipped' "assets/models/$name.scheme.toml" | grep -o '^seed [0-9]*' | cut -d' ' -f2)
    run="$OUT/runs/$name/seed$seed"
    /usr/bin/python3 scripts/plot_rl.py "$run/curve.csv" "assets/models/$name.curve.png" > /dev/null
    {
      echo "# $name"
      echo
      sed -n '/^#/p' "scripts/ship/$name.toml" | sed 's/^# \{0,1\}//'
      echo
      echo "- Data: the project's operator dataset (\`isc3 data generate --out $DATA --seed 1\`): trained on train/,"
      echo "  chosen on val/, reported on test/; SFE and SFR: assets/models/sfe_mine.isc3nn, sfr_lstm.isc3nn."
      echo "- Seed: $seed, the median of seeds 1-5 on val/ (below); not the best."
      echo "- Command: \`scripts/ship_models.sh\` (the run: \`isc3 --config $OUT/configs/$name.toml train $base --seed $seed"
      echo "  --trajectories $DATA/train --eval-episodes 0 --out $run\`; the config is scripts/ship/$name.toml with"
      echo "  assets/models/gain_schedule.toml appended)."
      echo "- Training: $(grep -m1 -o '[0-9]* episodes.*' "$run/train.log" | head -c 300 || true)"
      echo
      echo "Training per PSNR band (\`isc3 curve\`: the first and the last 20 % of the episodes, exploring):"
      echo
      echo '```'
      "$BIN" curve "$run/curve.csv"
      echo '```'
    } > "$OUT/cards/$name.head.md"
    $PY scripts/ship_select.py card --name "$name" --test "$RES/test.csv" --unseen "$RES/unseen.csv" --gestures "$RES/gestures.csv" --models assets/models \
      --header "$OUT/cards/$name.head.md" \
      --command "isc3 eval --schemes <the shipped and fixed schemes> $ARGS --trajectories $DATA/test | $UNSEEN/test | $GESTURES/test"
  done

  # The cards of the classical designs (scripts/classic_frontier.sh chose their recipes on val/).
  for name in classic-dc15 classic-dc30 classic-dc50 classic-dc100 classic-fb-dc15 classic-fb-dc30 classic-fb-dc50; do
    {
      echo "# $name"
      echo
      echo "The best fixed design at its duty cycle (docs/classic.md): per PSNR a periodic sender or, with the"
      echo "feedback link, an event trigger; the SFR or a Kalman filter; the gain schedule. Nothing is trained."
      echo
      echo "- Data: chosen on val/ of the project's operator dataset (\`isc3 data generate --out $DATA --seed 1\`),"
      echo "  reported on test/ and on the two kinds of path below; the SFR: assets/models/sfr_lstm.isc3nn."
      echo "- Seeds: the evaluation's, 2 per trajectory (val/: 5 trajectories, test/: 10); no training seed."
      echo "- Command: \`scripts/classic_frontier.sh\` (steps 1-3) chose the recipe; \`STEPS=5 scripts/ship_models.sh\`"
      echo "  wrote this card."
      echo "- Curves per PSNR band: none (no training)."
    } > "$OUT/cards/$name.head.md"
    $PY scripts/ship_select.py card --name "$name" --test "$RES/test.csv" --unseen "$RES/unseen.csv" --gestures "$RES/gestures.csv" --models assets/models \
      --header "$OUT/cards/$name.head.md" \
      --command "isc3 eval --schemes <the shipped and fixed schemes> $ARGS --trajectories $DATA/test | $UNSEEN/test | $GESTURES/test"
  done

  # docs/results.md: every scheme's tables from the CSVs above.
  $PY scripts/ship_select.py results --test "$RES/test.csv" --unseen "$RES/unseen.csv" --gestures "$RES/gestures.csv" \
    --header scripts/ship/results_header.md --footer scripts/ship/results_footer.md --out docs/results.md
  stamp "wrote the model cards"
fi
echo "ship: done in $(( $(date +%s) - start )) s"
