"""``quadcatch detect IMAGE`` — run the detector (default: the shipped model) on one image."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.cli import _args
from quadcatch.cli._common import print_json
from quadcatch.cli._options import add_option
from quadcatch.errors import InputError


def register(sub: Any) -> None:
    p = sub.add_parser(
        "detect",
        help="detect the thrown box in one RGB image",
        description="Run the YOLOv8 ONNX detector on one image (PNG/JPEG) and print the boxes "
        "(pixels, x1 y1 x2 y2) with their confidences, best first.",
    )
    p.add_argument("image", help="RGB image file")
    add_option(p, "--model", default=None, help="ONNX model (default: the shipped one)")
    p.add_argument(
        "--conf",
        type=_args.real(0.0, 1.0),
        default=0.25,
        help="confidence threshold in 0 … 1 (default 0.25)",
    )
    add_option(
        p,
        "--threads",
        default=2,
        help=f"ONNX Runtime threads (default 2; at most {_args.MAX_THREADS})",
    )
    add_option(p, "--json", help="print one JSON object")
    p.set_defaults(func=handle)


def handle(args: argparse.Namespace) -> int:
    import imageio.v3 as iio

    from quadcatch.perception.detector import DetectorConfig, OnnxYoloDetector, shipped_model_path

    path = _args.input_file(args.image, option="image", what="image")
    assert path is not None
    try:
        img = np.asarray(iio.imread(path))
    except Exception as exc:  # imageio raises format-specific errors
        raise InputError(f"{path} is not a readable image: {exc}") from exc
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    if img.ndim == 3 and img.shape[2] == 4:
        img = img[..., :3]
    if img.dtype != np.uint8:
        raise InputError(f"{path}: expected an 8-bit image, got {img.dtype}")
    model = Path(args.model) if args.model else shipped_model_path()
    _args.input_file(model, option="--model", what="ONNX model")
    det = OnnxYoloDetector(
        model, DetectorConfig(conf_threshold=args.conf, intra_op_threads=args.threads)
    )
    t0 = time.perf_counter()
    dets = det.detect(np.ascontiguousarray(img))
    ms = 1000.0 * (time.perf_counter() - t0)
    out = {
        "image": str(path),
        "model": str(model),
        "width": int(img.shape[1]),
        "height": int(img.shape[0]),
        "input_hw": list(det.input_hw),
        "latency_ms": ms,
        "detections": [
            {"xyxy": list(d.xyxy), "confidence": d.confidence, "center_uv": list(d.center_uv)}
            for d in dets
        ],
    }
    if args.json:
        print_json(out)
    else:
        print(f"{path}: {len(dets)} detection(s) in {ms:.1f} ms (input {det.input_hw})")
        for d in dets:
            x1, y1, x2, y2 = d.xyxy
            print(f"  box  {x1:7.1f} {y1:7.1f} {x2:7.1f} {y2:7.1f}   confidence {d.confidence:.3f}")
    return 0
