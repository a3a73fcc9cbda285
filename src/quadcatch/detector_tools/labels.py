"""The detector dataset's labels and files: a box's label from its segmentation mask
(:func:`label_from_mask`, occlusion included), the YOLO label lines written and parsed back
(:func:`yolo_line`, :func:`parse_yolo_labels`: a malformed row is refused with its line
number), the ultralytics ``data.yaml`` and the dataset's ``meta.json``."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

from quadcatch.errors import DataError, InputError

#: the dataset's splits, in the order their generators are spawned
SPLITS: Final[tuple[str, ...]] = ("train", "val", "test")
#: the detector's one class
CLASS_NAME: Final[str] = "box"
#: the depth PNGs' unit [m]: millimetres (librealsense's depth unit)
DEPTH_SCALE_M: Final[float] = 0.001


@dataclass(frozen=True)
class Label:
    """The label decision for one rendered frame.

    Attributes:
        kind: ``"box"``, ``"empty"`` or ``"ambiguous"``.
        xyxy: visible-pixel box in frame pixels (continuous coordinates), for ``"box"``.
        n_visible_px: object pixels visible in the frame.
        visible_fraction: visible pixels / unoccluded unclipped silhouette area.
    """

    kind: str
    xyxy: tuple[float, float, float, float] | None
    n_visible_px: int
    visible_fraction: float


def label_from_mask(
    mask: np.ndarray,
    silhouette_area_px: float,
    *,
    scale: float = 1.0,
    min_visible_fraction: float = 0.3,
    min_box_px: float = 2.0,
) -> Label:
    """Decide a frame's label from the object's visible-pixel mask.

    Args:
        mask: (H, W) bool, the object's visible pixels.
        silhouette_area_px: area of the object's whole silhouette [px²] (unoccluded, unclipped).
        scale: stored image size / frame size (the box must be ``min_box_px`` after scaling).
        min_visible_fraction: below this visible share the frame is ambiguous.
        min_box_px: the box's shorter side in the stored image below which it is ambiguous.

    Returns:
        the :class:`Label`.
    """
    mask = np.asarray(mask, dtype=bool)
    n = int(mask.sum())
    if n == 0:
        return Label("empty", None, 0, 0.0)
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    xyxy = (float(cols[0]), float(rows[0]), float(cols[-1] + 1), float(rows[-1] + 1))
    frac = min(1.0, n / silhouette_area_px) if silhouette_area_px > 0 else 0.0
    short = min(xyxy[2] - xyxy[0], xyxy[3] - xyxy[1]) * scale
    if frac < min_visible_fraction or short < min_box_px:
        return Label("ambiguous", xyxy, n, frac)
    return Label("box", xyxy, n, frac)


def yolo_line(xyxy: Sequence[float], width: int, height: int) -> str:
    """One YOLO label line ``0 cx cy w h`` (normalised to the image)."""
    x1, y1, x2, y2 = (float(v) for v in xyxy)
    cx, cy = 0.5 * (x1 + x2) / width, 0.5 * (y1 + y2) / height
    return f"0 {cx:.6f} {cy:.6f} {(x2 - x1) / width:.6f} {(y2 - y1) / height:.6f}"


def parse_yolo_labels(text: str, width: int, height: int, path: str = "") -> np.ndarray:
    """YOLO label text → ``(N, 4)`` xyxy boxes in pixels.

    Raises:
        DataError: a line is not ``class cx cy w h`` with normalised numbers.
    """
    boxes = []
    for i, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            raise DataError(f"label line is not numbers: {line!r}", path=path, line=i) from None
        if len(vals) != 5 or not all(0.0 <= v <= 1.0 for v in vals[1:]):
            raise DataError(
                f"expected 'class cx cy w h' with normalised values, got {line!r}",
                path=path,
                line=i,
            )
        _, cx, cy, w, h = vals
        boxes.append(
            [
                (cx - w / 2) * width,
                (cy - h / 2) * height,
                (cx + w / 2) * width,
                (cy + h / 2) * height,
            ]
        )
    return np.asarray(boxes, dtype=float).reshape(-1, 4)


def write_data_yaml(out_dir: Path) -> Path:
    """The ultralytics dataset yaml (absolute ``path``, one class ``box``)."""
    path = out_dir / "data.yaml"
    path.write_text(
        f"path: {out_dir.resolve()}\n"
        "train: images/train\nval: images/val\ntest: images/test\n"
        f"nc: 1\nnames:\n  0: {CLASS_NAME}\n"
    )
    return path


def read_meta(data_dir: str | Path, split: str) -> list[dict[str, Any]]:
    """The per-image records of one split (``meta/<split>.jsonl``).

    Raises:
        InputError: the folder is not a dataset written by :func:`make_dataset`.
        DataError: a line is not JSON.
    """
    if split not in SPLITS:
        raise InputError(f"unknown split {split!r}; choose one of {', '.join(SPLITS)}")
    path = Path(data_dir) / "meta" / f"{split}.jsonl"
    if not path.is_file():
        raise InputError(
            f"{path} not found: {data_dir} is not a dataset made by `quadcatch dataset make`"
        )
    out = []
    for i, line in enumerate(path.read_text().splitlines(), start=1):
        if line.strip():
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError as exc:
                raise DataError(f"not JSON: {exc}", path=str(path), line=i) from None
    return out
