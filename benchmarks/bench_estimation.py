#!/usr/bin/env python3
"""Speed of the estimation core: one predictor update (per kind), one catch-point selection (per
method; mixtures of 1 and 3 components), the per-frame path after detection (oracle locate +
throw start + predictor + selection, per method, on a throw's frames) and one rendered-frame
depth corruption at 640×480.

    .venv/bin/python benchmarks/bench_estimation.py [--repeats 20]
    .venv/bin/python benchmarks/bench_estimation.py --compare /tmp/perf-base . [--rounds 5]

(``--compare``: the same figures on each tree, interleaved rounds, medians; benchmarks/_compare.py.)

Prints medians per call, as wall-clock time and as the thread's CPU time (the two agree on an
idle machine; on a shared, overloaded one the wall time includes waiting for a core), and the
best of 5 rounds' CPU medians (the least-contended round: closest to an idle machine's figure).
Targets (issue 2): ≤ 30 µs per update, ≤ 100 µs per selection, ≤ 3 ms per corrupt_depth.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _compare import cpu_name, interleaved, table

from quadcatch.catching.reach_gmm import ReachGmm
from quadcatch.catching.selection import (
    GmmMaxLikelihood,
    MinDistanceToCenter,
    PlaneIntersection,
)
from quadcatch.estimation.ballistic import PREDICTOR_KINDS, make_predictor
from quadcatch.perception.camera import CameraPose, Intrinsics
from quadcatch.perception.sensor_model import SensorModel

G = 9.81
CENTER = np.array([0.215, 0.0, -0.067])


ROUNDS = 5


class Timer:
    """Collects wall-clock and thread-CPU durations of repeated calls [ns], in rounds."""

    def __init__(self) -> None:
        self.wall: list[int] = []
        self.cpu: list[int] = []
        self.round_medians: list[float] = []
        self._start = 0

    def end_round(self) -> None:
        self.round_medians.append(float(np.median(self.cpu[self._start :])))
        self._start = len(self.cpu)

    def __enter__(self) -> Timer:
        self._w = time.perf_counter_ns()
        self._c = time.thread_time_ns()
        return self

    def __exit__(self, *exc: object) -> None:
        self.cpu.append(time.thread_time_ns() - self._c)
        self.wall.append(time.perf_counter_ns() - self._w)

    def medians(self, unit: float) -> tuple[float, float, float]:
        """(median wall, median CPU, best round's median CPU) in ``unit`` ns."""
        if len(self.cpu) > self._start:
            self.end_round()
        return (
            float(np.median(self.wall)) / unit,
            float(np.median(self.cpu)) / unit,
            min(self.round_medians) / unit,
        )


def throw(rng: np.random.Generator, n: int = 14) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    K = Intrinsics.from_hfov(640, 480, 90.0)
    pose = CameraPose.from_tilt(math.radians(10.0), (0.05, 0.0, 0.10))
    sm = SensorModel()
    taus = np.arange(n) / 30.0
    ts, ps, covs = [], [], []
    v0 = np.array([-3.97, 0.0, 0.95])
    for tau in taus:
        p = np.array([2.0, 0.02, 0.5]) + v0 * tau + np.array([0, 0, -0.5 * G * tau * tau])
        m = sm.observe(p, pose, K, rng, float(tau), float(tau))
        if m.ok:
            assert m.p_C_m is not None and m.cov_C_m2 is not None
            ts.append(float(tau))
            ps.append(m.p_C_m)
            covs.append(m.cov_C_m2)
    return np.array(ts), np.array(ps), covs


def bench_updates(repeats: int) -> dict[str, tuple[float, float, float]]:
    rng = np.random.default_rng(0)
    throws = [throw(rng) for _ in range(repeats)]
    out = {}
    for kind in PREDICTOR_KINDS:
        timer = Timer()
        for _ in range(ROUNDS):
            for ts, ps, covs in throws:
                pred = make_predictor(kind)
                for t, p, c in zip(ts, ps, covs, strict=True):
                    with timer:
                        pred.update(t, p, c)
            timer.end_round()
        out[kind] = timer.medians(1e3)
    return out


def bench_selection(repeats: int) -> dict[str, tuple[float, float, float]]:
    rng = np.random.default_rng(1)
    ts, ps, _ = throw(rng, 8)
    pred = make_predictor("paper")
    for t, p in zip(ts, ps, strict=True):
        pred.update(t, p)
    gm1 = ReachGmm(np.array([1.0]), CENTER[None], np.array([np.diag([0.03, 0.05, 0.04]) ** 2]))
    gm3 = ReachGmm(
        np.array([0.5, 0.3, 0.2]),
        CENTER + np.array([[0, 0, 0], [0.02, 0.08, 0.03], [0.0, -0.08, -0.05]]),
        np.array([np.diag([0.03, 0.04, 0.04]) ** 2] * 3),
    )
    sels = {
        "plane": PlaneIntersection(),
        "min-distance": MinDistanceToCenter(center_m=CENTER),
        "gmm (K=1)": GmmMaxLikelihood(gm1),
        "gmm (K=3)": GmmMaxLikelihood(gm3),
    }
    t_now = float(ts[-1])
    out = {}
    for name, sel in sels.items():
        assert sel.select(pred, t_now), name
        timer = Timer()
        for _ in range(ROUNDS):
            for _ in range(40 * repeats):
                with timer:
                    sel.select(pred, t_now)
            timer.end_round()
        out[name] = timer.medians(1e3)
    return out


def bench_depth(repeats: int) -> tuple[float, float, float]:
    K = Intrinsics.from_hfov(640, 480, 90.0)
    sm = SensorModel()
    rng = np.random.default_rng(2)
    depth = np.full((480, 640), 3.0, dtype=np.float32)
    depth[300:, :] = np.linspace(1.0, 2.5, 180)[::-1, None]  # a floor
    depth[200:240, 300:340] = 1.8  # the object
    mask = np.zeros(depth.shape, dtype=bool)
    mask[200:240, 300:340] = True
    sm.corrupt_depth(depth, K, rng, mask)
    timer = Timer()
    for _ in range(ROUNDS):
        for _ in range(2 * repeats):
            with timer:
                sm.corrupt_depth(depth, K, rng, mask)
        timer.end_round()
    return timer.medians(1e6)


def bench_frame_path(repeats: int) -> dict[str, tuple[float, float, float]]:
    """Per frame: the oracle locator on the frame, then the estimator (throw start, predictor,
    selector, the outcome) — everything of the per-frame path after the detector."""
    from quadcatch.catching.assembly import build_estimator
    from quadcatch.catching.pipeline import PipelineConfig
    from quadcatch.perception.frame import Frame
    from quadcatch.perception.oracle import OracleLocator
    from quadcatch.robot.rig import load_rig

    rig = load_rig()
    K = Intrinsics.from_hfov(640, 480, 90.0)
    T = CameraPose.from_tilt(math.radians(10.0), (0.05, 0.0, 0.10)).T
    v0 = np.array([-3.97, 0.0, 0.95])
    frames = []
    for k in range(16):
        tau = k / 30.0
        p = np.array([2.0, 0.02, 0.5]) + v0 * tau + np.array([0, 0, -0.5 * G * tau * tau])
        frames.append(Frame(k, tau, tau + 0.08, None, None, K, T, truth_p_C_m=p))
    out = {}
    for method in ("min-distance", "gmm"):
        est_cfg = PipelineConfig(method=method)
        timer = Timer()
        timer_est = Timer()  # the estimator alone, on the same measurements located beforehand
        for _ in range(ROUNDS):
            for r in range(repeats):
                loc = OracleLocator(SensorModel(), np.random.default_rng(r))
                est = build_estimator(est_cfg, rig)
                for f in frames:
                    with timer:
                        est.process(loc.locate(f), f.t_available_s)
                loc = OracleLocator(SensorModel(), np.random.default_rng(r))
                ms = [(loc.locate(f), f.t_available_s) for f in frames]
                est = build_estimator(est_cfg, rig)
                for m, t in ms:
                    with timer_est:
                        est.process(m, t)
            timer.end_round()
            timer_est.end_round()
        out[f"{method}: locate + estimator"] = timer.medians(1e3)
        out[f"{method}: estimator only"] = timer_est.medians(1e3)
    return out


def measure(repeats: int) -> dict[str, float]:
    """Every figure as {name: median CPU µs (ms for corrupt_depth)} (for ``--json``)."""
    out: dict[str, float] = {}
    for k, (_, c, _) in bench_updates(repeats).items():
        out[f"update {k}"] = c
    for k, (_, c, _) in bench_selection(repeats).items():
        out[f"select {k}"] = c
    for k, (_, c, _) in bench_frame_path(repeats).items():
        out[f"frame {k}"] = c
    return out


def compare(srcs: list[str], rounds: int, repeats: int) -> None:
    runs = interleaved(__file__, srcs, ["--repeats", str(repeats)], rounds)
    keys = list(runs[srcs[0]][0])
    print(f"CPU: {cpu_name()}; {rounds} interleaved rounds per tree, median thread-CPU per call\n")
    print(table(runs, [(f"{k} [µs]", k, ".1f") for k in keys], "median per call"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--json", action="store_true", help="one JSON object (for --compare)")
    ap.add_argument("--compare", nargs="+", metavar="SRC")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    if args.compare:
        compare(args.compare, args.rounds, args.repeats)
        return
    if args.json:
        print(json.dumps(measure(args.repeats)))
        return
    print(f"load average: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    a, b = np.ones(3), np.ones(3)
    ref = Timer()
    for _ in range(20000):
        with ref:
            np.add(a, b)
    w, c, _ = ref.medians(1e3)
    print(
        f"reference: one tiny numpy call (np.add on two 3-vectors) {w:.2f} µs wall, {c:.2f} µs CPU"
    )
    print("median per call                               wall        CPU  best-round CPU  target")
    print("predictor update (sensor-model throws, gating on)")
    for k, (w, c, b) in bench_updates(args.repeats).items():
        print(f"  {k:<30} {w:8.1f} µs {c:7.1f} µs {b:9.1f} µs   ≤ 30 µs")
    print("catch-point selection")
    for k, (w, c, b) in bench_selection(args.repeats).items():
        print(f"  {k:<30} {w:8.1f} µs {c:7.1f} µs {b:9.1f} µs   ≤ 100 µs")
    print("per-frame path after the detector: oracle locate + throw start + predictor + selection")
    for k, (w, c, b) in bench_frame_path(args.repeats).items():
        print(f"  {k:<30} {w:8.1f} µs {c:7.1f} µs {b:9.1f} µs")
    w, c, b = bench_depth(args.repeats)
    print(f"  {'corrupt_depth 640×480':<30} {w:8.2f} ms {c:7.2f} ms {b:9.2f} ms   ≤ 3 ms")


if __name__ == "__main__":
    main()
