"""Cost of the safety layer per 1 kHz tick (it filters every command of every episode).

Run: ``.venv/bin/python benchmarks/bench_safety.py`` — prints medians over 7 repeats of 5000
calls: a command inside every limit (the fast path), one that needs limiting (the full filter),
and SafeRobot.command() around the simulator's hold (state read + watchdog + filter + send).
"""

from __future__ import annotations

import time

import numpy as np

from quadcatch.robot.go1_constants import N_JOINTS, kneel_q
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.safety import SafeRobot, SafetyLayer


def median_us(fn, n: int = 5000, repeats: int = 7) -> float:
    for _ in range(200):
        fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t0) / n)
    return float(np.median(out)) * 1e6


def main() -> None:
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
    fast = median_us(lambda: layer.filter(inside, state))
    full = median_us(lambda: layer.filter(beyond, state))

    from quadcatch.sim.world import World

    world = World()
    world.reset(0)
    robot = SafeRobot(world.robot)
    hold = world.kneel_hold_command()
    wrapped = median_us(lambda: robot.command(hold))
    bare = median_us(lambda: world.robot.command(hold))
    print(f"filter, command inside the limits (fast path): {fast:7.1f} µs median")
    print(f"filter, command beyond the torque limit:       {full:7.1f} µs median")
    print(f"SafeRobot.command(hold) on the simulator:      {wrapped:7.1f} µs median")
    print(f"SimRobot.command(hold), bare:                  {bare:7.1f} µs median")
    print(f"overhead per tick:                             {wrapped - bare:7.1f} µs")


if __name__ == "__main__":
    main()
