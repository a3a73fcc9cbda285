"""Oracle episodes per minute per core (target ≥ 120; issue 7 §5), with where the time goes.

Runs ``--n`` centre throws (min-distance, object B, oracle perception, no rendering, no log)
after one warm-up episode that compiles the world, in this single process (one core), and prints
the median wall time per episode, the throughput, and the median per-tick split: the pipeline
(frames → targets, the controller), the command (safety layer + actuator input) and the physics
step. Also the oracle locator's median cost per frame, the pipeline's default processing time
for oracle perception. Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_episode.py``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from quadcatch.perception.camera import CameraPose, Intrinsics
from quadcatch.perception.frame import Frame
from quadcatch.perception.oracle import OracleLocator
from quadcatch.perception.sensor_model import SensorModel
from quadcatch.sim.episode import EpisodeConfig, run_episode


def oracle_cost_us(n: int = 2000) -> float:
    K = Intrinsics.from_hfov(640, 480, 90.0)
    pose = CameraPose.from_tilt(np.radians(10.0), (0.05, 0.0, 0.1))
    frame = Frame(0, 0.5, 0.58, None, None, K, pose.T, truth_p_C_m=np.array([1.8, 0.05, 0.3]))
    loc = OracleLocator(SensorModel(), np.random.default_rng(0))
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        loc.locate(frame)
        ts.append(time.perf_counter() - t0)
    return 1e6 * statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=20)
    args = ap.parse_args()
    cfg = EpisodeConfig(method="min-distance", object_name="B", perception="oracle")
    run_episode(cfg, 10_000)  # warm-up: compiles and caches the world
    walls, ticks, pipe, cmd, phys, ok = [], [], [], [], [], 0
    caught_walls: list[float] = []
    for seed in range(args.n):
        t0 = time.perf_counter()
        r = run_episode(cfg, seed)
        walls.append(time.perf_counter() - t0)
        ticks.append(r.timings["ticks"])
        pipe.append(r.timings["pipeline_us_per_tick"])
        cmd.append(r.timings["command_us_per_tick"])
        phys.append(r.timings["physics_us_per_tick"])
        ok += int(r.success)
        if r.success:
            caught_walls.append(walls[-1])
    med = statistics.median(walls)
    print(f"oracle episodes: n={args.n}, median wall {med:.3f} s per episode, "
          f"median {statistics.median(ticks):.0f} ticks ({ok}/{args.n} caught)")  # fmt: skip
    print(f"throughput: {60.0 / med:.0f} episodes/min/core (target >= 120); mean-based "
          f"{60.0 / statistics.fmean(walls):.0f}")  # fmt: skip
    if caught_walls:
        mc = statistics.median(caught_walls)
        print(f"caught episodes only (1 s hold): median {mc:.3f} s → {60.0 / mc:.0f} per min/core")
    pm, cm, ph = (statistics.median(v) for v in (pipe, cmd, phys))
    print(f"per tick (median): pipeline {pm:.0f} us, command (safety layer + actuator input) "
          f"{cm:.0f} us, physics {ph:.0f} us")  # fmt: skip
    print(f"oracle locator: median {oracle_cost_us():.0f} us per frame")


def load_reference_us() -> float:
    """Best-of-5 cost of ``sum(range(1000))`` here: a CPU-load yardstick, so that runs under
    different load (2 shared cores) can be compared."""
    import timeit

    return 1e6 * min(timeit.repeat("sum(range(1000))", number=5000, repeat=5)) / 5000


if __name__ == "__main__":
    main()
    print(f"load reference: sum(range(1000)) takes {load_reference_us():.1f} us here")
