"""Camera frames and the :class:`Camera` protocol that the simulator's onboard camera and the
RealSense adapter both implement, so that the pipeline never knows which one it talks to."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from quadcatch.perception.camera import Intrinsics


@dataclass(frozen=True)
class Frame:
    """One RGB-D frame as the pipeline receives it.

    Attributes:
        index: frame counter since the stream started (gaps mean dropped frames).
        t_capture_s: capture time on the episode clock [s].
        t_available_s: delivery time: capture + delivery latency [s].
        rgb: (H, W, 3) uint8 colour image, or ``None`` for oracle-only streams.
        depth_m: (H, W) float32 depth aligned to colour [m]; 0 means "no data" (librealsense).
        intrinsics: colour intrinsics (after alignment, depth shares them).
        T_C_cam: 4×4 pose of the camera optical frame in C at capture time
            (p_C = T_C_cam[:3, :3] @ p_cam + T_C_cam[:3, 3]).
        segmentation: (H, W) int32 object mask/ids, simulation truth only (``None`` on hardware).
        truth_p_C_m: the object's true centre in C at capture, simulation truth only.
        truth_bbox_xyxy: the box [px] around the object's whole silhouette at capture
            (unoccluded, not clipped by the border: a perfect detector's box), simulation truth
            only; ``None`` when the object is not fully in front of the camera.
    """

    index: int
    t_capture_s: float
    t_available_s: float
    rgb: np.ndarray | None
    depth_m: np.ndarray | None
    intrinsics: Intrinsics
    T_C_cam: np.ndarray
    segmentation: np.ndarray | None = None
    truth_p_C_m: np.ndarray | None = None
    truth_bbox_xyxy: tuple[float, float, float, float] | None = None


@runtime_checkable
class Camera(Protocol):
    """A source of RGB-D frames on the episode clock."""

    @property
    def intrinsics(self) -> Intrinsics:
        """Colour intrinsics of the delivered frames (depth is aligned to colour)."""
        ...

    def frames_until(self, t_s: float) -> list[Frame]:
        """Frames delivered (``t_available_s ≤ t_s``) since the previous call, oldest first."""
        ...

    def close(self) -> None:
        """Release the device / renderer."""
        ...
