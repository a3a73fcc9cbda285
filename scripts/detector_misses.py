"""Where a detector loses mAP@50 (≥ 12 px): its weakest true and strongest false positives.

    .venv/bin/python scripts/detector_misses.py DATA [--split test] MODEL.onnx [MODEL.onnx ...]

For each model, on the split's frames (whole frame, confidence floor 0.001, as ``map50_large``
of ``quadcatch detector eval``): ``map50_large``; the labelled objects ≥ 12 px in the model input
sorted by the confidence of their best detection with IoU ≥ 0.5 (0 = missed), with their size in
the model input and distance; and the detections ≥ 12 px matching no label, by confidence. A
false positive ranked above a true positive costs precision, a true positive below the
operating threshold (0.25) costs recall.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from quadcatch.detector_tools.evaluate import LARGE_PX, detect_labelled
from quadcatch.detector_tools.labels import read_meta
from quadcatch.detector_tools.metrics import average_precision
from quadcatch.perception.detector import DetectorConfig, OnnxYoloDetector, box_iou


def misses(data: Path, split: str, model: str, n: int) -> dict[str, object]:
    det = OnnxYoloDetector(model, DetectorConfig(conf_threshold=0.001, max_detections=100))
    per_image, positives, false_pos = [], [], []
    for rec in read_meta(data, split):
        fr = detect_labelled(det, data, rec)
        gt, sizes, dxy, dcf = fr.gt_xyxy, fr.sizes_px, fr.xyxy, fr.conf
        per_image.append((dxy * fr.scale, dcf, gt * fr.scale, sizes < LARGE_PX))
        iou = box_iou(gt, dxy) if len(gt) and len(dxy) else np.zeros((len(gt), len(dxy)))
        for g, size in enumerate(sizes):
            if size >= LARGE_PX:
                hit = iou[g] >= 0.5
                best = float(dcf[hit].max()) if hit.any() else 0.0
                dist = rec.get("distance_m")
                positives.append(
                    {"image": rec["image"], "size_px": round(float(size), 1),
                     "confidence": round(best, 3),
                     "distance_m": None if dist is None else round(float(dist), 2)}
                )  # fmt: skip
        dsz = np.sqrt(np.prod(dxy[:, 2:] - dxy[:, :2], axis=1)) * fr.scale
        for j in range(len(dxy)):
            if dsz[j] >= LARGE_PX and not (iou[:, j] >= 0.5).any():
                false_pos.append(
                    {"image": rec["image"], "size_px": round(float(dsz[j]), 1),
                     "confidence": round(float(dcf[j]), 3)}
                )  # fmt: skip
    positives.sort(key=lambda r: r["confidence"])
    false_pos.sort(key=lambda r: -r["confidence"])
    return {
        "model": model,
        "map50_large": average_precision(per_image, 0.5, min_det_size_px=LARGE_PX),
        "n_objects_large": len(positives),
        "weakest_true_positives": positives[:n],
        "strongest_false_positives": false_pos[:n],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("data", type=Path, help="a dataset folder (quadcatch dataset make)")
    ap.add_argument("models", nargs="+", help="ONNX models")
    ap.add_argument("--split", default="test", choices=("train", "val", "test"))
    ap.add_argument("-n", type=int, default=8, help="rows of each list (default %(default)s)")
    ap.add_argument("--json", action="store_true", help="one JSON object per model")
    args = ap.parse_args()
    for model in args.models:
        r = misses(args.data, args.split, model, args.n)
        if args.json:
            print(json.dumps(r))
            continue
        print(f"{model}: mAP@50 (≥ 12 px) {r['map50_large']:.3f} of {r['n_objects_large']}")
        print("  weakest true positives (confidence of the best IoU ≥ 0.5 box; 0 = missed):")
        for p in r["weakest_true_positives"]:  # type: ignore[attr-defined]
            dist = f"{p['distance_m']} m"
            print(f"    {p['image']}  {p['confidence']:.3f}  {p['size_px']} px  {dist}")
        print("  strongest false positives:")
        for p in r["strongest_false_positives"]:  # type: ignore[attr-defined]
            print(f"    {p['image']}  {p['confidence']:.3f}  {p['size_px']} px")
    return 0


if __name__ == "__main__":
    sys.exit(main())
