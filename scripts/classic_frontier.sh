#!/usr/bin/env bash
# The classical frontier (docs/classic.md), chosen on val/, resumable (finished evaluations are kept):
#   1. one-way link: per target DC in {0.15, 0.3, 0.5, 1} and PSNR, the periodic sender at that DC with
#      the SFR or a Kalman filter (process noise ACCELS) at the Rx, all on the shipped gain schedule;
#   2. with the feedback link (delay FB_DELAY slots, loss FB_LOSS): the event trigger on the Tx's copy
#      of the Rx over thresholds THRS, with the SFR or a Kalman filter, beside the periodic senders;
#   3. the choice: per PSNR the candidate with the lowest S_e at a DC at or below the target ->
#      assets/models/classic-dc{15,30,50,100}.scheme.toml and classic-fb-dc{15,30,50}.scheme.toml;
#   4. the feedback-delay study on val/: the event trigger (the SFR, or a Kalman filter with accel 0.3)
#      against the periodic sender at DC 0.15 and 0.3, for the oracle (the Rx's state known) and the
#      delays DELAYS with no loss, and the one-way link (the Tx's noise-free copy), thresholds STUDY_THRS ->
#      docs/results/classic/headroom.csv (docs/experiments/feedback_delay.md).
#   scripts/classic_frontier.sh        (STEPS="1 2 3 4"; after scripts/build.sh and the data of
#                                       scripts/ship_models.sh step 1)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
DATA=${DATA:-out/rl/data}
OUT=${OUT:-out/classic}
RES=docs/results/classic
STEPS=${STEPS:-"1 2 3 4"}
FB_DELAY=${FB_DELAY:-5}
FB_LOSS=${FB_LOSS:-0.05}
ACCELS="0.03 0.1 0.3 1"
THRS="0.5 0.75 1 1.5 2 3 4 6 8 12 16 24 32 48 64 96"
STUDY_THRS="1 2 3 4 6 8 12 16 24 32 48 64"
DELAYS="1 5 20"
PY=/usr/bin/python3
ARGS="--psnr 10,20,30,40,50 --trajectories $DATA/val --seeds 2 --slots 1200 --threads 2 --strict"
start=$(date +%s)
mkdir -p "$OUT" "$RES"
has_step() { [[ " $STEPS " == *" $1 "* ]]; }
stamp() { echo "classic: $1 ($(( $(date +%s) - start )) s so far)"; }
rates=$($PY scripts/classic_select.py rates | awk '{ print $2 }')

periodic_specs() {
  local s=""
  for r in $rates; do
    s="$s,every_s_sfr:rate=$r,sched=1"
    for a in $ACCELS; do s="$s,kalman:rate=$r,accel=$a,sched=1"; done
  done
  echo "${s#,}"
}
event_specs() {  # $1: the Kalman filters' process noises, $2: the thresholds
  local s=""
  for t in $2; do
    s="$s,skip_error:thr=$t,sched=1"
    for a in $1; do s="$s,kalman_event:thr=$t,accel=$a,sched=1"; done
  done
  echo "${s#,}"
}
feedback_config() {  # $1: path, $2: delay, $3: loss
  printf '[feedback]\nenabled = true\ndelay_slots = %s\nloss_p = %s\n' "$2" "$3" > "$1.tmp" && mv "$1.tmp" "$1"
}

# 1. One-way: the periodic senders.
if has_step 1; then
  [ -f "$RES/val_oneway.summary.csv" ] ||
    "$BIN" --progress eval --schemes "$(periodic_specs)" $ARGS --out "$OUT/val_oneway.csv" > "$OUT/val_oneway.txt"
  [ -f "$RES/val_oneway.summary.csv" ] || cp "$OUT/val_oneway.summary.csv" "$RES/val_oneway.summary.csv"
  stamp "one-way candidates on val/"
fi

