"""Evaluation of an ONNX detector (and the YOLO locator) on a dataset split.

Metrics (``quadcatch detector eval``):

* ``map50``, ``map50_95`` — COCO average precision (101-point interpolated precision–recall
  area) at IoU 0.5 and averaged over IoU 0.50:0.05:0.95, from detections at a 0.001 confidence
  floor (as ultralytics' validator). It is pycocotools' ``COCOeval`` number, kept here to run
  without it and on per-image arrays (:mod:`quadcatch.detector_tools.metrics`):
  ``tests/detector_tools/test_evaluate.py`` checks it equal to 1e-12 at every IoU threshold on
  synthetic splits (ties, duplicates, ignored objects), the same greedy matching and envelope;
  ultralytics' own mAP integrates the interpolated curve with ``np.trapz`` instead and reads a
  little differently.
* ``map50_large`` — AP@50 counting only objects at least ``large_px`` (12 px) in the model's
  input (size = √(w·h) of the labelled box times the letterbox scale). Smaller objects are
  *ignored* as COCO's area ranges do: a detection matching one is neither true nor false (COCO's
  area range [large_px², ∞), tested against pycocotools as well).
* ``map50_large_ci95`` — its 95 % percentile-bootstrap interval (1000 resamples of the split's
  images, :mod:`quadcatch.detector_tools.metrics`): with a few dozen objects one miss moves the
  figure by ≈ 0.02–0.03.
* ``top_iou70_large`` — share of the objects at least ``large_px`` in the model input whose most
  confident box at the operating threshold (what the locator takes without a prediction) has
  IoU ≥ 0.7 with the label (issue 6's per-frame criterion, over a whole split);
* ``recall_by_range`` — share of labelled objects detected (IoU ≥ 0.5) at the operating
  confidence threshold, per camera-to-object distance bin; ``recall_by_range_crop`` the same with
  the detector's crop mode centred on the object's projected true centre, the window grown for a
  large box as the locator grows it (what the locator does once it predicts the object).
* ``loc_err_median_m`` — median |p_located − p_true| of the YOLO locator on the labelled frames
  (depth from the stored true depth, through the sensor model only with ``sensor_noise``);
  ``loc_err_median_1_2p5_m`` restricted to objects 1–2.5 m away, ``loc_err_by_range_m`` per bin.
* ``latency_ms_median`` — median wall time of one whole-frame detection (letterbox + ONNX
  Runtime + decode + NMS); ``locate_ms_median`` of one whole locate (detection + depth + pose),
  without a prediction (a whole-frame search). Both timed in a pass of their own, one frame
  after another from disk: the per-frame cost of the shipped configuration over a throw, where
  most frames are crops, is ``benchmarks/bench_detector.py``'s.
* ``false_positive_rate_empty`` — share of empty frames with any detection at the operating
  threshold.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

from quadcatch.config import require
from quadcatch.detector_tools.labels import DEPTH_SCALE_M, parse_yolo_labels, read_meta
from quadcatch.detector_tools.metrics import average_precision, average_precision_ci
from quadcatch.errors import InputError
from quadcatch.perception.camera import CameraPose, Intrinsics, project
from quadcatch.perception.detector import (
    SHIPPED_CROP_HW,
    DetectorConfig,
    OnnxYoloDetector,
    box_iou,
    letterbox,
    shipped_model_path,
)

RANGE_BINS_M: Final[tuple[float, ...]] = (0.0, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0)
LARGE_PX: Final[float] = 12.0
IOU_THRESHOLDS: Final[np.ndarray] = np.linspace(0.5, 0.95, 10)


@dataclass(frozen=True)
class EvalConfig:
    """Settings of :func:`evaluate`.

    Attributes:
        split: dataset split evaluated.
        input_hw: model input (height, width) for a dynamic model; ``None`` → the shipped one.
        crop_hw: crop window of ``recall_by_range_crop`` for a dynamic model (default the
            shipped one); a model with a fixed input crops at that input.
        conf_threshold: operating threshold (recall, false positives, location); ``None`` →
            :class:`DetectorConfig`'s default.
        sensor_noise: corrupt the stored true depth with the sensor model before locating.
        seed: seed of the sensor noise.
        threads: ONNX Runtime intra-op threads.
        large_px: size in the model input from which an object counts for ``map50_large`` [px].
    """

    split: str = "test"
    input_hw: tuple[int, int] | None = None
    crop_hw: tuple[int, int] | None = SHIPPED_CROP_HW
    conf_threshold: float | None = None
    sensor_noise: bool = False
    seed: int = 0
    threads: int = 2
    large_px: float = LARGE_PX

    def __post_init__(self) -> None:
        require(self.threads >= 1, f"threads must be ≥ 1, got {self.threads}")
        require(self.large_px > 0, f"large_px must be > 0, got {self.large_px}")


def _range_bin(d: float) -> str | None:
    for lo, hi in itertools.pairwise(RANGE_BINS_M):
        if lo <= d < hi:
            return f"{lo:.1f}-{hi:.1f}"
    return None


def _load_frame(data_dir: Path, rec: dict[str, Any]) -> tuple[np.ndarray, np.ndarray | None]:
    import imageio.v3 as iio

    rgb = np.asarray(iio.imread(data_dir / rec["image"]))[..., :3]
    depth = None
    if rec.get("depth"):
        depth = np.asarray(iio.imread(data_dir / rec["depth"])).astype(np.float32) * DEPTH_SCALE_M
    return rgb, depth


@dataclass(frozen=True)
class LabelledDetections:
    """One stored frame, its labels and a detector's whole-frame boxes (frame pixels).

    Attributes:
        rgb: (H, W, 3) uint8 frame.
        depth: (H, W) depth [m] where the split stores it (test), else ``None``.
        gt_xyxy: (M, 4) labelled boxes.
        scale: the letterbox scale from the frame to the model input.
        sizes_px: (M,) √(w·h) of each label in the model input [px].
        xyxy: (N, 4) detected boxes, most confident first.
        conf: (N,) their confidences.
    """

    rgb: np.ndarray
    depth: np.ndarray | None
    gt_xyxy: np.ndarray
    scale: float
    sizes_px: np.ndarray
    xyxy: np.ndarray
    conf: np.ndarray


def detect_labelled(
    det: OnnxYoloDetector, data_dir: Path, rec: dict[str, Any]
) -> LabelledDetections:
    """Load the frame of a meta record with its labels and run ``det`` on the whole frame."""
    rgb, depth = _load_frame(data_dir, rec)
    h, w = rgb.shape[:2]
    label_path = data_dir / rec["image"].replace("images/", "labels/", 1)
    gt = parse_yolo_labels(label_path.with_suffix(".txt").read_text(), w, h, str(label_path))
    _, lb = letterbox(rgb, det.input_hw)
    dets = det.detect(rgb)
    return LabelledDetections(
        rgb=rgb,
        depth=depth,
        gt_xyxy=gt,
        scale=lb.scale,
        sizes_px=np.sqrt(np.prod(gt[:, 2:] - gt[:, :2], axis=1)) * lb.scale,
        xyxy=np.array([d.xyxy for d in dets], dtype=float).reshape(-1, 4),
        conf=np.array([d.confidence for d in dets], dtype=float),
    )


@dataclass
class _Tally:
    """What the detection pass over a split collects for the metrics."""

    per_image: list[Any]
    per_image_large: list[Any]
    hits: dict[str, list[bool]]
    hits_crop: dict[str, list[bool]]
    loc_err: dict[str, list[float]]
    loc_all: list[tuple[float, float]]
    reasons: dict[str, int]
    top_iou: list[float]
    located: list[Any]
    n_empty: int
    n_empty_fp: int


def _detection_pass(
    records: list[dict[str, Any]],
    data: Path,
    cfg: EvalConfig,
    det_all: OnnxYoloDetector,
    det_op: OnnxYoloDetector,
    locator: Any,
    sensor: Any,
    rng: np.random.Generator,
) -> _Tally:
    """Every labelled image through the detector (all boxes, for mAP; the operating detector, for
    recall by range, on the whole frame and on the crop around the true pixel) and, where the
    image has depth, through the locator (its error against the truth)."""
    from quadcatch.perception.frame import Frame
    from quadcatch.perception.locate import crop_scale_for

    per_image = []
    per_image_large = []
    hits: dict[str, list[bool]] = {}
    hits_crop: dict[str, list[bool]] = {}
    loc_err: dict[str, list[float]] = {}
    loc_all: list[tuple[float, float]] = []
    reasons: dict[str, int] = {}
    top_iou: list[float] = []
    located: list[Frame] = []
    n_empty = n_empty_fp = 0
    for rec in records:
        fr = detect_labelled(det_all, data, rec)
        rgb, depth, gt, sizes = fr.rgb, fr.depth, fr.gt_xyxy, fr.sizes_px
        dxy, dcf = fr.xyxy, fr.conf
        per_image.append((dxy, dcf, gt, np.zeros(len(gt), dtype=bool)))
        per_image_large.append((dxy * fr.scale, dcf, gt * fr.scale, sizes < cfg.large_px))
        ops = det_op.detect(rgb)
        if len(gt) == 0:
            n_empty += 1
            n_empty_fp += int(bool(ops))
            continue
        dist = rec.get("distance_m")
        key = _range_bin(float(dist)) if dist is not None else None
        oxy = np.array([d.xyxy for d in ops]).reshape(-1, 4)
        hit = bool(len(ops) and box_iou(gt[:1], oxy).max() >= 0.5)
        if sizes[0] >= cfg.large_px:  # what the locator takes without a prediction: the top box
            top_iou.append(float(box_iou(gt[:1], oxy[:1])[0, 0]) if len(ops) else 0.0)
        if key is not None:
            hits.setdefault(key, []).append(hit)
        K = Intrinsics(**rec["intrinsics"])
        T = np.asarray(rec["T_C_cam"], dtype=float)
        p_true = np.asarray(rec["p_C_m"], dtype=float)
        p_cam = CameraPose.from_T(T).to_cam(p_true)
        if p_cam[2] > 0 and key is not None:
            u, v = project(K, p_cam)
            gt_side = float(max(gt[0, 2] - gt[0, 0], gt[0, 3] - gt[0, 1]))
            scale = crop_scale_for(gt_side, det_op.crop_hw, locator.cfg.crop_max_fill)
            crop = det_op.detect(rgb, roi_center_uv=(u + 0.5, v + 0.5), roi_scale=scale)
            cxy = np.array([d.xyxy for d in crop]).reshape(-1, 4)
            hits_crop.setdefault(key, []).append(
                bool(len(crop) and box_iou(gt[:1], cxy).max() >= 0.5)
            )
        if depth is None:
            continue
        if cfg.sensor_noise:
            depth = sensor.corrupt_depth(depth, K, rng)
        frame = Frame(
            index=0,
            t_capture_s=0.0,
            t_available_s=0.0,
            rgb=rgb,
            depth_m=depth,
            intrinsics=K,
            T_C_cam=T,
            truth_p_C_m=p_true,
        )
        located.append(frame)
        locator.reset()
        m = locator.locate(frame)
        if not m.ok or m.p_C_m is None:
            reasons[m.reason or "?"] = reasons.get(m.reason or "?", 0) + 1
            continue
        err = float(np.linalg.norm(m.p_C_m - p_true))
        loc_all.append((float(dist) if dist is not None else float("nan"), err))
        if key is not None:
            loc_err.setdefault(key, []).append(err)

    return _Tally(
        per_image, per_image_large, hits, hits_crop, loc_err, loc_all, reasons, top_iou,
        located, n_empty, n_empty_fp,
    )  # fmt: skip


def evaluate(
    data_dir: str | Path, model_path: str | Path | None = None, cfg: EvalConfig | None = None
) -> dict[str, Any]:
    """Evaluate ``model_path`` (default: the shipped model) on a dataset split.

    Returns:
        the metrics of the module docstring plus counts and the configuration used.

    Raises:
        InputError: the dataset or model is missing, or the split has no images.
    """
    from quadcatch.perception.locate import YoloLocator
    from quadcatch.perception.sensor_model import SensorConfig, SensorModel

    cfg = cfg if cfg is not None else EvalConfig()
    data = Path(data_dir)
    records = read_meta(data, cfg.split)
    if not records:
        raise InputError(f"split {cfg.split!r} of {data} has no images")
    model = Path(model_path) if model_path is not None else shipped_model_path()
    base = DetectorConfig(intra_op_threads=cfg.threads, input_hw=cfg.input_hw)
    op_conf = cfg.conf_threshold if cfg.conf_threshold is not None else base.conf_threshold
    det_all = OnnxYoloDetector(model, _replace(base, conf_threshold=0.001, max_detections=100))
    # a fixed-input model crops at its input; a dynamic one at the configured window
    crop_hw = cfg.crop_hw if det_all.dynamic else None
    det_op = OnnxYoloDetector(model, _replace(base, conf_threshold=op_conf, crop_hw=crop_hw))
    sensor = SensorModel(SensorConfig(enabled=cfg.sensor_noise))
    locator = YoloLocator(det_op, sensor)
    rng = np.random.default_rng(cfg.seed)

    tally = _detection_pass(records, data, cfg, det_all, det_op, locator, sensor, rng)
    per_image, per_image_large, hits = tally.per_image, tally.per_image_large, tally.hits
    hits_crop, loc_err, loc_all = tally.hits_crop, tally.loc_err, tally.loc_all
    reasons, top_iou, located = tally.reasons, tally.top_iou, tally.located
    n_empty, n_empty_fp = tally.n_empty, tally.n_empty_fp
    latencies: list[float] = []
    locate_ms: list[float] = []

    # Timed apart, the operating detector alone: two ONNX Runtime sessions whose runs alternate
    # slow each other down (a 352×448 whole frame: 42 ms against 28 ms alone, here).
    for rec in records:
        rgb = _load_frame(data, rec)[0]
        t0 = time.perf_counter()
        det_op.detect(rgb)
        latencies.append(1000.0 * (time.perf_counter() - t0))
    for frame in located:
        locator.reset()
        t0 = time.perf_counter()
        locator.locate(frame)
        locate_ms.append(1000.0 * (time.perf_counter() - t0))
    map50 = average_precision(per_image, 0.5)
    map50_95 = float(np.mean([average_precision(per_image, t) for t in IOU_THRESHOLDS]))
    map50_large = average_precision(per_image_large, 0.5, min_det_size_px=cfg.large_px)
    large_ci = average_precision_ci(
        per_image_large, 0.5, min_det_size_px=cfg.large_px, seed=cfg.seed
    )
    errs = np.array([e for _, e in loc_all])
    mid = np.array([e for d, e in loc_all if 1.0 <= d <= 2.5])
    n_labelled = sum(len(p[2]) for p in per_image)
    n_large = sum(int((~p[3]).sum()) for p in per_image_large)
    return {
        "model": str(model),
        "data": str(data),
        "split": cfg.split,
        "input_hw": list(det_op.input_hw),
        "conf_threshold": op_conf,
        "sensor_noise": cfg.sensor_noise,
        "n_images": len(records),
        "n_objects": n_labelled,
        "n_objects_large": n_large,
        "n_empty": n_empty,
        "map50": _num(map50),
        "map50_95": _num(map50_95),
        "map50_large": _num(map50_large),
        "map50_large_ci95": [_num(large_ci[0]), _num(large_ci[1])],
        "top_iou70_large": (float(np.mean(np.asarray(top_iou) >= 0.7)) if top_iou else None),
        "n_top_iou_large": len(top_iou),
        "recall_by_range": _rates(hits),
        "recall_by_range_crop": _rates(hits_crop),
        "n_by_range": {k: len(v) for k, v in sorted(hits.items())},
        "loc_err_median_m": _num(float(np.median(errs))) if errs.size else None,
        "loc_err_median_1_2p5_m": _num(float(np.median(mid))) if mid.size else None,
        "loc_err_p90_m": _num(float(np.percentile(errs, 90))) if errs.size else None,
        "loc_err_by_range_m": {k: float(np.median(v)) for k, v in sorted(loc_err.items())},
        "n_located": int(errs.size),
        "locate_rejections": reasons,
        "false_positive_rate_empty": (n_empty_fp / n_empty) if n_empty else None,
        "latency_ms_median": float(np.median(latencies)),
        "locate_ms_median": float(np.median(locate_ms)) if locate_ms else None,
    }


def _num(x: float) -> float | None:
    return None if not math.isfinite(x) else float(x)


def _rates(d: dict[str, list[bool]]) -> dict[str, float]:
    return {k: float(np.mean(v)) for k, v in sorted(d.items())}


def _replace(cfg: DetectorConfig, **kw: Any) -> DetectorConfig:
    import dataclasses

    return dataclasses.replace(cfg, **kw)


def format_report(res: dict[str, Any]) -> str:
    """Human-readable summary of :func:`evaluate`'s result."""

    def f(x: Any, nd: int = 3) -> str:
        return "—" if x is None else f"{x:.{nd}f}"

    def d(m: dict[str, float], nd: int = 2) -> str:
        return ", ".join(f"{k} m {v:.{nd}f}" for k, v in m.items()) or "—"

    ci = res.get("map50_large_ci95") or [None, None]
    lines = [
        f"{res['model']} on {res['data']} [{res['split']}], input {res['input_hw']}, "
        f"conf ≥ {res['conf_threshold']}",
        f"  images {res['n_images']} (objects {res['n_objects']}, ≥ 12 px "
        f"{res['n_objects_large']}, empty {res['n_empty']})",
        f"  mAP@50 {f(res['map50'])}  mAP@50-95 {f(res['map50_95'])}  mAP@50 (≥ 12 px) "
        f"{f(res['map50_large'])} (95 % CI {f(ci[0])}–{f(ci[1])})",
        f"  top box IoU ≥ 0.7 (objects ≥ 12 px, whole frame) {f(res['top_iou70_large'])} of "
        f"{res['n_top_iou_large']}",
        f"  recall by range   {d(res['recall_by_range'])}",
        f"  recall, crop mode {d(res['recall_by_range_crop'])}",
        f"  location error median {f(res['loc_err_median_m'])} m (1–2.5 m: "
        f"{f(res['loc_err_median_1_2p5_m'])} m), by range {d(res['loc_err_by_range_m'], 3)}",
        f"  rejections {res['locate_rejections']}, false positives on empty frames "
        f"{f(res['false_positive_rate_empty'], 2)}",
        f"  latency: detect {f(res['latency_ms_median'], 1)} ms, locate "
        f"{f(res['locate_ms_median'], 1)} ms (medians)",
    ]
    return "\n".join(lines)
