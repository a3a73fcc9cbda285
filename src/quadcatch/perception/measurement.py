"""What perception hands to estimation: a :class:`Measurement`, and the :class:`Locator` protocol
that turns a camera frame into one.

A measurement carries its capture time (the predictor works in capture time) and the time at
which it became usable: capture + delivery latency + processing time (CONTRACT "Time"). Nothing may
act on it before ``t_available_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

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
        half_width_m: the object's half-extent across the image [m] — the detection box's width
            at the object's depth (:func:`half_width_from_box`), ``None`` without a box. The
            camera's image x runs along C's y (the feet's closing direction) to within the
            camera's roll, so it is the half-width the feet close on.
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
    half_width_m: float | None = None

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
        if self.half_width_m is not None and not (
            math.isfinite(self.half_width_m) and self.half_width_m > 0.0
        ):
            raise ValueError(f"half_width_m must be finite and > 0, got {self.half_width_m!r}")

    @property
    def ok(self) -> bool:
        """True when the measurement holds a usable point."""
        return self.reason is None

    @classmethod
    def rejected(
        cls, t_capture_s: float, t_available_s: float, reason: str, source: str = "unknown"
    ) -> Measurement:
        return cls(t_capture_s, t_available_s, reason=reason, source=source)


def half_width_from_box(
    bbox_xyxy: tuple[float, float, float, float], depth_m: float, fx_px: float
) -> float | None:
    """The half-width [m] of an object whose image box is ``bbox_xyxy`` [px] at ``depth_m`` [m]
    along the optical axis, by the pinhole model: ``(x₂ − x₁) · depth / (2 f_x)``. ``None`` for
    an empty box or a depth or focal length that is not finite and positive."""
    w_px = float(bbox_xyxy[2]) - float(bbox_xyxy[0])
    if not (w_px > 0.0 and math.isfinite(w_px)):
        return None
    if not (math.isfinite(depth_m) and depth_m > 0.0 and math.isfinite(fx_px) and fx_px > 0.0):
        return None
    return 0.5 * w_px * float(depth_m) / float(fx_px)


@runtime_checkable
class Locator(Protocol):
    """Frame → :class:`Measurement` (the YOLO detector + robust depth, or the oracle)."""

    name: str

    def locate(self, frame: Frame) -> Measurement:
        """Locate the object in one frame; never raises for a bad frame, rejects with a reason."""
        ...


def measurement_dict(m: Measurement) -> dict[str, Any]:
    """A measurement as a JSON-able dict (exact floats)."""
    return {
        "t_capture_s": float(m.t_capture_s),
        "t_available_s": float(m.t_available_s),
        "p_C_m": None if m.p_C_m is None else [float(v) for v in m.p_C_m],
        "cov_C_m2": None if m.cov_C_m2 is None else [[float(v) for v in r] for r in m.cov_C_m2],
        "reason": m.reason,
        "source": m.source,
        "pixel_uv": None if m.pixel_uv is None else [float(v) for v in m.pixel_uv],
        "confidence": None if m.confidence is None else float(m.confidence),
        "half_width_m": None if m.half_width_m is None else float(m.half_width_m),
    }


def measurement_from_dict(d: dict[str, Any]) -> Measurement:
    """Inverse of :func:`measurement_dict` (raises KeyError/TypeError/ValueError if malformed)."""
    return Measurement(
        t_capture_s=float(d["t_capture_s"]),
        t_available_s=float(d["t_available_s"]),
        p_C_m=None if d["p_C_m"] is None else np.asarray(d["p_C_m"], dtype=float),
        cov_C_m2=None if d["cov_C_m2"] is None else np.asarray(d["cov_C_m2"], dtype=float),
        reason=d["reason"],
        source=str(d.get("source", "log")),
        half_width_m=None if d.get("half_width_m") is None else float(d["half_width_m"]),
    )
