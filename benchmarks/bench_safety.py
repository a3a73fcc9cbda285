"""Cost of the safety layer per 1 kHz tick (it filters every command of every episode).

Run: ``.venv/bin/python benchmarks/bench_safety.py`` — prints medians over 7 repeats of 5000
calls (thread CPU time): a command inside every limit (the fast path), one that needs limiting
(the full filter), and SafeRobot.command() around the simulator's hold (state read + watchdog +
filter + send). ``--compare /tmp/perf-base .`` runs it on each tree, interleaved
(benchmarks/_compare.py).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _compare import bench_main, median_us


def measure() -> dict[str, float]:
    from quadcatch.robot.go1_constants import N_JOINTS, kneel_q
    from quadcatch.robot.interface import JointCommand, RobotState
    from quadcatch.robot.safety import SafeRobot, SafetyLayer

    q = kneel_q()
    state = RobotState(
        0.0,
        q,
        np.zeros(N_JOINTS),
        np.zeros(N_JOINTS),
        np.array([1.0, 0, 0, 0]),
        np.zeros(3),
        np.zeros(3),
    )
    inside = JointCommand.pd(q, 60.0, 2.0, tau_ff_nm=np.ones(N_JOINTS))
    beyond = JointCommand.torque(np.full(N_JOINTS, 100.0))
    layer = SafetyLayer(control_dt_s=0.001)
    fast = median_us(lambda: layer.filter(inside, state), 5000, warmup=200)
    full = median_us(lambda: layer.filter(beyond, state), 5000, warmup=200)

    from quadcatch.sim.world import World

    world = World()
    world.reset(0)
    robot = SafeRobot(world.robot)
    hold = world.kneel_hold_command()
    wrapped = median_us(lambda: robot.command(hold), 5000, warmup=200)
    bare = median_us(lambda: world.robot.command(hold), 5000, warmup=200)
    return {"fast": fast, "full": full, "wrapped": wrapped, "bare": bare,
            "overhead": wrapped - bare}  # fmt: skip


ROWS = [
    ("filter, command inside the limits (fast path) [µs]", "fast", ".1f"),
    ("filter, command beyond the torque limit [µs]", "full", ".1f"),
    ("SafeRobot.command(hold) on the simulator [µs]", "wrapped", ".1f"),
    ("SimRobot.command(hold), bare [µs]", "bare", ".1f"),
    ("overhead per tick [µs]", "overhead", ".1f"),
]


def main() -> None:
    bench_main(__file__, __doc__, measure, ROWS, width=52)


if __name__ == "__main__":
    main()
