#!/usr/bin/env bash
# Table I of the paper and the headline figure, once per throw style (docs/results-log.md,
# "The world of 2026-12-23"): object D only here, in evaluation — nothing is tuned on these runs.
#
#   OMP_NUM_THREADS=1 bash scripts/world_tables.sh OUT [WORKERS] [STYLES]
#
# For each style (default: lab casual tumbling): Table I as the paper ran it (D, centre, 50 throws
# × plane / min-distance / GMM, seed 0) with the `catch` strategy and with the paper's controller,
# oracle perception; for `lab` also with the shipped YOLO detector; and the headline figure
# (D, centre, GMM, 100 throws, the evaluation seed 2026, oracle). Resumable: rerun to finish.
# CONFIG=FILE.toml adds `--config FILE.toml` to every campaign (e.g. data/worlds/friction-normal.toml,
# the world the README's tables were measured in before 2026-12-24).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:?usage: world_tables.sh OUT [WORKERS] [STYLES]}"
W="${2:-2}"
STYLES="${3:-lab casual tumbling}"
mkdir -p "$OUT"
Q="${VENV:-.venv}/bin/quadcatch"
CFG=()
[ -n "${CONFIG:-}" ] && CFG=(--config "$CONFIG")
export MUJOCO_GL="${MUJOCO_GL:-egl}" OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
for style in $STYLES; do
  perceptions=oracle
  [ "$style" = lab ] && perceptions="oracle yolo"
  for perception in $perceptions; do
    for ctl in catch paper; do
      "$Q" campaign --methods plane,min-distance,gmm --aim center --throws 50 --seed 0 --object D \
        --perception "$perception" --controller "$ctl" --throw-style "$style" --workers "$W" \
        --no-progress "${CFG[@]}" --out "$OUT/$style/table1-$perception-$ctl" | tail -n 6
    done
  done
  "$Q" campaign --methods gmm --aim center --throws 100 --seed 2026 --object D --perception oracle \
    --throw-style "$style" --workers "$W" --no-progress "${CFG[@]}" --out "$OUT/$style/D-center" | tail -n 4
done
