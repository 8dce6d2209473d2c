#!/bin/sh
# Reproduces assets/models/sfe_mine.isc3nn and assets/models/sfr_lstm.isc3nn (docs/si.md): the dataset,
# both trainings (resumable: rerun after an interruption and each continues from its checkpoint), the
# loss curves as CSV and PNG, and the SFR's evaluation table.
#   scripts/train_si_models.sh [BUILD_DIR] [OUT_DIR]
# BUILD_DIR defaults to build (the CLI at BUILD_DIR/bin/isc3); OUT_DIR to assets/models.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
out=${2:-$here/assets/models}
isc3=$build/bin/isc3
data=$here/out/si_data
seed=1
SFE_STEPS=${SFE_STEPS:-3000}
SFR_STEPS=${SFR_STEPS:-700}

mkdir -p "$out"
if [ ! -f "$data/manifest.json" ]; then
  # 60 000 train + 12 000 test samples (the [data] defaults), split by trajectory.
  "$isc3" data generate --out "$data" --seed "$seed"
fi
/usr/bin/time -f "sfe: %e s wall" "$isc3" --progress train sfe --data "$data" --out "$out/sfe_mine.isc3nn" \
  --seed "$seed" --steps "$SFE_STEPS" --plot | tee "$out/sfe_mine.train.txt"
/usr/bin/time -f "sfr: %e s wall" "$isc3" --progress train sfr --data "$data" --out "$out/sfr_lstm.isc3nn" \
  --seed "$seed" --steps "$SFR_STEPS" --plot | tee "$out/sfr_lstm.train.txt"
