"""Where the image changed since the last frame: search-mode region proposals for the locator.

Before the object has been found, the locator has no predicted pixel, and a whole-frame search at
the detector's down-scaled input is the per-frame path's most expensive step (≈ 3× a crop on this
project's 2-core machine, ``benchmarks/bench_detector.py``) and its least sensitive one (the
object at 3 m is ≈ 4 px there). A thrown object moves, and while the robot waits for the throw
its camera does not, so the pixels that changed between two frames say where to look:

1. a grey image sub-sampled every ``stride_px`` pixels (the green channel, no averaging: a
   strided view costs microseconds where a block mean costs milliseconds);
2. cells whose value changed by more than ``threshold`` grey levels (above a camera's noise, far
   below a thrown object's contrast), dilated by one cell so that an object's old and new
   positions join into one region;
3. connected regions (:func:`scipy.ndimage.label`), the ``max_proposals`` largest as proposals:
   centre and size in frame pixels.

No proposals can be made — :meth:`MotionProposer.update` returns ``None`` — for the first frame,
after a change of the frame's size, when the camera moved between the two frames (its pose in C
changed by more than ``max_camera_motion_m`` / ``max_camera_rotation_rad``), or when more than
``max_changed_fraction`` of the image changed (the camera shook, the exposure or the lights
changed): the locator then searches the whole frame. An empty list means that nothing moved.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from quadcatch.config import require, require_positive
from quadcatch.errors import InputError


@dataclass(frozen=True)
class MotionConfig:
    """Settings of :class:`MotionProposer`.

    Attributes:
        stride_px: sub-sampling of the difference image [px] (4: a 640×480 frame → 160×120).
        threshold: change of a cell's grey level counted as motion (0–255).
        max_changed_fraction: more changed cells than this share → no proposals (``None``).
        max_proposals: at most this many regions, largest first.
        max_camera_motion_m: camera translation between the two frames above which the
            difference is meaningless [m].
        max_camera_rotation_rad: the same for the camera's rotation [rad].
    """

    stride_px: int = 4
    threshold: float = 18.0
    max_changed_fraction: float = 0.05
    max_proposals: int = 2
    max_camera_motion_m: float = 0.002
    max_camera_rotation_rad: float = 0.002

    def __post_init__(self) -> None:
        require(self.stride_px >= 1, f"stride_px must be ≥ 1, got {self.stride_px}")
        require(
            0.0 < self.threshold < 255.0, f"threshold must be in (0, 255), got {self.threshold}"
        )
        require(
            0.0 < self.max_changed_fraction <= 1.0,
            f"max_changed_fraction must be in (0, 1], got {self.max_changed_fraction}",
        )
        require(self.max_proposals >= 1, f"max_proposals must be ≥ 1, got {self.max_proposals}")
        require_positive("max_camera_motion_m", self.max_camera_motion_m)
        require_positive("max_camera_rotation_rad", self.max_camera_rotation_rad)


@dataclass(frozen=True)
class MotionProposal:
    """One region that changed: its centre ``(u, v)`` and size ``(w, h)`` in frame pixels, and
    the number of changed cells in it."""

    center_uv: tuple[float, float]
    size_wh: tuple[float, float]
    n_cells: int


class MotionProposer:
    """Region proposals from the difference of consecutive frames (module docstring).

    Args:
        cfg: :class:`MotionConfig`.
    """

    def __init__(self, cfg: MotionConfig | None = None):
        self.cfg = cfg if cfg is not None else MotionConfig()
        self._prev: np.ndarray | None = None
        self._prev_T: np.ndarray | None = None
        self._grey: np.ndarray | None = None  # the frame last observed, and whether it can be
        self._comparable = False  # compared with the one before (same size, camera still)

    def reset(self) -> None:
        """Forget the last frame (the next :meth:`update` proposes nothing)."""
        self._prev = self._prev_T = self._grey = None
        self._comparable = False

    def observe(self, rgb: np.ndarray, T_C_cam: np.ndarray | None = None) -> None:
        """Take the next frame without comparing it yet (microseconds: a strided copy); the
        locator observes every frame and asks for :meth:`proposals` only when it searches.

        Raises:
            InputError: ``rgb`` is not an ``(H, W, 3)`` array.
        """
        if rgb.ndim != 3 or rgb.shape[2] != 3:
            raise InputError(f"motion proposals need an (H, W, 3) RGB frame, got {rgb.shape}")
        s = self.cfg.stride_px
        grey = rgb[s // 2 :: s, s // 2 :: s, 1].astype(np.int16)
        T = None if T_C_cam is None else np.asarray(T_C_cam, dtype=float)
        prev = self._grey
        self._comparable = (
            prev is not None and prev.shape == grey.shape and not self._camera_moved(T)
        )
        self._prev, self._grey, self._prev_T = prev, grey, T

    def _camera_moved(self, T: np.ndarray | None) -> bool:
        prev = self._prev_T
        if T is None or prev is None:
            return False
        if np.linalg.norm(T[:3, 3] - prev[:3, 3]) > self.cfg.max_camera_motion_m:
            return True
        cos = (np.trace(prev[:3, :3].T @ T[:3, :3]) - 1.0) / 2.0
        return bool(np.arccos(np.clip(cos, -1.0, 1.0)) > self.cfg.max_camera_rotation_rad)

    def update(
        self, rgb: np.ndarray, T_C_cam: np.ndarray | None = None
    ) -> list[MotionProposal] | None:
        """Take the next frame; return the regions that changed since the last one
        (:meth:`observe`, then :meth:`proposals`).

        Args:
            rgb: ``(H, W, 3)`` uint8 frame.
            T_C_cam: the camera's pose in C at capture (4×4), when known: a moved camera gives
                ``None``.

        Returns:
            up to ``max_proposals`` regions, largest first; ``[]`` when nothing moved; ``None``
            when no proposal can be made (module docstring).

        Raises:
            InputError: ``rgb`` is not an ``(H, W, 3)`` array.
        """
        self.observe(rgb, T_C_cam)
        return self.proposals()

    def proposals(self) -> list[MotionProposal] | None:
        """The regions that changed between the last two observed frames (:meth:`update`'s
        return value for the last frame)."""
        grey, prev = self._grey, self._prev
        if not self._comparable or grey is None or prev is None:
            return None
        s = self.cfg.stride_px
        changed = np.abs(grey - prev) > self.cfg.threshold
        n_changed = int(np.count_nonzero(changed))
        if n_changed == 0:
            return []
        if n_changed > self.cfg.max_changed_fraction * changed.size:
            return None
        # label only the rows and columns that changed (usually a small part of the image)
        rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
        r0, c0 = max(rows[0] - 1, 0), max(cols[0] - 1, 0)
        sub = changed[r0 : rows[-1] + 2, c0 : cols[-1] + 2]
        labels, n = ndimage.label(_dilate3x3(sub))
        counts = np.bincount(labels[sub], minlength=n + 1)
        regions = ndimage.find_objects(labels)
        order = np.argsort(-counts[1:], kind="stable")[: self.cfg.max_proposals]
        out = []
        for i in order:
            ys, xs = regions[i]
            # cell k samples pixel s//2 + k·s; a cell stands for the s pixels around it
            u0, u1 = (c0 + xs.start) * s, (c0 + xs.stop) * s
            v0, v1 = (r0 + ys.start) * s, (r0 + ys.stop) * s
            out.append(
                MotionProposal(
                    center_uv=(float(u0 + u1) / 2.0, float(v0 + v1) / 2.0),
                    size_wh=(float(u1 - u0), float(v1 - v0)),
                    n_cells=int(counts[i + 1]),
                )
            )
        return out


def _dilate3x3(mask: np.ndarray) -> np.ndarray:
    """Binary dilation by a 3×3 square, by shifted ORs (≈ 50× faster than
    :func:`scipy.ndimage.binary_dilation` on a 160×120 mask)."""
    rows = mask.copy()
    rows[1:] |= mask[:-1]
    rows[:-1] |= mask[1:]
    out = rows.copy()
    out[:, 1:] |= rows[:, :-1]
    out[:, :-1] |= rows[:, 1:]
    return out
