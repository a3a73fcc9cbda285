"""The whole-frame letterbox (bilinear resize + grey padding) with OpenCV against the numpy code it
replaced (issue 22), in the same run, and what that does to one whole-frame detection.

Renders one held-out frame (object D, 640×480) with the dataset renderer, then prints per
whole-frame input size of benchmarks/bench_detector.py the median time [ms] of the letterbox
with the numpy reference (tests/numpy_resize_reference.py) and with the detector's OpenCV path,
and the median time of the shipped detector's whole-frame ``detect`` with each letterbox.

    .venv/bin/python benchmarks/bench_resize.py [--reps 50] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import cv2
import numpy as np
from bench_detector import CONFIGS, cpu_model

from numpy_resize_reference import letterbox_numpy
from quadcatch.detector_tools.appearance import TEST_BACKGROUNDS
from quadcatch.detector_tools.render import RenderConfig, ThrowScene
from quadcatch.perception import detector as detector_module
from quadcatch.perception.detector import SHIPPED_INPUT_HW, DetectorConfig, letterbox


def median_ms(f: Callable[[], object], reps: int) -> float:
    f()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        ts.append(1000.0 * (time.perf_counter() - t0))
    return float(np.median(ts))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=50)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    scene = ThrowScene(RenderConfig(), np.random.default_rng(7), "D", TEST_BACKGROUNDS[0])
    rgb = scene.render(0.5 * scene.flight_s).rgb
    scene.close()
    res: dict[str, dict[str, float]] = {}
    for hw in sorted({c[1] for c in CONFIGS.values()}):
        res[f"{hw[0]}x{hw[1]}"] = {
            "numpy_ms": median_ms(lambda hw=hw: letterbox_numpy(rgb, hw), args.reps),
            "opencv_ms": median_ms(lambda hw=hw: letterbox(rgb, hw), args.reps),
        }
    det = detector_module.load_shipped_detector(DetectorConfig(input_hw=SHIPPED_INPUT_HW))
    detect = {"opencv_ms": median_ms(lambda: det.detect(rgb), args.reps)}
    detector_module.letterbox = letterbox_numpy  # type: ignore[assignment]
    detect["numpy_ms"] = median_ms(lambda: det.detect(rgb), args.reps)
    meta = {
        "cpu": cpu_model(),
        "load_average_1min": os.getloadavg()[0],
        "opencv": cv2.__version__,
        "opencv_threads": cv2.getNumThreads(),
        "frame_hw": list(rgb.shape[:2]),
    }
    if args.json:
        print(json.dumps({**meta, "letterbox": res, "detect_352x448": detect}))
        return 0
    print(f"CPU {meta['cpu']}; OpenCV {meta['opencv']} ({meta['opencv_threads']} threads); "
          f"load average {meta['load_average_1min']:.1f}; frame 640x480")  # fmt: skip
    print(f"{'letterbox to':14s} {'numpy ms':>9s} {'OpenCV ms':>10s}")
    for name, r in res.items():
        print(f"{name:14s} {r['numpy_ms']:9.2f} {r['opencv_ms']:10.2f}")
    print(f"whole-frame detect, shipped int8 model at 352x448 [ms]: numpy letterbox "
          f"{detect['numpy_ms']:.1f}, OpenCV letterbox {detect['opencv_ms']:.1f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
