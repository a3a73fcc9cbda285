"""Object detection in RGB frames: the :class:`Detector` protocol and a YOLOv8 detector that runs
an exported ONNX model with ONNX Runtime (paper Sec. III-B1: a fine-tuned YOLOv8 finds the thrown
box in every colour frame).

The inference path, numpy and OpenCV around one ``InferenceSession.run``:

1. **letterbox** — resize the frame keeping its aspect ratio so that it fits the model's input
   (``H_in × W_in``, a rectangle such as 192×320 for a 16:9 frame, not a wasteful square), pad
   the rest with grey 114 as ultralytics does;
2. the network → YOLOv8's raw head, ``(1, 4 + n_classes, N)``: per anchor the box centre, width and
   height in input pixels and the per-class scores (already sigmoid);
3. **decode** — confidence = best class score, threshold, centre/size → corners;
4. **NMS** — greedy non-maximum suppression at an IoU threshold;
5. undo the letterbox → boxes in the original frame's pixels.

A **crop** mode runs the same network on a full-resolution window of the frame around a predicted
pixel (:meth:`OnnxYoloDetector.detect` with ``roi_center_uv``): the object is then seen at the
camera's full resolution instead of the down-scaled one, which doubles its size in pixels for a
640-px frame and a 320-px input (the object at 2 m is ≈ 13 px in the frame, ≈ 6 px after
down-scaling). The locator (:mod:`quadcatch.perception.locate`) uses it once it knows where to look.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final, Protocol, runtime_checkable

import cv2
import numpy as np

from quadcatch.errors import ArtifactError, ConfigError, InputError

LETTERBOX_PAD_VALUE: Final[int] = 114  # ultralytics' grey padding
STRIDE_PX: Final[int] = 32  # YOLOv8's largest stride: input sides must be multiples of it
#: The shipped model's input (height, width): a 640×480 frame letterboxed to 448×336 (scale 0.7),
#: padded to 352 (multiples of 32) — at 256×320 (scale 0.5) the shipped network scores ≈ 0.01
#: less mAP@50 on the larger held-out sets (docs/detector.md); once the object is found (or where
#: the image moved), a 128×160 full-resolution window around it (the object 1.4× as large as in
#: the whole frame at an eighth of its pixels; benchmarks/bench_detector.py compares the windows).
SHIPPED_INPUT_HW: Final[tuple[int, int]] = (352, 448)
SHIPPED_CROP_HW: Final[tuple[int, int]] = (128, 160)


@dataclass(frozen=True)
class Detection:
    """One detected object.

    Attributes:
        xyxy: box corners ``(x1, y1, x2, y2)`` in the frame's pixels (continuous coordinates, the
            top-left corner of the image at 0, 0).
        confidence: detector score in [0, 1].
    """

    xyxy: tuple[float, float, float, float]
    confidence: float

    @property
    def center_uv(self) -> tuple[float, float]:
        """Box centre ``(u, v)`` [px]."""
        x1, y1, x2, y2 = self.xyxy
        return (0.5 * (x1 + x2), 0.5 * (y1 + y2))

    @property
    def size_wh(self) -> tuple[float, float]:
        """Box width and height [px]."""
        x1, y1, x2, y2 = self.xyxy
        return (x2 - x1, y2 - y1)


@runtime_checkable
class Detector(Protocol):
    """RGB frame in, boxes with confidences out (best first)."""

    def detect(self, rgb: np.ndarray) -> list[Detection]:
        """Detect objects in one ``(H, W, 3)`` uint8 RGB frame."""
        ...


class CroppingDetector(Detector, Protocol):
    """A detector that can also search a window around a pixel (``supports_crop``; the window
    ``crop_hw`` scaled by ``roi_scale``), as :class:`OnnxYoloDetector` does."""

    supports_crop: bool
    crop_hw: tuple[int, int] | None

    def detect(
        self,
        rgb: np.ndarray,
        roi_center_uv: tuple[float, float] | None = None,
        roi_scale: float = 1.0,
    ) -> list[Detection]: ...


def _default_intra_op_threads() -> int:
    value = os.environ.get("ORT_NUM_THREADS", "")
    return int(value) if value.isdigit() and int(value) >= 1 else 2


@dataclass(frozen=True)
class DetectorConfig:
    """Settings of :class:`OnnxYoloDetector`.

    Attributes:
        conf_threshold: minimum confidence kept (ultralytics' default predict threshold 0.25).
        iou_threshold: NMS IoU above which the weaker of two boxes is dropped.
        max_detections: at most this many boxes are returned, best first.
        input_hw: model input ``(height, width)`` [px] for a model exported with dynamic axes;
            ``None`` → the model's own fixed input shape, or :data:`SHIPPED_INPUT_HW` for a
            dynamic one. Both sides multiples of 32.
        crop_hw: size ``(height, width)`` [px] of the full-resolution window of crop mode;
            ``None`` → the same as the input.
        intra_op_threads: ONNX Runtime intra-op threads; default ``$ORT_NUM_THREADS`` if set
            (campaign workers set it to 1: one ONNX Runtime thread per worker), else 2.
    """

    conf_threshold: float = 0.25
    iou_threshold: float = 0.45
    max_detections: int = 10
    input_hw: tuple[int, int] | None = None
    crop_hw: tuple[int, int] | None = None
    intra_op_threads: int = field(default_factory=_default_intra_op_threads)

    def __post_init__(self) -> None:
        if not 0.0 <= self.conf_threshold <= 1.0:
            raise ConfigError(f"conf_threshold must be in [0, 1], got {self.conf_threshold}")
        if not 0.0 < self.iou_threshold <= 1.0:
            raise ConfigError(f"iou_threshold must be in (0, 1], got {self.iou_threshold}")
        if self.max_detections < 1:
            raise ConfigError(f"max_detections must be ≥ 1, got {self.max_detections}")
        if self.intra_op_threads < 1:
            raise ConfigError(f"intra_op_threads must be ≥ 1, got {self.intra_op_threads}")
        for name in ("input_hw", "crop_hw"):
            hw = getattr(self, name)
            if hw is None:
                continue
            if len(hw) != 2 or any(int(s) != s or s <= 0 or s % STRIDE_PX for s in hw):
                raise ConfigError(
                    f"{name} must be (height, width) in positive multiples of {STRIDE_PX} px, "
                    f"e.g. (192, 320); got {hw!r}"
                )


@dataclass(frozen=True)
class Letterbox:
    """How a frame was mapped into the model input: ``u_in = u * scale + pad_x``."""

    scale: float
    pad_x: float
    pad_y: float

    def to_frame(self, xyxy: np.ndarray) -> np.ndarray:
        """Map ``(N, 4)`` boxes from input pixels back to frame pixels."""
        out = np.array(xyxy, dtype=np.float64, copy=True)
        out[:, [0, 2]] = (out[:, [0, 2]] - self.pad_x) / self.scale
        out[:, [1, 3]] = (out[:, [1, 3]] - self.pad_y) / self.scale
        return out


def check_rgb(rgb: object) -> np.ndarray:
    """Return ``rgb`` if it is an ``(H, W, 3)`` uint8 array, else raise :class:`InputError`."""
    if not isinstance(rgb, np.ndarray):
        raise InputError(f"expected an RGB image as a numpy array, got {type(rgb).__name__}")
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.shape[0] < 1 or rgb.shape[1] < 1:
        raise InputError(
            f"expected an RGB image of shape (H, W, 3), got shape {rgb.shape}; "
            "convert grey or RGBA images to 3 channels first"
        )
    if rgb.dtype != np.uint8:
        raise InputError(
            f"expected an RGB image of dtype uint8 (0–255), got {rgb.dtype}; "
            "scale float images with (img * 255).astype(np.uint8)"
        )
    return rgb


def resize_bilinear(img: np.ndarray, out_hw: tuple[int, int]) -> np.ndarray:
    """Bilinear resize of an ``(H, W, C)`` uint8 image, pixel centres aligned: OpenCV's
    ``cv2.resize`` with ``INTER_LINEAR`` (the same ``out_hw`` returns ``img`` itself).

    OpenCV interpolates uint8 images in fixed point (11-bit weights), so a pixel can differ by
    one grey level from an exact float interpolation; an exact 2× reduction (640×480 → 320×240)
    is the rounded mean of each 2×2 block either way (tested). It replaced a numpy
    implementation that took 19 ms per 640×480 → 448×336 frame (0.33 ms with OpenCV;
    ``benchmarks/bench_resize.py``).
    """
    h, w = img.shape[:2]
    oh, ow = out_hw
    if (oh, ow) == (h, w):
        return img
    out = cv2.resize(img, (ow, oh), interpolation=cv2.INTER_LINEAR)
    # OpenCV drops a trailing channel axis of length 1; keep the caller's (H, W, C) layout
    return out.reshape(oh, ow, *img.shape[2:])


def block_mean(img: np.ndarray, k: int) -> np.ndarray:
    """Down-scale an ``(H, W, C)`` uint8 image whose sides are multiples of ``k`` by the rounded
    mean of each ``k × k`` block (area averaging). For k = 2 this is bilinear interpolation, as
    the whole frame is reduced for the model; for k ≥ 3 bilinear interpolation would sample one
    pixel in k and alias fine textures, which costs detections of close objects (measured with
    ``quadcatch detector eval``'s crop-mode recall)."""
    h, w, c = img.shape
    if h % k or w % k:
        raise InputError(f"block_mean needs sides that are multiples of k={k}, got {h}×{w}")
    if k <= 2:  # the identity, or the 2× bilinear reduction (the same block mean)
        return resize_bilinear(img, (h // k, w // k))
    sums = img.reshape(h // k, k, w // k, k, c).sum(axis=(1, 3), dtype=np.uint32)
    result: np.ndarray = ((sums + (k * k) // 2) // (k * k)).astype(np.uint8)
    return result


def letterbox(rgb: np.ndarray, input_hw: tuple[int, int]) -> tuple[np.ndarray, Letterbox]:
    """Resize ``rgb`` keeping its aspect so that it fits ``input_hw``, centre it, pad with grey
    (:func:`resize_bilinear`, then OpenCV's ``copyMakeBorder``).

    Returns:
        the ``(H_in, W_in, 3)`` uint8 input image and the :class:`Letterbox` mapping.
    """
    h, w = rgb.shape[:2]
    ih, iw = input_hw
    scale = min(ih / h, iw / w)
    nh, nw = max(1, round(h * scale)), max(1, round(w * scale))
    resized = resize_bilinear(rgb, (nh, nw))
    top = (ih - nh) // 2
    left = (iw - nw) // 2
    pad = (LETTERBOX_PAD_VALUE,) * 3
    out = cv2.copyMakeBorder(
        resized, top, ih - nh - top, left, iw - nw - left, cv2.BORDER_CONSTANT, value=pad
    )
    # the scale actually applied per axis is nw / w and nh / h; they differ from `scale` by < 1 px
    return out, Letterbox(scale=nw / w, pad_x=float(left), pad_y=float(top))


def to_input_tensor(img: np.ndarray) -> np.ndarray:
    """An ``(H, W, 3)`` uint8 network input → the ``(1, 3, H, W)`` float32 tensor in [0, 1] that
    YOLOv8's ONNX export takes (inference and int8 calibration feed it alike)."""
    x = np.ascontiguousarray(img.transpose(2, 0, 1)[None], dtype=np.float32)
    x *= 1.0 / 255.0
    return x


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of every box in ``a (N, 4)`` with every box in ``b (M, 4)``, xyxy → ``(N, M)``."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(rb - lt, 0, None), axis=2)
    area_a = np.prod(np.clip(a[:, 2:] - a[:, :2], 0, None), axis=1)
    area_b = np.prod(np.clip(b[:, 2:] - b[:, :2], 0, None), axis=1)
    union = area_a[:, None] + area_b[None, :] - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)


def nms(boxes_xyxy: np.ndarray, scores: np.ndarray, iou_threshold: float) -> np.ndarray:
    """Greedy non-maximum suppression: indices of the kept boxes, highest score first.

    A box is dropped when its IoU with an already kept, higher-scoring box exceeds
    ``iou_threshold``; ties in score keep the earlier box.
    """
    boxes = np.asarray(boxes_xyxy, dtype=np.float64).reshape(-1, 4)
    order = np.argsort(-np.asarray(scores, dtype=np.float64), kind="stable")
    keep: list[int] = []
    while order.size:
        i = int(order[0])
        keep.append(i)
        if order.size == 1:
            break
        ious = box_iou(boxes[i : i + 1], boxes[order[1:]])[0]
        order = order[1:][ious <= iou_threshold]
    return np.asarray(keep, dtype=np.intp)


def decode_yolov8(
    raw: np.ndarray, conf_threshold: float, iou_threshold: float, max_detections: int
) -> tuple[np.ndarray, np.ndarray]:
    """Decode YOLOv8's raw ONNX head into boxes in input pixels.

    Args:
        raw: ``(1, 4 + n_classes, N)`` float array: rows ``cx, cy, w, h`` [input px] then one
            score per class (ultralytics' exported detect head, sigmoid applied).
        conf_threshold: minimum best-class score.
        iou_threshold: NMS threshold (class-agnostic: quadcatch has one class).
        max_detections: keep at most this many.

    Returns:
        ``(K, 4)`` xyxy boxes and ``(K,)`` confidences, best first.

    Raises:
        ArtifactError: the array is not a YOLOv8 detect head.
    """
    raw = np.asarray(raw)
    if raw.ndim != 3 or raw.shape[0] != 1 or raw.shape[1] < 5:
        raise ArtifactError(
            f"expected a YOLOv8 detect output of shape (1, 4 + n_classes, N), got {raw.shape}; "
            "export the model with `quadcatch detector train` (ultralytics format='onnx')"
        )
    pred = raw[0].astype(np.float64, copy=False)
    scores_all = pred[4:]
    conf = scores_all.max(axis=0)
    sel = np.flatnonzero(conf >= conf_threshold)
    if sel.size == 0:
        return np.zeros((0, 4)), np.zeros((0,))
    cx, cy, w, h = pred[0, sel], pred[1, sel], pred[2, sel], pred[3, sel]
    boxes = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)
    scores = conf[sel]
    keep = nms(boxes, scores, iou_threshold)[:max_detections]
    return boxes[keep], scores[keep]


class OnnxYoloDetector:
    """YOLOv8 detector exported to ONNX, run with ONNX Runtime on the CPU.

    Args:
        model_path: the ``.onnx`` file (the shipped one is
            :func:`shipped_model_path`).
        cfg: :class:`DetectorConfig`; ``None`` → defaults.

    Raises:
        ArtifactError: the file is missing, not an ONNX model, or not a YOLOv8 detect model.
    """

    supports_crop = True  # detect() accepts roi_center_uv (the locator's crop mode)

    def __init__(self, model_path: str | os.PathLike[str], cfg: DetectorConfig | None = None):
        import onnxruntime as ort

        self.cfg = cfg if cfg is not None else DetectorConfig()
        self.model_path = Path(model_path)
        if not self.model_path.is_file():
            raise ArtifactError(
                f"detector model {self.model_path} not found; train one with "
                "`quadcatch detector train` or use the shipped model"
            )
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = self.cfg.intra_op_threads
        opts.inter_op_num_threads = 1
        opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        try:
            self.session = ort.InferenceSession(
                str(self.model_path), sess_options=opts, providers=["CPUExecutionProvider"]
            )
        except Exception as exc:  # onnxruntime raises its own untyped errors
            raise ArtifactError(f"{self.model_path} is not a loadable ONNX model: {exc}") from exc
        inputs = self.session.get_inputs()
        if len(inputs) != 1 or len(inputs[0].shape) != 4:
            raise ArtifactError(
                f"{self.model_path}: expected one NCHW image input, got "
                f"{[(i.name, i.shape) for i in inputs]}"
            )
        self._input_name = inputs[0].name
        shape = inputs[0].shape
        fixed = all(isinstance(s, int) for s in shape[2:])
        if self.cfg.input_hw is not None:
            if fixed and tuple(shape[2:]) != tuple(self.cfg.input_hw):
                raise ConfigError(
                    f"{self.model_path} has a fixed input of {tuple(shape[2:])} px; "
                    f"input_hw={self.cfg.input_hw} needs a model exported with dynamic axes"
                )
            self.input_hw: tuple[int, int] = (int(self.cfg.input_hw[0]), int(self.cfg.input_hw[1]))
        elif fixed:
            self.input_hw = (int(shape[2]), int(shape[3]))
        else:
            self.input_hw = SHIPPED_INPUT_HW  # dynamic axes: the shipped configuration's input
        self.dynamic = not fixed
        self.crop_hw: tuple[int, int] = (
            (int(self.cfg.crop_hw[0]), int(self.cfg.crop_hw[1]))
            if self.cfg.crop_hw is not None
            else self.input_hw
        )
        if fixed and self.crop_hw != self.input_hw:
            raise ConfigError(
                f"crop_hw={self.crop_hw} differs from the fixed input {self.input_hw} of "
                f"{self.model_path}; export with dynamic axes or leave crop_hw unset"
            )

    # --- inference --------------------------------------------------------------------------
    def _run(self, img: np.ndarray) -> np.ndarray:
        out = self.session.run(None, {self._input_name: to_input_tensor(img)})[0]
        return np.asarray(out)

    def _boxes(self, img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return decode_yolov8(
            self._run(img),
            self.cfg.conf_threshold,
            self.cfg.iou_threshold,
            self.cfg.max_detections,
        )

    def detect(
        self,
        rgb: np.ndarray,
        roi_center_uv: tuple[float, float] | None = None,
        roi_scale: float = 1.0,
    ) -> list[Detection]:
        """Detect boxes in one frame.

        Args:
            rgb: ``(H, W, 3)`` uint8 RGB frame.
            roi_center_uv: when given, crop mode: run the network on a window of ``crop_hw`` ×
                ``roi_scale`` frame pixels centred (as far as the frame allows) on this pixel,
                resized to the ``crop_hw`` input, instead of on the whole down-scaled frame.
            roi_scale: the window's size in units of ``crop_hw`` (≥ 1: 1 is the full-resolution
                window; a close, large object needs a larger, down-scaled one). Rounded up to
                an integer k (the window is then down-scaled by its k×k block means,
                :func:`block_mean`) and clamped to the largest k whose window fits in the frame.

        Returns:
            detections in frame pixels, best first.

        Raises:
            InputError: ``rgb`` is not an ``(H, W, 3)`` uint8 array, or ``roi_scale`` < 1.
        """
        rgb = check_rgb(rgb)
        h, w = rgb.shape[:2]
        if roi_center_uv is not None:
            if not roi_scale >= 1.0:  # also rejects NaN
                raise InputError(f"roi_scale must be ≥ 1 (units of crop_hw), got {roi_scale}")
            ch, cw = self.crop_hw
            if h >= ch and w >= cw:
                k = max(1, min(math.ceil(roi_scale - 1e-9), h // ch, w // cw))
                wh_, ww_ = k * ch, k * cw
                u, v = roi_center_uv
                x0 = int(np.clip(round(u - ww_ / 2), 0, w - ww_))
                y0 = int(np.clip(round(v - wh_ / 2), 0, h - wh_))
                window = rgb[y0 : y0 + wh_, x0 : x0 + ww_]
                boxes, scores = self._boxes(block_mean(window, k))
                boxes = boxes * k + np.array([x0, y0, x0, y0], dtype=np.float64)
                return self._to_detections(boxes, scores, w, h)
        img, lb = letterbox(rgb, self.input_hw)
        boxes, scores = self._boxes(img)
        return self._to_detections(lb.to_frame(boxes), scores, w, h)

    @staticmethod
    def _to_detections(boxes: np.ndarray, scores: np.ndarray, w: int, h: int) -> list[Detection]:
        boxes = boxes.copy()
        boxes[:, [0, 2]] = np.clip(boxes[:, [0, 2]], 0, w)
        boxes[:, [1, 3]] = np.clip(boxes[:, [1, 3]], 0, h)
        return [
            Detection((float(b[0]), float(b[1]), float(b[2]), float(b[3])), float(s))
            for b, s in zip(boxes, scores, strict=True)
        ]


def shipped_model_path() -> Path:
    """The shipped ONNX model (int8; docs/detector-training/TRAINING.md), in
    ``quadcatch/perception/models``."""
    return Path(__file__).resolve().parent / "models" / "quadcatch_yolov8n_int8.onnx"


def require_shipped_model(alternative: str = "use --perception oracle") -> Path:
    """:func:`shipped_model_path`, checked to exist.

    Raises:
        ArtifactError: the model is missing — naming how to make it, or ``alternative``.
    """
    p = shipped_model_path()
    if not p.is_file():
        raise ArtifactError(
            f"the shipped detector {p} is missing: train and export it with `quadcatch detector "
            f"train` (see docs/detector.md), or {alternative}"
        )
    return p


def float_model_path() -> Path:
    """The float model the shipped one was quantised from (``quadcatch detector quantize``)."""
    return Path(__file__).resolve().parent / "models" / "quadcatch_yolov8n.onnx"


def load_shipped_detector(cfg: DetectorConfig | None = None) -> OnnxYoloDetector:
    """The shipped detector with its shipped configuration (docs/detector-training/TRAINING.md)."""
    if cfg is None:
        cfg = DetectorConfig(crop_hw=SHIPPED_CROP_HW)
    return OnnxYoloDetector(shipped_model_path(), cfg)
