"""Test-wide settings: headless rendering and single-threaded numerics (2 cores, 2 workers)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("YOLO_OFFLINE", "1")

# Property tests draw the same examples on every run of the test command, so CI's verdict
# depends on the tree, not on the draw; `HYPOTHESIS_PROFILE=explore` draws fresh ones (and more).
from hypothesis import settings

settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", max_examples=2000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))
