"""Cost of one catching-controller tick for both front legs (target ≤ 50 µs; issue 7 §5).

One tick = trunk pose from IMU + rear-foot odometry, FK + Jacobian of both front legs, the
Cartesian PD of seed paper Sec. III-D2 with the legs' gravity compensation (the default
``catch`` preset's), the rear-leg hold, the torque clamp, the limit keeping and the
``JointCommand``; by the compiled law (the default since issue 33) and by the numpy reference
(``compiled = false``). Prints the median over repeated blocks (thread CPU time). Run:

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_controller.py
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_controller.py --compare /tmp/perf-base .
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _compare import bench_main


def measure(blocks: int = 30, per_block: int = 500) -> dict[str, float]:
    from quadcatch.catching.controller import CatchController
    from quadcatch.catching.presets import controller_config
    from quadcatch.robot.interface import JointCommand
    from quadcatch.sim.world import World

    world = World()
    state = world.robot.state()
    out: dict[str, float] = {}
    variants: list[tuple[str, dict[str, object]]] = [("paper", {}), ("catch", {})]
    if "compiled" in {f.name for f in dataclasses.fields(controller_config("catch"))}:
        # the numpy reference beside the default (the compiled law since issue 33; on a tree
        # of the first part the default is the reference and this its compiled gravity)
        default_compiled = controller_config("catch").compiled
        variants.append(("catch", {"compiled": not default_compiled}))
        variants.append(("paper", {"compiled": not default_compiled}))
    for name, overrides in variants:
        cfg = controller_config(name, **overrides)
        ctl = CatchController(cfg, world.workspace, world.kneel_hold_command)
        ctl.reset(state, world.catch_frame.T_C_trunk)
        ctl.set_target(np.array([0.25, 0.01, -0.06]), 10.0)
        for _ in range(200):
            ctl.step(state)
        step_us = []
        for _ in range(blocks):
            t0 = time.thread_time()
            for _ in range(per_block):
                ctl.step(state)
            step_us.append((time.thread_time() - t0) / per_block * 1e6)
        key = f"step_{name}{'_other' if overrides else ''}_us"
        out[key] = statistics.median(step_us)
    z = np.zeros(12)
    cmd_us = []
    for _ in range(blocks):
        t0 = time.thread_time()
        for _ in range(per_block):
            JointCommand(z, z, z, z, z)
        cmd_us.append((time.thread_time() - t0) / per_block * 1e6)
    out["joint_command_us"] = statistics.median(cmd_us)
    return out


ROWS = [
    ("controller step, 'catch' preset (gravity compensation) [µs]", "step_catch_us", ".1f"),
    ("controller step, 'paper' preset [µs]", "step_paper_us", ".1f"),
    (
        "controller step, 'catch', the other path (numpy / compiled) [µs]",
        "step_catch_other_us",
        ".1f",
    ),
    ("controller step, 'paper', the other path [µs]", "step_paper_other_us", ".1f"),
    ("reference: one validated JointCommand(...) [µs]", "joint_command_us", ".1f"),
]


def report(res: dict[str, float]) -> None:
    print(f"controller step, 'catch' preset (both front legs + gravity compensation + rear hold): "
          f"median {res['step_catch_us']:.1f} us (target <= 50 us)")  # fmt: skip
    print(f"controller step, 'paper' preset: median {res['step_paper_us']:.1f} us")
    if "step_catch_other_us" in res:
        print(f"the same steps on the other path (the numpy reference, compiled = false): "
              f"'catch' {res['step_catch_other_us']:.1f} us, 'paper' "
              f"{res['step_paper_other_us']:.1f} us")  # fmt: skip
    print(f"reference: one validated JointCommand(...) construction: "
          f"median {res['joint_command_us']:.1f} us")  # fmt: skip
    print(f"load reference: sum(range(1000)) takes {load_reference_us():.1f} us here")


def main() -> None:
    bench_main(__file__, __doc__, measure, ROWS, report=report)


def load_reference_us() -> float:
    """Best-of-5 cost of ``sum(range(1000))`` here: a CPU-load yardstick, so that runs under
    different load (2 shared cores) can be compared."""
    import timeit

    return 1e6 * min(timeit.repeat("sum(range(1000))", number=5000, repeat=5)) / 5000


if __name__ == "__main__":
    main()
