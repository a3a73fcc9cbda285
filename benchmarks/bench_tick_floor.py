"""The floor of a Python control tick on the ``Robot`` protocol: what a 1 kHz tick costs beyond
the physics when the controller, the safety layer and the actuator model cost nothing.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_tick_floor.py`` — medians over
7 repeats of 20 000 calls (thread CPU time) of the protocol's unavoidable pieces, on the
simulated world at the kneel (0.25 ms physics, 4 steps a tick):

- one validated :class:`~quadcatch.robot.interface.JointCommand` (the controller's output: five
  12-vectors, shapes and finiteness checked at the edge, as every command is);
- one :class:`~quadcatch.robot.interface.RobotState` as the world reports it
  (:meth:`World.measured_state` after a step: encoders, motor torques, IMU, copied out of MuJoCo);
- the four physics steps' torque writes into MuJoCo's ``ctrl`` (12 floats each), without the
  steps themselves.

Their sum is what is left of a 30 µs non-physics budget for everything else a tick does (the
controller's kinematics and PD, the safety checks, four actuator-model evaluations, the
pipeline's tick, the contact check, the trace, the stop rule). ``--compare /tmp/perf-base .``
runs it on each tree, interleaved (benchmarks/_compare.py).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _compare import bench_main, median_us


def measure() -> dict[str, float]:
    from quadcatch.robot.interface import JointCommand
    from quadcatch.sim.episode import EpisodeConfig, get_world

    world = get_world(EpisodeConfig(perception="oracle"))
    world.reset(0, keyframe="kneel")
    hold = world.kneel_hold_command()
    fields = (hold.q_des_rad, hold.dq_des_rad_s, hold.kp_nm_rad, hold.kd_nms_rad, hold.tau_ff_nm)
    arrays = [np.array(f) for f in fields]  # fresh, writeable, as a controller makes them
    ctrl = world.data.ctrl
    floats = [0.0] * len(ctrl)
    n_sub = world.n_substeps

    def command() -> None:
        JointCommand(*arrays)

    def state() -> None:
        world._state_cache = None  # as after a step: the next read copies out of MuJoCo
        world.measured_state()

    def writes() -> None:
        for _ in range(n_sub):
            ctrl[:] = floats

    parts = (("command", command), ("state", state), ("writes", writes))
    out = {key: median_us(fn, 20000) for key, fn in parts}
    out["floor"] = out["command"] + out["state"] + out["writes"]
    out["left"] = 30.0 - out["floor"]
    return out


ROWS = [
    ("one validated JointCommand [µs]", "command", ".1f"),
    ("one RobotState from the world [µs]", "state", ".1f"),
    ("the physics steps' ctrl writes (4 a tick) [µs]", "writes", ".1f"),
    ("floor of a protocol tick beyond physics [µs]", "floor", ".1f"),
    ("left of 30 µs for everything else [µs]", "left", ".1f"),
]


def main() -> None:
    bench_main(__file__, __doc__, measure, ROWS, width=50)


if __name__ == "__main__":
    main()
