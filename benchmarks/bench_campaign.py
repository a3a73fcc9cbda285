"""Campaign throughput and the frame → target latency (issue 8 §5).

Prints, for one core (a serial campaign in this process):

* throws per minute with oracle perception (target ≥ 120) — from the median wall time of an
  episode and from the whole campaign's wall time;
* throws per minute with rendered YOLO perception (target ≥ 10);
* the per-frame latency of the whole frame → target path with the real detector (target ≤ 20 ms
  median): locating a delivered frame (detector + robust depth → a point in C) plus the
  estimator (throw-start trigger, predictor update, catch-point selection), timed for every
  frame of a few YOLO episodes.

Run: ``MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_campaign.py``
(``--part oracle|yolo|latency`` for one part; ``--throws N`` per method).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from quadcatch.experiments.campaign import CampaignConfig, run_campaign


def throughput(perception: str, throws: int, methods: tuple[str, ...]) -> dict[str, Any]:
    cfg = CampaignConfig(methods=methods, throws=throws, seed=2024, perception=perception)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = run_campaign(cfg, tmp, progress=False)
        wall = time.perf_counter() - t0
    per = [r["wall_s"] for r in res.records]
    med = statistics.median(per)
    ok = sum(1 for r in res.records if r["result"]["success"])
    return {
        "perception": perception,
        "episodes": len(per),
        "median_episode_s": med,
        "throws_per_min_median": 60.0 / med,
        "throws_per_min_campaign": 60.0 * len(per) / wall,
        "successes": ok,
    }


def frame_latency(episodes: int, object_name: str = "D") -> dict[str, Any]:
    from bench_frame_path import timed_frames  # the same instrumented calls, wall clock

    frames, est_s = timed_frames(episodes, object_name, clock=time.perf_counter)
    loc_s = [s for _, s in frames]
    n = min(len(loc_s), len(est_s))
    total = [a + b for a, b in zip(loc_s[:n], est_s[:n], strict=True)]
    return {
        "frames": n,
        "locate_median_ms": 1e3 * statistics.median(loc_s),
        "estimator_median_ms": 1e3 * statistics.median(est_s),
        "frame_to_target_median_ms": 1e3 * statistics.median(total),
        "frame_to_target_p95_ms": 1e3 * sorted(total)[int(0.95 * (n - 1))],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--part", choices=("all", "oracle", "yolo", "latency"), default="all")
    ap.add_argument("--throws", type=int, default=10, help="throws per method (oracle)")
    ap.add_argument("--yolo-throws", type=int, default=2, help="throws per method (yolo)")
    ap.add_argument("--latency-episodes", type=int, default=2)
    ap.add_argument("--latency-object", default="D", help="the object of the latency episodes")
    ap.add_argument("--methods", default="plane,min-distance,gmm", help="methods of the campaigns")
    args = ap.parse_args()
    methods = tuple(m for m in args.methods.split(",") if m)
    print(f"# one core, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}", file=sys.stderr)
    if args.part in ("all", "oracle"):
        r = throughput("oracle", args.throws, methods)
        print(
            f"oracle: {r['episodes']} episodes, median {r['median_episode_s']:.3f} s/episode → "
            f"{r['throws_per_min_median']:.0f} throws/min/core (median), "
            f"{r['throws_per_min_campaign']:.0f} over the campaign (target ≥ 120); "
            f"{r['successes']} caught"
        )
    if args.part in ("all", "yolo"):
        r = throughput("yolo", args.yolo_throws, methods)
        print(
            f"yolo: {r['episodes']} episodes, median {r['median_episode_s']:.3f} s/episode → "
            f"{r['throws_per_min_median']:.1f} throws/min/core (median), "
            f"{r['throws_per_min_campaign']:.1f} over the campaign (target ≥ 10); "
            f"{r['successes']} caught"
        )
    if args.part in ("all", "latency"):
        r = frame_latency(args.latency_episodes, args.latency_object)
        print(
            f"frame → target (yolo): {r['frames']} frames, median "
            f"{r['frame_to_target_median_ms']:.1f} ms (locate {r['locate_median_ms']:.1f} + "
            f"estimator {r['estimator_median_ms']:.2f}), p95 {r['frame_to_target_p95_ms']:.1f}"
            f" ms (target ≤ 20 ms median)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
