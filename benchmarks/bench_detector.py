"""Detect + locate latency per frame over whole throws, for the shipped configuration and the
alternatives weighed (issue 6 §3: small objects vs time).

Renders ``--throws`` throws of the held-out object D against held-out backgrounds with the
dataset renderer (30 fps from the start of the hand phase to just past the aim point, true depth),
then runs the YOLO locator over each throw's frames in order — so that the crop configurations
search a full-resolution window around the predicted pixel once the object has been found — and
prints per configuration: the median and mean detect + locate time per frame [ms], the share of
frames with the object visible that gave a measurement, and the median 3-D error [m].

    .venv/bin/python benchmarks/bench_detector.py [--model FILE] [--float-model FILE]
                                                 [--throws 4] [--json]

``--model`` is the shipped int8 model, ``--float-model`` the float model it was quantised from
(``quadcatch detector quantize``); configurations name which one they run.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from quadcatch.detector_tools.appearance import TEST_BACKGROUNDS
from quadcatch.detector_tools.render import RenderConfig, ThrowScene
from quadcatch.perception.detector import (
    DetectorConfig,
    OnnxYoloDetector,
    float_model_path,
    letterbox,
    shipped_model_path,
)
from quadcatch.perception.frame import Frame
from quadcatch.perception.locate import LocatorConfig, YoloLocator
from quadcatch.perception.sensor_model import SensorConfig, SensorModel

# name → (model "int8"/"float", whole-frame input HxW, crop window HxW or None = never crop,
# ONNX Runtime threads, motion search)
Config = tuple[str, tuple[int, int], tuple[int, int] | None, int, bool]
SHIPPED = "int8 full 352x448 + crop 128x160 + motion [shipped]"
CONFIGS: dict[str, Config] = {
    SHIPPED: ("int8", (352, 448), (128, 160), 2, True),
    "int8 full 256x320 + crop 128x160 + motion": ("int8", (256, 320), (128, 160), 2, True),
    "int8 full 320x416 + crop 128x160 + motion": ("int8", (320, 416), (128, 160), 2, True),
    "int8 full 384x512 + crop 128x160 + motion": ("int8", (384, 512), (128, 160), 2, True),
    "int8 full 352x448 + crop 128x160": ("int8", (352, 448), (128, 160), 2, False),
    "int8 full 256x320 + crop 128x160": ("int8", (256, 320), (128, 160), 2, False),
    "int8 full 256x320 + crop 96x128 + motion": ("int8", (256, 320), (96, 128), 2, True),
    "int8 full 256x320 + crop 160x224 + motion": ("int8", (256, 320), (160, 224), 2, True),
    "int8 full 256x320 + crop 192x256 + motion": ("int8", (256, 320), (192, 256), 2, True),
    "int8 full 256x320 + crop 192x256": ("int8", (256, 320), (192, 256), 2, False),
    "int8 full 256x320 + crop 256x320": ("int8", (256, 320), (256, 320), 2, False),
    "int8 full 256x320 (no crop)": ("int8", (256, 320), None, 2, False),
    "int8 full 480x640 (no crop)": ("int8", (480, 640), None, 2, False),
    "int8 full 352x448 + crop 128x160 + motion, 1 thread": (
        "int8",
        (352, 448),
        (128, 160),
        1,
        True,
    ),
    "float full 352x448 + crop 128x160 + motion": ("float", (352, 448), (128, 160), 2, True),
    "float full 256x320 + crop 128x160 + motion": ("float", (256, 320), (128, 160), 2, True),
    "float full 256x320 (no crop)": ("float", (256, 320), None, 2, False),
    "float full 192x256 (no crop)": ("float", (192, 256), None, 2, False),
}


def render_throws(n: int, seed: int) -> list[list[tuple[Frame, bool]]]:
    """``n`` throws as lists of (frame, object visible) at 30 fps."""
    rng = np.random.default_rng(seed)
    throws = []
    for i in range(n):
        fam = TEST_BACKGROUNDS[i % len(TEST_BACKGROUNDS)]
        scene = ThrowScene(RenderConfig(), np.random.default_rng(rng.integers(2**63)), "D", fam)
        frames = []
        times = np.arange(-scene.hand_phase_s, scene.flight_s + 0.03, 1.0 / 30.0)
        for k, t in enumerate(times):
            r = scene.render(float(t))
            frames.append(
                (
                    Frame(
                        index=k,
                        t_capture_s=float(t),
                        t_available_s=float(t) + 0.08,
                        rgb=r.rgb,
                        depth_m=r.depth_m,
                        intrinsics=r.intrinsics,
                        T_C_cam=r.T_C_cam,
                        truth_p_C_m=r.p_C_m,
                    ),
                    bool(r.mask.sum() >= 4),
                )
            )
        scene.close()
        throws.append(frames)
    return throws


def run(
    models: dict[str, Path], throws: list[list[tuple[Frame, bool]]]
) -> dict[str, dict[str, float]]:
    sensor = SensorModel(SensorConfig(enabled=False))
    out: dict[str, dict[str, float]] = {}
    for name, (kind, input_hw, crop_hw, threads, motion) in CONFIGS.items():
        det = OnnxYoloDetector(
            models[kind],
            DetectorConfig(input_hw=input_hw, crop_hw=crop_hw, intra_op_threads=threads),
        )
        lcfg = LocatorConfig(use_crop=crop_hw is not None, motion_search=motion)
        loc = YoloLocator(det, sensor, lcfg)
        f0 = throws[0][0][0]
        for _ in range(3):  # warm-up
            loc.locate(f0)
        times, errs = [], []
        n_vis = n_ok = n_crop = 0
        for frames in throws:
            loc.reset()
            for frame, visible in frames:
                t0 = time.perf_counter()
                m = loc.locate(frame)
                times.append(1000.0 * (time.perf_counter() - t0))
                n_vis += visible
                n_crop += bool(m.ok and m.extra.get("crop", 0.0))
                if m.ok and visible and m.p_C_m is not None and frame.truth_p_C_m is not None:
                    n_ok += 1
                    errs.append(float(np.linalg.norm(m.p_C_m - frame.truth_p_C_m)))
        out[name] = {
            "median_ms": float(np.median(times)),
            "mean_ms": float(np.mean(times)),
            "p90_ms": float(np.percentile(times, 90)),
            "crop_share": n_crop / len(times),
            "located_share": n_ok / max(n_vis, 1),
            "loc_err_median_m": float(np.median(errs)) if errs else float("nan"),
            "frames": float(len(times)),
        }
    return out


def letterbox_ms(frame: Frame, reps: int = 30) -> dict[str, float]:
    """Median time [ms] of the whole frame's letterbox alone, per whole-frame input of
    :data:`CONFIGS` (OpenCV's resize since issue 22; benchmarks/bench_resize.py compares it with
    the numpy code it replaced)."""
    out = {}
    for hw in sorted({c[1] for c in CONFIGS.values()}):
        letterbox(frame.rgb, hw)
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            letterbox(frame.rgb, hw)
            ts.append(1000.0 * (time.perf_counter() - t0))
        out[f"{hw[0]}x{hw[1]}"] = float(np.median(ts))
    return out


def cpu_model() -> str:
    """The CPU's model name and whether it has AVX-512 VNNI (int8 dot products): the latency
    of the int8 model depends on it (≈ 1.9× the float speed with VNNI, ≈ 1.1–1.2× without)."""
    import platform

    name, flags = platform.processor() or "unknown", ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name") and name in ("unknown", "", "x86_64"):
                    name = line.split(":", 1)[1].strip()
                elif line.startswith("flags"):
                    flags = line
                    break
    except OSError:
        pass
    return f"{name}, {'with' if 'avx512_vnni' in flags else 'without'} AVX-512 VNNI"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default=str(shipped_model_path()), help="int8 model")
    ap.add_argument("--float-model", default=str(float_model_path()), help="float model")
    ap.add_argument("--throws", type=int, default=4)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    t0 = time.perf_counter()
    throws = render_throws(args.throws, args.seed)
    print(f"rendered {sum(len(t) for t in throws)} frames in {time.perf_counter() - t0:.0f} s "
          f"(load average {os.getloadavg()[0]:.1f})", file=sys.stderr)  # fmt: skip
    res = run({"int8": Path(args.model), "float": Path(args.float_model)}, throws)
    lb = letterbox_ms(throws[0][0][0])
    if args.json:
        meta = {
            "load_average_1min": os.getloadavg()[0],
            "throws": args.throws,
            "seed": args.seed,
            "cpu": cpu_model(),
        }
        print(json.dumps({**meta, "shipped": SHIPPED, "configs": res, "letterbox_ms": lb}))
        return 0
    print(f"{'configuration':52s} {'median ms':>9s} {'mean ms':>8s} {'p90 ms':>7s} {'crop':>5s} "
          f"{'located':>8s} {'err m':>7s}")  # fmt: skip
    base = res[SHIPPED]["mean_ms"]
    for name, r in res.items():
        print(
            f"{name:52s} {r['median_ms']:9.1f} {r['mean_ms']:8.1f} {r['p90_ms']:7.1f} "
            f"{r['crop_share']:5.2f} {r['located_share']:8.2f} "
            f"{r['loc_err_median_m']:7.3f}   ×{r['mean_ms'] / base:.2f} of shipped"
        )
    print("letterbox of the whole frame alone [ms]: "
          + ", ".join(f"{k} {v:.1f}" for k, v in lb.items()))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
