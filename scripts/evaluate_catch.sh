#!/usr/bin/env bash
# The catch issue's final evaluation: every figure of its table, on an evaluation seed committed
# (docs/results-log.md) before the run, the default world and contact ensemble, GMM, lab throws,
# oracle perception unless said — nothing is tuned on these runs. Resumable: rerun to finish.
#
#   OMP_NUM_THREADS=1 bash scripts/evaluate_catch.sh OUT [SEED] [THROWS] [WORKERS]
#
# SEED (default 2614; 2612, 2613 were evaluations 1, 2) is the campaign seed of every D figure and of A, B, C (each object has its
# own throws: `--object X --seed SEED` throws SeedSequence(SEED) children, the pairing within D is
# by that seed); THROWS (default 200) per figure; Table I keeps the paper's 50 per method (seed
# SEED). Then `.venv/bin/python scripts/evaluate_catch_report.py OUT` prints the table with the
# targets, and `scripts/ablation.py --remove --seed SEED` the ablation. TABLE1=0 runs the figures
# only (Table I's campaigns left out; the YOLO figure stays): the paired re-baseline of a tree
# before a change (PYTHONPATH=<that checkout>/src).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:?usage: evaluate_catch.sh OUT [SEED] [THROWS] [WORKERS]}"
SEED="${2:-2614}"
N="${3:-200}"
W="${4:-2}"
mkdir -p "$OUT"
Q="${VENV:-.venv}/bin/quadcatch"
export MUJOCO_GL="${MUJOCO_GL:-egl}" OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
ms() { awk "BEGIN{print $1/1000}"; }
run() {  # NAME [campaign options...]: one GMM campaign of N throws, skipped once complete
  local name="$1"; shift
  "$Q" campaign --methods gmm --seed "$SEED" --throws "$N" --workers "$W" --no-progress \
    --out "$OUT/$name" "$@" | grep "caught / thrown" | sed "s|^|$name: |"
}

run D-center        --object D --aim center --perception oracle
for o in A B C; do
  run "$o-center"   --object "$o" --aim center --perception oracle
done
run D-low           --object D --aim low --perception oracle
for aim in left right up; do
  run "D-$aim"      --object D --aim "$aim" --perception oracle
done
for style in casual tumbling; do
  run "D-center-$style" --object D --aim center --perception oracle --throw-style "$style"
done
# actuator delay: 2 ms is the modelled default (D-center); not told, then told (the delay
# identified by `quadcatch calibrate delay` on the same simulated actuator)
for d in 0 5 10; do
  printf '[episode]\nactuator_delay_s = %s\n' "$(ms "$d")" > "$OUT/delay-$d.toml"
  run "D-delay-${d}ms" --object D --aim center --perception oracle --config "$OUT/delay-$d.toml"
  cp "$OUT/delay-$d.toml" "$OUT/delay-$d-told.toml"
  "$Q" calibrate delay --delay-ms "$d" --out "$OUT/calib-d$d.toml" --force > /dev/null
  sed -n '/^\[episode.controller_overrides\]/,$p' "$OUT/calib-d$d.toml" >> "$OUT/delay-$d-told.toml"
  run "D-delay-${d}ms-told" --object D --aim center --perception oracle --config "$OUT/delay-$d-told.toml"
done
# the predicted arrival handed to the strategy ±10 ms off
for off in -10 10; do
  printf '[episode]\narrival_offset_s = %s\n' "$(ms "$off")" > "$OUT/offset$off.toml"
  run "D-offset${off}ms" --object D --aim center --perception oracle --config "$OUT/offset$off.toml"
done
# Table I as the paper ran it (D, centre, 50 throws × plane / min-distance / GMM): the paper's
# controller at its A–C-tuned threshold and the default `width` strategy in every throw style (oracle) and
# with the shipped YOLO detector on lab throws; the paper's controller also at the published 0.15 s
# (lab, oracle)
printf '[episode]\nt_thresh_s = 0.15\n' > "$OUT/published.toml"
for style_perception in lab/oracle casual/oracle tumbling/oracle lab/yolo; do
  style=${style_perception%/*} perception=${style_perception#*/}
  [ "$perception" = yolo ] && run D-center-yolo --object D --aim center --perception yolo
  [ "${TABLE1:-1}" = 0 ] && continue  # TABLE1=0: the figures only (a paired re-baseline)
  ctls="width paper"
  [ "$style_perception" = lab/oracle ] && ctls="width paper paper-published"
  for ctl in $ctls; do
    cfg=()
    [ "$ctl" = paper-published ] && cfg=(--config "$OUT/published.toml")
    "$Q" campaign --methods plane,min-distance,gmm --aim center --throws 50 --seed "$SEED" \
      --object D --perception "$perception" --controller "${ctl%-published}" \
      --throw-style "$style" --workers "$W" --no-progress "${cfg[@]}" \
      --out "$OUT/table1-$style-$perception-$ctl" > /dev/null
    echo "table1-$style-$perception-$ctl: done"
  done
done