# 2. With the feedback link: the event triggers.
if has_step 2; then
  feedback_config "$OUT/feedback.toml" "$FB_DELAY" "$FB_LOSS"
  [ -f "$RES/val_feedback.summary.csv" ] ||
    "$BIN" --config "$OUT/feedback.toml" --progress eval --schemes "$(event_specs "$ACCELS" "$THRS")" $ARGS \
      --out "$OUT/val_feedback.csv" > "$OUT/val_feedback.txt"
  [ -f "$RES/val_feedback.summary.csv" ] || cp "$OUT/val_feedback.summary.csv" "$RES/val_feedback.summary.csv"
  stamp "feedback candidates on val/ (delay $FB_DELAY slots, loss $FB_LOSS)"
fi

# 3. The choice.
if has_step 3; then
  # The feedback schemes choose among the event triggers and the periodic senders.
  { cat "$RES/val_feedback.summary.csv"; tail -n +2 "$RES/val_oneway.summary.csv"; } > "$OUT/val_all.summary.csv"
  cmd="scripts/classic_frontier.sh: isc3 eval --schemes <candidates> $ARGS"
  for d in 0.15 0.3 0.5 1; do
    n=$(awk -v d="$d" 'BEGIN { printf "%d", d * 100 + 0.5 }')
    $PY scripts/classic_select.py choose --results "$RES/val_oneway.csv" --target-dc "$d" --name "classic-dc$n" \
      --out "assets/models/classic-dc$n.scheme.toml" --command "$cmd"
    [ "$d" = 1 ] && continue
    $PY scripts/classic_select.py choose --results "$OUT/val_all.csv" --target-dc "$d" --name "classic-fb-dc$n" \
      --out "assets/models/classic-fb-dc$n.scheme.toml" --feedback-delay "$FB_DELAY" --feedback-loss "$FB_LOSS" \
      --command "$cmd (feedback: delay $FB_DELAY slots, loss $FB_LOSS)"
  done
  stamp "wrote the recipes"
fi

# 4. The feedback-delay study: how much of the oracle's headroom over the periodic sender is left.
if has_step 4; then
  SARGS="--psnr 20,30,40 --trajectories $DATA/val --seeds 2 --slots 1200 --threads 2 --strict"
  labels=""
  for d in oracle $DELAYS oneway; do
    f="$OUT/delay_$d.csv"
    if [ ! -f "$RES/delay_$d.summary.csv" ]; then
      if [ "$d" = oracle ]; then
        specs=$(for t in $STUDY_THRS; do printf 'skip_error:thr=%s,sched=1,oracle=1,kalman_event:thr=%s,accel=0.3,sched=1,oracle=1,' "$t" "$t"; done)
        "$BIN" --progress eval --schemes "${specs%,}" $SARGS --out "$f" > /dev/null
        # The headroom table reads the oracle's rows under the candidates' names.
        sed -i 's/,oracle=1//' "${f%.csv}.summary.csv"
      elif [ "$d" = oneway ]; then
        "$BIN" --progress eval --schemes "$(event_specs 0.3 "$STUDY_THRS")" $SARGS --out "$f" > /dev/null
      else
        feedback_config "$OUT/delay_$d.toml" "$d" 0
        "$BIN" --config "$OUT/delay_$d.toml" --progress eval --schemes "$(event_specs 0.3 "$STUDY_THRS")" $SARGS --out "$f" > /dev/null
      fi
      cp "${f%.csv}.summary.csv" "$RES/delay_$d.summary.csv"
    fi
    # The periodic reference (no feedback needed) sits in every delay's file.
    { cat "$RES/delay_$d.summary.csv"; grep -E '^"?(every_s_sfr|kalman):rate=' "$RES/val_oneway.summary.csv" | grep -E ',(20|30|40),' || true; } \
      > "$OUT/delay_${d}_all.summary.csv"
    labels="$labels d$d=$OUT/delay_${d}_all.csv"
  done
  labels=${labels//doracle=/oracle=}
  labels=${labels//doneway=/oneway=}
  $PY scripts/classic_select.py headroom --results $labels --target-dc 0.15 --target-dc 0.3 --out "$RES/headroom.csv" \
    | tee "$OUT/headroom.md"
  stamp "wrote $RES/headroom.csv"
fi
echo "classic: done in $(( $(date +%s) - start )) s"
