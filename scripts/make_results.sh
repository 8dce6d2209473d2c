#!/usr/bin/env bash
# docs/results.md's tables and figures, and docs/rl.md's results over training seeds:
#  1. the learned schemes over training seeds (scripts/train_rl_seeds.sh: 5 HR-MADRL seeds, 3 of each
#     other learned scheme, in out/seeds/; finished runs are skipped, unfinished ones resumed: on a
#     fresh machine this step is about 17 trainings of 5-15 min, two at a time);
#  2. every scheme on the held-out test split, each training run as <scheme>/seed<S>
#     (scripts/sweeps/results.toml), the effect-of-T/delta_l rows of scripts/effect_T_delta.sh when
#     they exist, then `isc3 report` into OUT/report;
#  3. the same runs on an unseen kind of path, fast handwriting (scripts/sweeps/unseen.toml), then
#     `isc3 report` into OUT/unseen/report;
#  4. the rate knob (docs/rl.md "The rate knob"): its training runs and their evaluation on the test split
#     (scripts/sweeps/rate_knob.toml), on fast handwriting (rate_unseen.toml) and under the energy view
#     (energy_rate.toml; about 15 more trainings), the receiver bound (scripts/receiver_bound.py) and
#     `isc3 report --bound` into OUT/rate/report;
#  5. the rate knob as a set point beside the cap (scripts/sweeps/rate_set.toml, 12 more trainings) on the
#     test split and on fast handwriting (rate_set_unseen.toml), then `isc3 report --bound` into
#     OUT/rate_set/report (its frontier.png is docs/results/frontier.png);
#  6. the set point with the soft send (scripts/sweeps/rate_soft.toml, 18 more trainings) on the test split
#     and on fast handwriting (rate_soft_unseen.toml), then `isc3 report --bound` into OUT/rate_soft/report
#     (its frontier.png is docs/results/frontier_soft.png);
#  7. a gain decision that lasts (docs/rl.md "A gain decision that lasts"): Case 3 with N = 10/30/60
#     (scripts/sweeps/gain_hold.toml), HR-MADRL with N = 30 (gain_hold_hr.toml) and the soft set point
#     with N = 30 (hold_soft.toml, 12 runs), 24 more trainings, each also on fast handwriting
#     (*_unseen.toml), then `isc3 report --bound` into OUT/hold_soft/report (its frontier.png is
#     docs/results/frontier_hold.png);
#  8. the gain held for 60 slots with the soft set point at D = 0.4 and 0.5, with the softer send
#     (T = 0.2) at D = 0.15, 0.3 and 0.5, and at D = 0.15, 0.3 and 0.5 with the dual step 1.0, over 5 seeds
#     (scripts/sweeps/hold60_soft.toml, 40 runs, and on fast handwriting) and at D = 0.1 under the energy
#     view with T = 0.05, T = 0.2 and T = 0.2 with the dual step 1.0 (energy_hold.toml, 9 runs), then
#     `isc3 report --bound` into OUT/hold60_soft/report, and the last three evaluated with and without
#     the budget guard (scripts/sweeps/energy_guard_config.toml) into OUT/energy_guard.
#   scripts/make_results.sh            (writes out/results/)
# Environment: ISC3_BIN (build/bin/isc3), EFFECT (out/effect/effect.csv).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${ISC3_BIN:-build/bin/isc3}
OUT=out/results
EFFECT=${EFFECT:-out/effect/effect.csv}
mkdir -p "$OUT"
ISC3_BIN="$BIN" scripts/train_rl_seeds.sh
# Fast handwriting as scripts/ship_models.sh makes it (10 test trajectories, no val/).
grep -q '"val"' out/unseen/fast-text/manifest.json 2>/dev/null ||
  "$BIN" --config scripts/sweeps/fast_text.toml data generate --kind text --out out/unseen/fast-text --seed 77 \
    --samples 80000 --test-fraction 0.9 --val-fraction 0
