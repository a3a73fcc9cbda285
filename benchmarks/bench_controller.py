"""Cost of one catching-controller tick for both front legs (target ≤ 50 µs; issue 7 §5).

One tick = trunk pose from IMU + rear-foot odometry, FK + Jacobian of both front legs, the
Cartesian PD of seed paper Sec. III-D2, the rear-leg hold, the torque clamp and the
``JointCommand``. Prints the median over repeated blocks. Run:
``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_controller.py``.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from quadcatch.catching.controller import CatchController, CatchControllerConfig
from quadcatch.robot.interface import JointCommand
from quadcatch.sim.world import World


def main(blocks: int = 30, per_block: int = 1000) -> None:
    world = World()
    state = world.robot.state()
    ctl = CatchController(CatchControllerConfig(), world.workspace, world.kneel_hold_command)
    ctl.reset(state, world.catch_frame.T_C_trunk)
    ctl.set_target(np.array([0.25, 0.01, -0.06]), 10.0)
    z = np.zeros(12)
    step_us, cmd_us = [], []
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(per_block):
            ctl.step(state)
        step_us.append((time.perf_counter() - t0) / per_block * 1e6)
        t0 = time.perf_counter()
        for _ in range(per_block):
            JointCommand(z, z, z, z, z)
        cmd_us.append((time.perf_counter() - t0) / per_block * 1e6)
    med = statistics.median(step_us)
    ref = statistics.median(cmd_us)
    print(f"controller step (both front legs + rear hold): median {med:.1f} us (target <= 50 us)")
    print(f"reference: one validated JointCommand(...) construction: median {ref:.1f} us")
    print(f"ratio step / JointCommand: {med / ref:.2f}")


def load_reference_us() -> float:
    """Best-of-5 cost of ``sum(range(1000))`` here: a CPU-load yardstick, so that runs under
    different load (2 shared cores) can be compared."""
    import timeit

    return 1e6 * min(timeit.repeat("sum(range(1000))", number=5000, repeat=5)) / 5000


if __name__ == "__main__":
    main()
    print(f"load reference: sum(range(1000)) takes {load_reference_us():.1f} us here")
