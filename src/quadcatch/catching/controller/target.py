"""The catch controller's episode state that its parts read: the latest target from the
selector and where the close stands."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(slots=True)
class CatchTarget:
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