"$BIN" --progress sweep scripts/sweeps/results.toml
"$BIN" --progress sweep scripts/sweeps/unseen.toml
results="$OUT/results.csv"
if [ -f "$EFFECT" ]; then
  { cat "$OUT/results.csv"; tail -n +2 "$EFFECT"; } > "$OUT/results_with_effect.csv.tmp"
  mv "$OUT/results_with_effect.csv.tmp" "$OUT/results_with_effect.csv"
  results="$OUT/results_with_effect.csv"
fi
"$BIN" report --results "$results" --traces "$OUT/traces" --tuning "$OUT/results.tuning.csv" --out "$OUT/report"
"$BIN" report --results "$OUT/unseen/results.csv" --tuning "$OUT/unseen/results.tuning.csv" --out "$OUT/unseen/report"
"$BIN" --progress sweep scripts/sweeps/rate_knob.toml
"$BIN" --progress sweep scripts/sweeps/rate_unseen.toml
"$BIN" --progress sweep scripts/sweeps/energy_rate.toml
mkdir -p "$OUT/bound"
[ -f "$OUT/bound/bound.csv" ] ||
  /usr/bin/python3 scripts/receiver_bound.py --trajectories out/rl/data/test --psnr 10,20,30,40,50 \
    --every 1,2,3,4,5,7,10,14 --triggers 0.1,0.3,0.5,1 --out "$OUT/bound/bound.csv"
"$BIN" report --results "$OUT/rate/results.csv" --tuning "$OUT/rate/results.tuning.csv" --bound "$OUT/bound/bound.csv" \
  --out "$OUT/rate/report"
"$BIN" --progress sweep scripts/sweeps/rate_set.toml
"$BIN" --progress sweep scripts/sweeps/rate_set_unseen.toml
"$BIN" report --results "$OUT/rate_set/results.csv" --tuning "$OUT/rate_set/results.tuning.csv" --bound "$OUT/bound/bound.csv" \
  --out "$OUT/rate_set/report"
"$BIN" --progress sweep scripts/sweeps/rate_soft.toml
"$BIN" --progress sweep scripts/sweeps/rate_soft_unseen.toml
"$BIN" report --results "$OUT/rate_soft/results.csv" --tuning "$OUT/rate_soft/results.tuning.csv" --bound "$OUT/bound/bound.csv" \
  --out "$OUT/rate_soft/report"
for f in gain_hold gain_hold_unseen gain_hold_hr gain_hold_hr_unseen hold_soft hold_soft_unseen; do
  "$BIN" --progress sweep "scripts/sweeps/$f.toml"
done
"$BIN" report --results "$OUT/hold_soft/results.csv" --tuning "$OUT/hold_soft/results.tuning.csv" --bound "$OUT/bound/bound.csv" \
  --out "$OUT/hold_soft/report"
for f in hold60_soft hold60_soft_unseen energy_hold; do
  "$BIN" --progress sweep "scripts/sweeps/$f.toml"
done
"$BIN" report --results "$OUT/hold60_soft/results.csv" --tuning "$OUT/hold60_soft/results.tuning.csv" \
  --bound "$OUT/bound/bound.csv" --out "$OUT/hold60_soft/report"
# The energy view's dual-step-1.0 policies with and without the budget guard (docs/rl.md).
mkdir -p "$OUT/energy_guard"
for g in guard hold; do
  for s in 1 2 3; do
    "$BIN" --config "scripts/sweeps/energy_${g}_config.toml" eval --schemes hr-madrl \
      --models "out/seeds/variants/energy_hold60_dc10_t20_eta1/hr-madrl/seed$s" --trajectories out/rl/data/test \
      --psnr 10,20,30,40,50 --seeds 5 --slots 1200 --power average --commit fixed --out "$OUT/energy_guard/${g}_seed$s.csv"
  done
done
echo "wrote $OUT/results.csv, $OUT/unseen/results.csv, $OUT/rate/results.csv, $OUT/rate_set/results.csv, $OUT/rate_soft/results.csv, $OUT/hold_soft/results.csv, $OUT/hold60_soft/results.csv and their reports"
