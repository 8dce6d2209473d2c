#!/usr/bin/env bash
# Reproduces assets/models/sfe_mine.isc3nn and assets/models/sfr_lstm.isc3nn (docs/si.md): the dataset,
# both trainings (resumable: rerun after an interruption and each continues from its checkpoint), the
# loss curves as CSV and PNG, and the SFR's evaluation table.
#   scripts/train_si_models.sh [BUILD_DIR] [OUT_DIR]
# BUILD_DIR defaults to build (the CLI at BUILD_DIR/bin/isc3); OUT_DIR to assets/models.
set -euo pipefail  # a failed training fails the script (also through | tee)
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
out=${2:-$here/assets/models}
isc3=$build/bin/isc3
data=$here/out/si_data
seed=1
SFE_STEPS=${SFE_STEPS:-3000}
SFR_STEPS=${SFR_STEPS:-5000}
SFR_FINETUNE_STEPS=${SFR_FINETUNE_STEPS:-2000}

mkdir -p "$out" "$here/out"
if [ ! -f "$data/manifest.json" ]; then
  # 60 000 train + 12 000 test samples (the [data] defaults), split by trajectory.
  "$isc3" data generate --out "$data" --seed "$seed"
fi
/usr/bin/time -f "sfe: %e s wall" "$isc3" --progress train sfe --data "$data" --out "$out/sfe_mine.isc3nn" \
  --seed "$seed" --steps "$SFE_STEPS" --plot | tee "$out/sfe_mine.train.txt"
# The committed SFR (assets/models/sfr_lstm.md): stage 1, batch 64, lr 2e-3, windows of 80-160 slots, all
# received (the other [sfr] keys at their defaults: input_scale_mm = 100, anchor_weight_mm = 5); stage 2
# fine-tunes it with half the windows closed-loop (the receiver's own reconstructions in unsent slots).
sfr_config=$here/out/si_sfr.toml
printf '[sfr]\nbatch = 64\nlr = 0.002\nlong_window_slots = 160\n' > "$sfr_config"
/usr/bin/time -f "sfr stage 1: %e s wall" "$isc3" --progress --config "$sfr_config" train sfr --data "$data" \
  --out "$here/out/sfr_stage1.isc3nn" --seed "$seed" --steps "$SFR_STEPS" --plot | tee "$out/sfr_lstm.stage1.train.txt"
cp "$here/out/sfr_stage1.loss.csv" "$out/sfr_lstm.stage1.loss.csv"
cp "$here/out/sfr_stage1.loss.png" "$out/sfr_lstm.stage1.loss.png" 2>/dev/null || true
sfr_cl_config=$here/out/si_sfr_cl.toml
printf '[sfr]\nbatch = 64\nlr = 0.001\nlong_window_slots = 160\nclosed_loop_fraction = 0.5\n' > "$sfr_cl_config"
/usr/bin/time -f "sfr stage 2: %e s wall" "$isc3" --progress --config "$sfr_cl_config" train sfr --data "$data" \
  --out "$out/sfr_lstm.isc3nn" --seed 2 --steps "$SFR_FINETUNE_STEPS" --init "$here/out/sfr_stage1.isc3nn" --plot \
  | tee "$out/sfr_lstm.train.txt"
