"""The release trigger (seed paper Sec. III-C): detections are used only once the object moves
faster than a threshold between detections — it has left the thrower's hand.

The paper thresholds the displacement ``|p_k − p_{k−1}|`` between consecutive detections. A
displacement threshold silently doubles when a frame is dropped (two frame intervals between
detections), so quadcatch thresholds the *speed* ``|p_k − p_{k−1}| / (t_k − t_{k−1})`` instead:
the same test at the nominal frame rate, robust to a dropped frame.

Default threshold 1.5 m/s (:data:`~quadcatch.conventions.THROW_START_SPEED_M_S`), because:

* a 2 m throw with a 0.45 s flight leaves the hand at ≈ 4.4 m/s horizontally, so a real throw
  exceeds 1.5 m/s by a factor ≈ 3 from its first airborne frame pair;
* the speed a stationary object *appears* to have from measurement noise alone is
  ``√2 σ / Δt``: with the D455's σ_z ≈ 1 cm at 2 m and Δt = 1/30 s that is ≈ 0.42 m/s along the
  ray, so 1.5 m/s is ≈ 3.5 σ of the noise of one frame pair — rarely crossed by a still or slowly
  carried object;
* the hand phase (≈ 0.3 s along a short arc) moves the object slower than the release speed for
  most of its duration, so the trigger fires near the release and not at the first hand motion.

``confirm_pairs`` (default 1, the paper's behaviour) demands that many consecutive frame pairs
above the threshold: 2 squares the (already small) false-trigger probability of a noisy still
object, at the cost of one frame of delay. Gaps longer than
``max_gap_s`` restart the test (the previous detection is too old to difference against).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from quadcatch.config import require, require_positive
from quadcatch.conventions import THROW_START_SPEED_M_S

#: a detection further than this from C's origin is corrupt (the predictor's ``max_range_m``)
MAX_RANGE_M = 20.0


class ThrowStartDetector:
    """One-time trigger: True on the detection at which the object is first seen flying.

    Args:
        speed_threshold_m_s: speed between consecutive detections above which the object has
            left the hand [m/s].
        confirm_pairs: consecutive frame pairs that must exceed it (1 = the paper).
        max_gap_s: a longer gap between detections restarts the test [s].
    """

    def __init__(
        self,
        speed_threshold_m_s: float = THROW_START_SPEED_M_S,
        confirm_pairs: int = 1,
        max_gap_s: float = 0.2,
    ):
        require_positive("speed_threshold_m_s", speed_threshold_m_s)
        require(confirm_pairs >= 1, f"confirm_pairs must be ≥ 1, got {confirm_pairs}")
        require_positive("max_gap_s", max_gap_s)
        self.speed_threshold_m_s = float(speed_threshold_m_s)
        self.confirm_pairs = int(confirm_pairs)
        self.max_gap_s = float(max_gap_s)
        self.reset()

    def reset(self) -> None:
        self._prev: tuple[float, np.ndarray] | None = None
        self._count = 0
        self.fired = False
        self.t_fired_s: float | None = None
        self.last_speed_m_s: float | None = None

    def update(self, t_s: float, p_C_m: npt.ArrayLike) -> bool:
        """Feed one detection; True exactly once, at the detection where the trigger fires.

        Non-finite points, and points beyond :data:`MAX_RANGE_M` (no camera sees them: a
        corrupt value), are ignored (they neither fire nor reset the reference).
        """
        p = np.asarray(p_C_m, dtype=float)
        if p.shape != (3,):
            raise ValueError(f"p_C_m must be a 3-vector, got shape {p.shape}")
        t_s = float(t_s)
        if self.fired or not (math.isfinite(t_s) and np.all(np.isfinite(p))):
            return False
        if float(np.abs(p).max()) > MAX_RANGE_M:
            return False
        prev = self._prev
        self._prev = (t_s, p)
        if prev is None:
            return False
        dt = t_s - prev[0]
        if dt <= 0 or dt > self.max_gap_s:
            self._count = 0
            self.last_speed_m_s = None
            return False
        speed = float(np.linalg.norm(p - prev[1])) / dt
        self.last_speed_m_s = speed
        self._count = self._count + 1 if speed > self.speed_threshold_m_s else 0
        if self._count >= self.confirm_pairs:
            self.fired = True
            self.t_fired_s = t_s
            return True
        return False
