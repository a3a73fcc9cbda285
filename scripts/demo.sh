#!/usr/bin/env bash
# The main job. Until the simulator's catch episode lands: `quadcatch predict` on the bundled
# sample track, with the plot written.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out/demo
.venv/bin/quadcatch predict data/sample_track.csv --method min-distance --plot out/demo/prediction.png
