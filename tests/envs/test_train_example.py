"""examples/train_sb3.py end to end with a few training steps and one held-out throw."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "train_sb3.py"


def test_train_example_smoke(tmp_path: Path) -> None:
    # run as a user runs it, in its own interpreter: torch's runtime is not mixed into a test
    # worker that has ONNX Runtime, MuJoCo's EGL context and others loaded already
    out = tmp_path / "sb3"
    argv = ["--timesteps", "16", "--n-steps", "16", "--eval-throws", "1", "--out", str(out)]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    res = subprocess.run(
        [sys.executable, str(EXAMPLE), *argv],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        check=False,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    assert (out / "model.zip").is_file()
    assert (out / "log" / "progress.csv").is_file()  # the training log beside the model
    saved = json.loads((out / "eval.json").read_text(encoding="utf-8"))
    assert saved["eval"]["n"] == 1
    assert saved["train"]["timesteps"] >= 16
    assert "agent" in res.stdout and "scripted" in res.stdout and "Wilson 95 %" in res.stdout
