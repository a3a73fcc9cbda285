"""Campaign throughput by backend, and the cost model of a large sweep (issue 23 §2).

Runs the same oracle campaign (``--throws`` throws of object D, one method) serially, on
``--workers`` local processes and on a private Ray instance with as many CPUs, checks that the
three give the same per-throw outcomes, and prints for each: wall time, throws per minute, and
throws per **core-minute** (throws / (wall minutes × cores used)). From the serial rate it prints
the core-hours a 100 000-throw sweep costs, for oracle perception and — from ``--yolo-throws``
rendered-YOLO throws, if asked — for the detector on rendered frames.

Run: ``MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_backends.py``
(``--throws 40 --workers 2 --yolo-throws 6``).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from quadcatch.experiments.backends import BackendConfig
from quadcatch.experiments.campaign import CampaignConfig, run_campaign
from quadcatch.provenance import cpu_model

SWEEP_THROWS = 100_000


def _run(cfg: CampaignConfig, backend: BackendConfig) -> tuple[float, dict[int, bool]]:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = run_campaign(cfg, tmp, backend=backend, progress=False)
        wall = time.perf_counter() - t0
    return wall, {r["index"]: bool(r["result"]["success"]) for r in res.records}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--throws", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--yolo-throws", type=int, default=0, help="rendered YOLO throws (serial)")
    ap.add_argument("--seed", type=int, default=2300)
    args = ap.parse_args()
    cfg = CampaignConfig(throws=args.throws, seed=args.seed, perception="oracle", methods=("gmm",))
    rows: list[tuple[str, int, float]] = []
    outcomes: dict[str, dict[int, bool]] = {}
    for name, backend, cores in (
        ("serial", BackendConfig("local", 1), 1),
        (f"local ×{args.workers}", BackendConfig("local", args.workers), args.workers),
        (f"ray ×{args.workers}", BackendConfig("ray", args.workers), args.workers),
    ):
        wall, out = _run(cfg, backend)
        rows.append((name, cores, wall))
        outcomes[name] = out
    same = all(o == outcomes["serial"] for o in outcomes.values())
    print(f"CPU: {cpu_model()} ({os.cpu_count()} cores); {args.throws} oracle throws of D, gmm")
    print(f"{'backend':>12} {'cores':>5} {'wall s':>8} {'throws/min':>11} {'per core-min':>13}")
    for name, cores, wall in rows:
        per_min = args.throws / (wall / 60)
        print(f"{name:>12} {cores:>5} {wall:8.1f} {per_min:11.1f} {per_min / cores:13.1f}")
    print(f"same per-throw outcomes on every backend: {same}")
    serial_rate = args.throws / (rows[0][2] / 60)
    cost: dict[str, Any] = {"oracle": SWEEP_THROWS / serial_rate / 60}
    if args.yolo_throws:
        ycfg = CampaignConfig(
            throws=args.yolo_throws, seed=args.seed, perception="yolo", methods=("gmm",)
        )
        wall, _ = _run(ycfg, BackendConfig("local", 1))
        cost["yolo"] = SWEEP_THROWS / (args.yolo_throws / (wall / 60)) / 60
    for perception, hours in cost.items():
        print(
            f"cost model: {SWEEP_THROWS} {perception} throws ≈ {hours:.0f} core-hours "
            f"(≈ {hours / 64:.1f} h on 64 cores, at this machine's serial rate)"
        )
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
