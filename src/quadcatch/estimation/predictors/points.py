"""What a ballistic fit keeps: its accepted (or pending) points, its running sums, and the
measurements it did not use."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Rejection:
    """A measurement the predictor did not use.

    Attributes:
        t_s: its capture time [s].
        p_C_m: the point [m].
        reason: ``"gate"`` (outside the predicted uncertainty), ``"early_outlier"`` (dropped
            from an implausible early fit), ``"replaced"`` (dropped when a re-examination
            switched fits), ``"nan"`` (not finite), ``"out_of_range"`` (beyond
            ``max_range_m``), ``"time_order"`` (not later than the previous point offered).
        mahalanobis2: its squared Mahalanobis distance to the prediction, when computed.
    """

    t_s: float
    p_C_m: np.ndarray
    reason: str
    mahalanobis2: float | None = None


class Point:
    """One accepted (or pending) measurement: its time, the point as an array and as floats,
    its covariance (and that as its 6 upper floats), and what the gate and the weighted fit
    cache on it."""

    __slots__ = ("W", "c6", "cov", "d2", "gate_cache", "p", "t_s", "xyz")

    def __init__(
        self,
        t_s: float,
        p: np.ndarray,
        cov: np.ndarray | None,
        xyz: tuple[float, float, float] | None = None,
        c6: tuple[float, ...] | None = None,
    ) -> None:
        self.t_s = t_s
        self.p = p
        self.cov = cov
        self.xyz = xyz if xyz is not None else tuple(float(v) for v in p)
        if c6 is None and cov is not None:
            (a, b, c), (_, d, e), (_, _, f) = cov.tolist()
            c6 = (a, b, c, d, e, f)
        self.c6 = c6  # cov's upper entries as floats (fast scalar math)
        self.W: np.ndarray | None = None
        self.d2: float | None = None
        # weighted: (RLS state, H, P₀Hᵀ, HP₀Hᵀ) computed by the gate, reused by the RLS step
        self.gate_cache: tuple[Any, ...] | None = None


@dataclass
class Sums:
    n: int = 0
    s1: float = 0.0
    s2: float = 0.0
    s3: float = 0.0
    s4: float = 0.0
    sx: float = 0.0
    sxt: float = 0.0
    sxx: float = 0.0
    sy: float = 0.0
    syt: float = 0.0
    syy: float = 0.0
    sz: float = 0.0
    szt: float = 0.0
    sztt: float = 0.0
    szz: float = 0.0
    vx: float = 0.0  # Σ diag(cov), for the noise model σ² when covariances are given
    vy: float = 0.0
    vz: float = 0.0
    n_cov: int = 0
    # weighted only: M[a, b, q] = Σ W[a, b] τ^q, E[a, q] = Σ (W p)[a] τ^q (the information
    # matrix and vector are gathered from them at the solve)
    M: np.ndarray = field(default_factory=lambda: np.zeros((3, 3, 5)))
    E: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    pwp: float = 0.0
