#!/usr/bin/env bash
# The closing strategy's evaluation (docs/catching-research.md "The catch strategy"): every figure of the
# strategy issue's table, on the evaluation seed fixed in the docs before the run (2026; the
# search used 1900, scripts/../experiments/strategy_search.py checks they share no throw), the
# contact ensemble, oracle perception unless said. Resumable: rerun to finish an interrupted run.
#
#   OMP_NUM_THREADS=1 bash scripts/evaluate_strategy.sh OUT [WORKERS] [STYLE]
#
# STYLE is the throw style of every campaign (lab, the default; casual; tumbling).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:?usage: evaluate_strategy.sh OUT [WORKERS] [STYLE]}"
W="${2:-2}"
STYLE="${3:-lab}"
mkdir -p "$OUT"
Q="${VENV:-.venv}/bin/quadcatch"
export MUJOCO_GL="${MUJOCO_GL:-egl}" OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
run() { local name="$1"; shift; "$Q" campaign --methods gmm --seed 2026 --workers "$W" --throw-style "$STYLE" --no-progress --out "$OUT/$name" "$@" | tail -n 5; }

run D-center          --object D --aim center --throws 100 --perception oracle
run D-center-yolo     --object D --aim center --throws 100 --perception yolo
run D-low             --object D --aim low    --throws 100 --perception oracle
printf '[episode]\nstart = "standup"\n' > "$OUT/standup.toml"   # the demo's start: stand up, then catch
run D-center-standup  --object D --aim center --throws 100 --perception oracle --config "$OUT/standup.toml"
for aim in left right up; do
  run "D-$aim"        --object D --aim "$aim" --throws 100 --perception oracle
done
for o in A B C; do
  run "$o-center"     --object "$o" --aim center --throws 100 --perception oracle
done
for ms in 0 2 5 10 15 20; do   # 2 ms is the modelled default, run at 200 throws for the pairing
  printf '[episode]\nactuator_delay_s = %s\n' "$(python3 -c "print($ms/1000)")" > "$OUT/delay-$ms.toml"
  run "D-delay-${ms}ms" --object D --aim center --throws 200 --perception oracle --config "$OUT/delay-$ms.toml"
done
# the same delays with the controller told: t_thresh raised by the delay beyond the modelled 2 ms
for ms in 5 10; do
  tt=$(python3 -c "print(0.02124433091229972 + ($ms - 2) / 1000)")
  printf '[episode]\nactuator_delay_s = %s\nt_thresh_s = %s\n' "$(python3 -c "print($ms/1000)")" "$tt" > "$OUT/delay-$ms-told.toml"
  run "D-delay-${ms}ms-told" --object D --aim center --throws 200 --perception oracle --config "$OUT/delay-$ms-told.toml"
done
# Table I as the paper ran it (D, 50 throws x 3 methods), with the paper's controller and the catch strategy
for perception in oracle yolo; do
  for ctl in paper catch; do
    "$Q" campaign --methods plane,min-distance,gmm --aim center --throws 50 --seed 0 --object D \
      --perception "$perception" --controller "$ctl" --throw-style "$STYLE" --workers "$W" --no-progress \
      --out "$OUT/table1-$perception-$ctl" | tail -n 6
  done
done
