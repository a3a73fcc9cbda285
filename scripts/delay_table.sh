#!/usr/bin/env bash
# The closing strategy against actuator delay, the controller not told and told (the delay
# identified first by `quadcatch calibrate delay` on the same simulated actuator):
#
#   scripts/delay_table.sh OUT SEED THROWS OBJECT [OBJECT ...]
#
# e.g. scripts/delay_table.sh out/delay 5150 20 A B C (tuning objects) or
#      scripts/delay_table.sh out/delay-D 2612 200 D (the evaluation; its seed committed first).
# Runs, per delay d in 0 2 5 10 ms, one GMM/centre/oracle campaign per object with
# [episode] actuator_delay_s = d (the 2 ms default is the modelled actuator, "not told" and
# "told" alike there), and one more with the calibration's delay_compensation_s; then prints
# every variant's rate and failures and each variant paired with the one before it
# (scripts/paired_campaigns.py; pair any two, e.g. a row against the 2 ms one, with it). With
# INDEPENDENT_OBJECTS=1 the k-th object (from 0) is thrown campaign seed SEED + k, so that the
# objects do not share their throws (orientation, spin and contact draw).
set -euo pipefail
[ $# -ge 4 ] || { sed -n 2,12p "$0"; exit 2; }
out=$1 seed=$2 throws=$3; shift 3
Q=${QUADCATCH:-.venv/bin/quadcatch}
PY=${PYTHON:-.venv/bin/python}
export OMP_NUM_THREADS=1
mkdir -p "$out"
variants=()
for d in 2 0 5 10; do
  for told in no yes; do
    [ "$d" = 2 ] && [ "$told" = yes ] && continue
    name="d${d}-$told"
    cfg="$out/$name.toml"
    printf '[episode]\nactuator_delay_s = %s\n' "$(awk "BEGIN{print $d/1000}")" > "$cfg"
    if [ "$told" = yes ]; then
      $Q calibrate delay --delay-ms "$d" --out "$out/calib-d$d.toml" --force
      sed -n '/^\[episode.controller_overrides\]/,$p' "$out/calib-d$d.toml" >> "$cfg"
    fi
    dirs=()
    k=0
    for o in "$@"; do
      dir="$out/$name-$o"
      s=$seed
      [ "${INDEPENDENT_OBJECTS:-0}" = 1 ] && s=$((seed + k))
      k=$((k + 1))
      [ -f "$dir/summary.json" ] || $Q campaign --methods gmm --aim center --throws "$throws" \
        --seed "$s" --object "$o" --perception oracle --workers 2 --no-progress \
        --config "$cfg" --out "$dir" --force | grep caught
      dirs+=("$dir")
    done
    variants+=("$(IFS=,; echo "${dirs[*]}")")
  done
done
$PY scripts/paired_campaigns.py "${variants[@]}"
