"""The YOLO per-frame path — detect + locate + estimator (throw start, predict, select) — in
thread CPU time per frame, split by how the detector searched the frame.

Run: ``.venv/bin/python benchmarks/bench_frame_path.py`` — three whole YOLO episodes of object B
(GMM, centre aim, the campaign's throw seeds 2024/0–2; ``ORT_NUM_THREADS`` = 1) with
the locator and the estimator timed around their calls. With one ONNX Runtime thread the
inference runs on the calling thread, so its thread CPU time is all the work of a frame, and the
other programs on a shared machine do not enter it (the wall clock counts their time too).
Modes: ``crop`` (the window around the predicted pixel), ``motion`` (the regions that moved),
``whole`` (the letterboxed whole frame), ``still`` (nothing moved: no inference).
``--compare /tmp/perf-base .`` runs it on each tree, interleaved (benchmarks/_compare.py).
The default object is a tuning object (B): a speed benchmark needs no held-out data.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _compare import bench_main

MODES = ("crop", "motion", "whole")


def inference_ms(hw: tuple[int, int], n: int = 30) -> float:
    """The shipped detector's ONNX Runtime call alone on one ``hw`` input (thread CPU, median)."""
    import numpy as np

    from quadcatch.perception.detector import OnnxYoloDetector, shipped_model_path

    det = OnnxYoloDetector(shipped_model_path())
    x = {det.session.get_inputs()[0].name: np.full((1, 3, *hw), 0.5, dtype=np.float32)}
    det.session.run(None, x)
    ts = []
    for _ in range(n):
        t0 = time.thread_time()
        det.session.run(None, x)
        ts.append(time.thread_time() - t0)
    return 1e3 * statistics.median(ts)


def timed_frames(
    episodes: int, object_name: str, clock: Callable[[], float] = time.thread_time
) -> tuple[list[tuple[str, float]], list[float]]:
    """Run ``episodes`` YOLO episodes (GMM, centre aim, throw seeds 2024/i) with the locator and
    the estimator timed by ``clock`` around each call: (search mode, detect + locate [s]) per
    located frame and the estimator's [s] per processed measurement, in order (one of each per
    frame). ``bench_campaign.py --part latency`` times the same calls on the wall clock."""
    from quadcatch.experiments.campaign import throw_seed
    from quadcatch.sim.episode import EpisodeConfig, TickObserver, run_episode

    frames: list[tuple[str, float]] = []
    est: list[float] = []

    class Instrument(TickObserver):
        def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
            loc = pipeline.locator
            inner_locate, inner_detect = loc.locate, loc.detect
            mode: list[str] = ["still"]

            def detect(frame: Any) -> Any:
                out = inner_detect(frame)
                mode[0] = out[2]
                return out

            def locate(frame: Any) -> Any:
                mode[0] = "still"
                t0 = clock()
                m = inner_locate(frame)
                frames.append((mode[0], clock() - t0))
                return m

            inner_process = pipeline.estimator.process

            def process(m: Any, t: float) -> Any:
                t0 = clock()
                out = inner_process(m, t)
                est.append(clock() - t0)
                return out

            loc.detect, loc.locate = detect, locate
            pipeline.estimator.process = process

    cfg = EpisodeConfig(method="gmm", aim="center", object_name=object_name, perception="yolo")
    for i in range(episodes):
        run_episode(cfg, throw_seed(2024, i), observer=Instrument())
    return frames, est


def measure(episodes: int = 3, object_name: str = "B") -> dict[str, float]:
    frames, est = timed_frames(episodes, object_name)
    n = min(len(frames), len(est))
    total = [frames[i][1] + est[i] for i in range(n)]
    out = {
        "frames": float(n),
        "frame_ms": 1e3 * statistics.median(total),
        "frame_mean_ms": 1e3 * statistics.fmean(total),
        "estimator_ms": 1e3 * statistics.median(est),
    }
    for mode in MODES:
        cpu = [c for m, c in frames if m == mode]
        out[f"{mode}_share"] = len(cpu) / max(len(frames), 1)
        out[f"{mode}_ms"] = 1e3 * statistics.median(cpu) if cpu else float("nan")
    out["infer_crop_ms"] = inference_ms((128, 160))  # the crop window's input
    out["infer_whole_ms"] = inference_ms((352, 448))  # the letterboxed whole frame
    return out


ROWS = [
    ("frames timed", "frames", ".0f"),
    ("per frame, detect + locate + estimator, median [ms]", "frame_ms", ".2f"),
    ("per frame, mean [ms]", "frame_mean_ms", ".2f"),
    ("estimator alone, median [ms]", "estimator_ms", ".3f"),
    *[(f"{m}: share of frames", f"{m}_share", ".2f") for m in MODES],
    *[(f"{m}: detect + locate, median [ms]", f"{m}_ms", ".2f") for m in MODES],
    ("ONNX Runtime alone, 128×160 crop input [ms]", "infer_crop_ms", ".2f"),
    ("ONNX Runtime alone, 352×448 whole-frame input [ms]", "infer_whole_ms", ".2f"),
]


def main() -> None:
    os.environ.setdefault("ORT_NUM_THREADS", "1")  # here, not at import (bench_campaign imports)
    bench_main(__file__, __doc__, measure, ROWS, width=52)


if __name__ == "__main__":
    main()
