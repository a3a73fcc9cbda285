"""The detector's boxes in closed loop: the frames that simulated catches actually render, labelled
as the dataset labels its own, and the most confident box's IoU on them.

Issue 6's per-frame criterion (IoU ≥ 0.7 on ≥ 95 % of the frames where the object is at least
12 px in the model input) is checked on these episodes by ``tests/integration/
test_shipped_detector.py``, and ``scripts/closed_loop_boxes.py`` scores several models on the
same recorded frames. A frame counts when :func:`~quadcatch.detector_tools.labels.label_from_mask`
(with the dataset's ``min_visible_fraction``) calls it a box: a sliver of the object behind the
robot's foot is *ambiguous* in the dataset, neither taught nor scored, and is not scored here
either.

The episodes run with the shipped detector driving the robot, so another model changes what the
robot does and so which frames are rendered; scoring several models on one recording compares
them on the same frames.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np

from quadcatch.detector_tools.dataset import DatasetConfig
from quadcatch.detector_tools.evaluate import LARGE_PX
from quadcatch.detector_tools.labels import label_from_mask
from quadcatch.perception.detector import OnnxYoloDetector, box_iou, letterbox
from quadcatch.sim.episode import EpisodeConfig, TickObserver, run_episode

# (seed, object) of the closed-loop check: B, C and D in the simulator's default scene, seeds
# never used by a dataset
CLOSED_LOOP_EPISODES: Final[tuple[tuple[int, str], ...]] = (
    (9101, "D"),
    (9102, "B"),
    (9103, "D"),
    (9104, "C"),
)


@dataclass(frozen=True)
class LabelledFrame:
    """One rendered onboard frame with its truth.

    Attributes:
        rgb: (H, W, 3) uint8 image.
        mask: (H, W) bool, the object's visible pixels.
        kind: the dataset's label decision, ``"box"``, ``"empty"`` or ``"ambiguous"``.
    """

    rgb: np.ndarray
    mask: np.ndarray
    kind: str

    def truth_xyxy(self) -> np.ndarray:
        """(1, 4) tight box of the visible pixels (continuous pixel coordinates)."""
        rows, cols = np.flatnonzero(self.mask.any(axis=1)), np.flatnonzero(self.mask.any(axis=0))
        return np.array([[cols[0], rows[0], cols[-1] + 1, rows[-1] + 1]], dtype=float)


class FrameRecorder(TickObserver):
    """Episode observer that keeps every captured
    frame with its object mask and its dataset label."""

    def __init__(self) -> None:
        self.frames: list[LabelledFrame] = []
        self._min_visible = DatasetConfig().min_visible_fraction

    def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
        cam = pipeline.camera
        capture = cam.capture

        def recording_capture() -> Any:
            frame = capture()
            mask = cam.object_mask(frame)
            area = cam.object_silhouette_px_now()  # the state of this capture
            label = label_from_mask(mask, area, min_visible_fraction=self._min_visible)
            self.frames.append(LabelledFrame(frame.rgb, mask, label.kind))
            return frame

        cam.capture = recording_capture


def record_episode_frames(
    episodes: Sequence[tuple[int, str]] = CLOSED_LOOP_EPISODES, max_time_s: float = 1.4
) -> tuple[list[LabelledFrame], list[Any]]:
    """Run YOLO-perception catches (method ``plane``) and keep every frame they render.

    Returns:
        the frames of all episodes in order, and each episode's result.
    """
    rec = FrameRecorder()
    results = []
    for seed, obj in episodes:
        cfg = EpisodeConfig(
            perception="yolo", object_name=obj, method="plane", max_time_s=max_time_s
        )
        results.append(run_episode(cfg, seed, observer=rec))
    return rec.frames, results


def top_box_ious(
    frames: Sequence[LabelledFrame], detector: OnnxYoloDetector, large_px: float = LARGE_PX
) -> np.ndarray:
    """IoU of the most confident whole-frame box (what the locator takes before it has a
    prediction; 0 without a detection) on each frame labelled a box with the object at least
    ``large_px`` in the model input."""
    ious = []
    for f in frames:
        if f.kind != "box":
            continue
        truth = f.truth_xyxy()
        _, lb = letterbox(f.rgb, detector.input_hw)
        w, h = truth[0, 2] - truth[0, 0], truth[0, 3] - truth[0, 1]
        if math.sqrt(w * h) * lb.scale < large_px:
            continue
        dets = detector.detect(f.rgb)
        ious.append(float(box_iou(truth, np.array([dets[0].xyxy]))[0, 0]) if dets else 0.0)
    return np.asarray(ious)
