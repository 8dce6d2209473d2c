#!/usr/bin/env bash
# Step 5 of scripts/ship_models.sh: the shipped models evaluated once on test/ and on fast handwriting
# beside the fixed designs (docs/results/shipped/), the model cards, and the short checks that
# tests/eval/test_shipped_models.cpp repeats (assets/models/<name>.check.csv).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
OUT=${OUT:-out/ship}
DATA=${DATA:-out/rl/data}
UNSEEN=${UNSEEN:-out/unseen/fast-text}
NAMES=${NAMES:-"hr-madrl-dc15 hr-madrl-dc50 hr-madrl-dc30 case3"}
PY=/usr/bin/python3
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
for split in test unseen; do
  dir=$DATA/test
  [ "$split" = unseen ] && dir=$UNSEEN/test
  if [ ! -f "$RES/$split.summary.csv" ]; then
    "$BIN" --progress eval --schemes "all,$fixed" $ARGS --trajectories "$dir" --out "$RES/$split.csv" \
      --traces "$OUT/traces_$split" --trace-psnr 20 > "$OUT/$split.txt"
    "$BIN" --progress eval --tune every_s_sfr:sched=1 --param s --values 1,2,3,4,5,6,8,10,14,20 $ARGS --trajectories "$dir" \
      --out "$RES/${split}_tune.csv" > "$OUT/$split.tuning.txt"
  fi
done

# Every training seed of the rate points with the option chosen on val/: the spread over seeds.
for name in $NAMES; do
  base=hr-madrl
  [ "$name" = case3 ] && base=case3
  params=$(sed -n 's/^params = "\(.*\)"$/\1/p' "assets/models/$name.scheme.toml")
  spec=$base${params:+:$params}
  for run in "$OUT"/runs/"$name"/seed*; do
    for split in test unseen; do
      dir=$DATA/test
      [ "$split" = unseen ] && dir=$UNSEEN/test
      [ -f "$run/$split.summary.csv" ] && continue
      "$BIN" --config "$OUT/configs/$name.toml" eval --models "$run" --schemes "$spec" $ARGS --trajectories "$dir" \
        --out "$run/$split.csv" > /dev/null
    done
  done
  for split in test unseen; do
    $PY scripts/ship_select.py seeds --name "$name" --runs "$OUT/runs/$name" --split "$split" --out "$RES/${split}_seeds_$name.csv"
  done
done

# The reports (figures) of both splits.
for split in test unseen; do
  "$BIN" report --results "$RES/$split.csv" --tuning "$RES/${split}_tune.tuning.csv" --traces "$OUT/traces_$split" \
    --out "$RES/report_$split" > /dev/null
done

# The short checks: one generated trajectory, 2 seeds, 20 and 40 dB, every shipped learned scheme.
CHECK_SCHEMES="hr-madrl-dc15 hr-madrl-dc30 hr-madrl-dc50 hr-madrl case3 case5 case6 case7 scpc semccc"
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
  $PY scripts/ship_select.py card --name "$name" --test "$RES/test.csv" --unseen "$RES/unseen.csv" --models assets/models \
    --header "$OUT/cards/$name.head.md" \
    --command "isc3 eval --schemes <the shipped and fixed schemes> $ARGS --trajectories $DATA/test | $UNSEEN/test"
done

# The cards of the models trained here.
for name in $NAMES; do
  base=hr-madrl
  [ "$name" = case3 ] && base=case3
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
  $PY scripts/ship_select.py card --name "$name" --test "$RES/test.csv" --unseen "$RES/unseen.csv" --models assets/models \
    --header "$OUT/cards/$name.head.md" \
    --command "isc3 eval --schemes <the shipped and fixed schemes> $ARGS --trajectories $DATA/test | $UNSEEN/test"
done

# docs/results.md: every scheme's tables from the CSVs above.
$PY scripts/ship_select.py results --test "$RES/test.csv" --unseen "$RES/unseen.csv" \
  --header scripts/ship/results_header.md --footer scripts/ship/results_footer.md --out docs/results.md
