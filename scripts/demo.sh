#!/usr/bin/env bash
# The main job: one full simulated episode — stand up onto the rear legs, throw, catch with the
# GMM method and the shipped YOLO detector — printing the outcome and writing
# out/demo/demo.mp4 (external view beside the onboard view, detection box and predicted path
# drawn in) and out/demo/prediction.png. A missing part (stand-up artifact, GMM, detector) stops
# it with the command that makes the part.
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL="${MUJOCO_GL:-egl}" OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
"${VENV:-.venv}/bin/quadcatch" demo --out out/demo
