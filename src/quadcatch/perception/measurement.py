"""What perception hands to estimation: a :class:`Measurement`, and the :class:`Locator` protocol
that turns a camera frame into one.

A measurement carries its capture time (the predictor works in capture time) and the time at
which it became usable: capture + delivery latency + processing time (CONTRACT "Time"). Nothing may
act on it before ``t_available_s``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from quadcatch.perception.frame import Frame


@dataclass(frozen=True)
class Measurement:
    """One located object, or a rejection with its reason.

    Attributes:
        t_capture_s: capture time on the episode clock [s].
        t_available_s: earliest time anything may act on it [s] (≥ ``t_capture_s``).
        p_C_m: object centre in the catch frame C [m], ``None`` when rejected.
        cov_C_m2: 3×3 covariance of ``p_C_m`` [m²] implied by the sensor model, ``None`` when
            rejected.
        reason: ``None`` when valid; else a short reason (``"no_detection"``, ``"no_depth"``,
            ``"out_of_range"``, ``"outside_image"``, ``"nan"``...).
        source: who produced it (``"yolo"``, ``"oracle"``, ``"csv"``...).
        pixel_uv: detection centre in pixels, when a detector was involved.
        bbox_xyxy: detection box in pixels, when a detector was involved.
        confidence: detector confidence, when a detector was involved.
    """

    t_capture_s: float
    t_available_s: float
    p_C_m: np.ndarray | None = None
    cov_C_m2: np.ndarray | None = None
    reason: str | None = None
    source: str = "unknown"
    pixel_uv: tuple[float, float] | None = None
    bbox_xyxy: tuple[float, float, float, float] | None = None
    confidence: float | None = None
    extra: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.t_available_s < self.t_capture_s:
            raise ValueError(
                f"t_available_s ({self.t_available_s}) precedes t_capture_s ({self.t_capture_s})"
            )
        if self.reason is None and self.p_C_m is None:
            raise ValueError("a valid Measurement needs p_C_m; give a reason to reject it")
        if self.p_C_m is not None:
            p = np.asarray(self.p_C_m, dtype=float)
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise ValueError(f"p_C_m must be 3 finite numbers, got {self.p_C_m!r}")
            object.__setattr__(self, "p_C_m", p)
        if self.cov_C_m2 is not None:
            c = np.asarray(self.cov_C_m2, dtype=float)
            if c.shape != (3, 3) or not np.all(np.isfinite(c)):
                raise ValueError("cov_C_m2 must be a finite 3×3 matrix")
            object.__setattr__(self, "cov_C_m2", c)

    @property
    def ok(self) -> bool:
        """True when the measurement holds a usable point."""
        return self.reason is None

    @classmethod
    def rejected(
        cls, t_capture_s: float, t_available_s: float, reason: str, source: str = "unknown"
    ) -> Measurement:
        return cls(t_capture_s, t_available_s, reason=reason, source=source)


@runtime_checkable
class Locator(Protocol):
    """Frame → :class:`Measurement` (the YOLO detector + robust depth, or the oracle)."""

    name: str

    def locate(self, frame: Frame) -> Measurement:
        """Locate the object in one frame; never raises for a bad frame, rejects with a reason."""
        ...
