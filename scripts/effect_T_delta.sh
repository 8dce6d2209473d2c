#!/usr/bin/env bash
# The effect of T (the SFR's input window, also the warm-up) and of delta_l (the Huber threshold of the
# rewards) on the proposed method (docs/spec.md §8, docs/results.md). For each variant: retrain what
# depends on it (T: the SFR, then HR-MADRL; delta_l: HR-MADRL), evaluate it like the main results, and
# name its rows hr-madrl:T=..,delta_l=.. so that `isc3 report` draws the effect figure.
#   scripts/effect_T_delta.sh [OUT_DIR]      (default out/effect; resumable: finished steps are skipped)
# Environment: ISC3_BIN (build/bin/isc3), SFR_STEPS (1000), PSNR (10,20,30,40,50), SEEDS (2),
# DATA (out/rl/data: isc3 data generate --seed 1), SI_DATA (out/si_data), TRAJ (eval trajectories).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
OUT=${1:-out/effect}
DATA=${DATA:-out/rl/data}
SI_DATA=${SI_DATA:-out/si_data}
TRAJ=${TRAJ:-$DATA/test}
SFR_STEPS=${SFR_STEPS:-1000}
PSNR=${PSNR:-10,20,30,40,50}
SEEDS=${SEEDS:-2}
SLOTS=${SLOTS:-1200}
mkdir -p "$OUT"
[ -f "$DATA/manifest.json" ] || "$BIN" data generate --out "$DATA" --seed 1
[ -f "$SI_DATA/manifest.json" ] || "$BIN" data generate --out "$SI_DATA" --seed 1
variant() {  # name T delta_l
  local name=$1 T=$2 dl=$3 dir=$OUT/$1
  mkdir -p "$dir/models"
  cp assets/models/sfe_mine.isc3nn "$dir/models/"
  { printf '[reward]\ndelta_l_mm = %s\n[episode]\nwarmup_slots = %s\n[sfr]\nhistory = %s\nbatch = 64\nlr = 0.001\nlong_window_slots = %s\nclosed_loop_fraction = 0.5\n' \
      "$dl" "$T" "$T" "$((2 * T))"; } > "$dir/config.toml"
  if [ "$T" = 80 ]; then
    cp assets/models/sfr_lstm.isc3nn "$dir/models/"
  elif [ ! -f "$dir/models/sfr_lstm.isc3nn" ]; then
    # Fine-tuned from the committed T = 80 model (the LSTM's weights do not depend on T).
    "$BIN" --progress --config "$dir/config.toml" train sfr --data "$SI_DATA" --out "$dir/models/sfr_lstm.isc3nn" \
      --seed 1 --steps "$SFR_STEPS" --init assets/models/sfr_lstm.isc3nn --no-eval
  fi
  printf '[env]\nsfe_model = "%s"\nsfr_model = "%s"\n' "$PWD/$dir/models/sfe_mine.isc3nn" "$PWD/$dir/models/sfr_lstm.isc3nn" \
    >> "$dir/config.toml"
  if [ "$T" = 80 ] && [ "$dl" = 5 ]; then  # the defaults: the committed policies
    cp assets/models/hr-madrl_update.isc3nn assets/models/hr-madrl_gain.isc3nn "$dir/models/"
  elif [ ! -f "$dir/models/hr-madrl_update.isc3nn" ]; then
    "$BIN" --progress --config "$dir/config.toml" train hr-madrl --seed 1 --trajectories "$DATA/train" \
      --eval-episodes 0 --out "$dir/train"
    cp "$dir/train/hr-madrl_update.isc3nn" "$dir/train/hr-madrl_gain.isc3nn" "$dir/models/"
  fi
  "$BIN" --config "$dir/config.toml" eval --schemes hr-madrl --psnr "$PSNR" --trajectories "$TRAJ" --seeds "$SEEDS" \
    --slots "$SLOTS" --models "$dir/models" --out "$dir/results.csv" >/dev/null
  # hr-madrl -> hr-madrl:T=..:delta_l=..
  awk -F, -v n="hr-madrl:T=$T:delta_l=$dl" 'NR == 1 { print; next } $1 == "hr-madrl" { $1 = n } { print }' OFS=, \
    "$dir/results.csv" > "$dir/results.named.csv"
}

variant T40_dl5 40 5
variant T120_dl5 120 5
variant T80_dl2.5 80 2.5
variant T80_dl10 80 10
variant T80_dl5 80 5
{ head -1 "$OUT/T80_dl5/results.named.csv"; for f in "$OUT"/*/results.named.csv; do tail -n +2 "$f"; done; } > "$OUT/effect.csv.tmp"
mv "$OUT/effect.csv.tmp" "$OUT/effect.csv"
echo "wrote $OUT/effect.csv"
