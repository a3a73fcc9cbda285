#!/usr/bin/env bash
# The `width` closing strategy's evaluation on the held-out object D (docs/catching-research.md "The
# measured width"): the strategy issue's figures, on the evaluation seed 2612 committed with this
# script before it ran (the A-C grid used 5150, the validation 5152: no throw shared, checked by
# quadcatch.experiments.strategy_search.seeds_disjoint), the contact ensemble, GMM, lab throws,
# oracle perception unless said. `catch` runs beside `width` on the same D-centre throws for the
# pairing. The delays "told" are identified first by `quadcatch calibrate delay` on the simulated
# actuator. Resumable: rerun to finish an interrupted run.
#
#   OMP_NUM_THREADS=1 bash scripts/evaluate_width.sh OUT [WORKERS]
#
# then: .venv/bin/python scripts/paired_campaigns.py OUT/D-center-catch OUT/D-center ...
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:?usage: evaluate_width.sh OUT [WORKERS]}"
W="${2:-2}"
SEED=2612
mkdir -p "$OUT"
Q="${VENV:-.venv}/bin/quadcatch"
export MUJOCO_GL="${MUJOCO_GL:-egl}" OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
run() {
  local name="$1"; shift
  "$Q" campaign --methods gmm --seed "$SEED" --object D --workers "$W" --no-progress \
    --out "$OUT/$name" "$@" | tail -n 4
}

run D-center-catch    --throws 200 --perception oracle --controller catch
run D-center          --throws 200 --perception oracle --controller width
run D-center-yolo     --throws 100 --perception yolo   --controller width
run D-low             --throws 200 --perception oracle --controller width --aim low
for style in casual tumbling; do
  run "D-center-$style" --throws 100 --perception oracle --controller width --throw-style "$style"
done
for ms in 0 5 10; do   # the actuator's command delay, the controller not told (2 ms: D-center)
  printf '[episode]\nactuator_delay_s = %s\n' "$(python3 -c "print($ms / 1000)")" > "$OUT/delay-$ms.toml"
  run "D-delay-${ms}ms" --throws 200 --perception oracle --controller width --config "$OUT/delay-$ms.toml"
done
for ms in 5 10; do     # the same, with the delay identified first from the robot's own response
  "$Q" calibrate delay --robot sim --delay-ms "$ms" --out "$OUT/delay-$ms-told.toml" --force
  printf '[episode]\nactuator_delay_s = %s\n' "$(python3 -c "print($ms / 1000)")" >> "$OUT/delay-$ms-told.toml"
  run "D-delay-${ms}ms-told" --throws 200 --perception oracle --controller width --config "$OUT/delay-$ms-told.toml"
done
for ms in -10 10; do   # the predicted arrival handed to the strategy this much late (< 0: early)
  printf '[episode]\narrival_offset_s = %s\n' "$(python3 -c "print($ms / 1000)")" > "$OUT/offset-$ms.toml"
  run "D-offset${ms}ms" --throws 200 --perception oracle --controller width --config "$OUT/offset-$ms.toml"
done
