"""Every numba kernel of the per-tick path is found again in numba's disk cache by the next
process: a kernel that misses it is compiled afresh in each process, where a robot's (or the
simulated board's) first tick waits for it — the loopback run's watchdog stopped on a state
336 ms old when the physics kernel was a closure that never hit the cache."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

#: one episode (every kernel of the tick path runs in it), then each kernel's cache statistics
#: (the kinematics kernels are compiled into the law's, not called from Python)
_EPISODE = """
import json
from quadcatch.catching.controller import law_kernels
from quadcatch.robot.safety import pass_kernel
from quadcatch.sim import tick_kernel
from quadcatch.sim.episode import run_episode
from quadcatch.sim.episode_config import EpisodeConfig

r = run_episode(EpisodeConfig(), seed=0)
assert r.extra["tick_path"] == "compiled", r.extra["tick_path"]
kernels = {
    "tick": tick_kernel.run_kernel,
    "measure": law_kernels.measure,
    "torques": law_kernels.torques,
    "safety": pass_kernel.passes,
}
print(json.dumps({k: [sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values())]
                  for k, f in kernels.items()}))
"""


def _stats(cache: Path) -> dict[str, list[int]]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "MUJOCO_GL": "egl"}
    out = subprocess.run([sys.executable, "-c", _EPISODE], env=env, capture_output=True,
                         text=True, check=True, timeout=600).stdout  # fmt: skip
    stats: dict[str, list[int]] = json.loads(out.strip().splitlines()[-1])
    return stats


def test_every_kernel_is_loaded_from_the_cache_by_the_next_process(tmp_path: Path) -> None:
    first = _stats(tmp_path)  # an empty cache: every kernel compiled, none loaded
    assert all(hits == 0 for hits, _ in first.values()), first
    second = _stats(tmp_path)
    for name, (hits, misses) in second.items():
        assert hits >= 1 and misses == 0, f"{name}: {hits} cache hits, {misses} misses"
