"""The catch controller's episode state that its parts read — the latest target from the
selector and where the close stands, the measured feet — and the status it reports each tick."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np


class FeetState(NamedTuple):
    """The front feet at a tick, measured: positions ``P`` [m] and velocities ``V`` [m/s] in the
    trunk frame (2, 3), rows FR, FL, and the trunk's pose in C (``R_C_trunk``, ``p_C_trunk``)."""

    P: np.ndarray
    V: np.ndarray
    R_C_trunk: np.ndarray
    p_C_trunk: np.ndarray


@dataclass(frozen=True)
class ControllerStatus:
    """What the controller did at its latest tick (for logs and the episode's bookkeeping)."""

    t_s: float
    closed: bool
    t_remain_s: float | None
    center_C_m: np.ndarray
    feet_des_C_m: dict[str, np.ndarray]


@dataclass(slots=True)
class TargetState:
    """The latest catch target and the close's progress (one episode; the controller's
    ``reset`` makes a new one).

    Attributes:
        center_C: the catch point the feet are placed around, after clipping [m, C].
        t_catch: the predicted catch time [s] (``None``: no target yet).
        raw_C: the latest target as the selector gave it, before clipping [m, C].
        velocity_C: the object's predicted velocity at the catch [m/s, C].
        half_width: the object's measured lateral half-extent [m] (``None``: unknown).
        clip_distance: how far clipping moved the latest target [m].
        closed: whether the feet were told to close (irreversible until reset).
        t_close: when they were [s].
        center_closed_C: the catch point frozen at the close, plus the closed offset [m, C].
        gap_at_close: the feet's half-gap when the close was commanded [m].
        waiting: the staged close: the feet wait at the object's faces, no squeeze yet.
        t_squeeze: when the squeeze started [s].
    """

    center_C: np.ndarray
    gap_at_close: float
    t_catch: float | None = None
    raw_C: np.ndarray | None = None
    velocity_C: np.ndarray | None = None
    half_width: float | None = None
    clip_distance: float = 0.0
    closed: bool = False
    t_close: float | None = None
    center_closed_C: np.ndarray | None = None
    waiting: bool = False
    t_squeeze: float | None = None

    def take(
        self,
        position_C_m: np.ndarray | None,
        t_catch_s: float | None,
        velocity_C_m_s: np.ndarray | None,
        half_width_m: float | None,
        clip: Callable[[np.ndarray, bool], np.ndarray] | None,
    ) -> bool:
        """Take a new target (ignored once closed: the target is frozen); a finite positive
        half-width is kept even when the rest is refused, a non-finite velocity is dropped.

        Args:
            position_C_m: the catch point [m, C]; t_catch_s: when [s].
            velocity_C_m_s: the object's predicted velocity there [m/s, C].
            half_width_m: its measured lateral half-extent [m] (``None``: keep the last).
            clip: ``(p, closed) → nearest reachable point`` (``None``: no clipping).

        Returns:
            True when the target was taken.
        """
        if self.closed or position_C_m is None or t_catch_s is None:
            return False
        if half_width_m is not None and math.isfinite(half_width_m) and half_width_m > 0.0:
            self.half_width = float(half_width_m)
        p = np.asarray(position_C_m, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not math.isfinite(t_catch_s):
            return False
        if velocity_C_m_s is not None:
            v = np.asarray(velocity_C_m_s, dtype=float)
            self.velocity_C = v.copy() if v.shape == (3,) and np.all(np.isfinite(v)) else None
        self.raw_C = p.copy()
        c = p.copy() if clip is None else np.asarray(clip(p, True), dtype=float)
        self.clip_distance = float(np.linalg.norm(c - p))
        self.center_C = c
        self.t_catch = float(t_catch_s)
        return True
