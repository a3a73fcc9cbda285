"""The ballistic predictors' common part (seed paper Sec. III-C): one interface, the running
sums, the outlier gate; the fits themselves are :mod:`~quadcatch.estimation.predictors.closed_form`
and :mod:`~quadcatch.estimation.predictors.weighted`.

Model (no drag), time ``τ = t − t0`` from the first accepted point::

    x(τ) = a_x τ + b_x,   y(τ) = a_y τ + b_y,   z(τ) = a_z τ² + b_z τ + c_z      (a_z ≈ −g/2)

Every update is O(1): running sums (information form), no refit. The solve is done lazily at
the first query after an update.

Outlier gating (Forrai et al. use RANSAC for the same problem): once ready, a point whose
Mahalanobis distance to the prediction (prediction covariance + measurement covariance)
exceeds ``gate_chi2`` is rejected and recorded in :attr:`BallisticPredictor.rejections`. Early
outliers must not poison the fit, so (a) during the first ``early_window`` points, a fit whose
χ² is implausible drops its worst point (leave-one-out over the few stored points), and (b)
after ``gate_reset_after`` consecutive rejections the rejected points are fitted on their own;
if that fit explains more of all points than the current one, it replaces it.

Covariances: from the noise model (``measurement_sigma_m`` or the mean of the given
covariances) until an axis has three more points than its parameters, then inflated by the
residuals when they are larger (σ² = max(model, RSS/(n − p))).
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence
from dataclasses import replace
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from quadcatch.errors import InvalidMeasurement, NotReadyError
from quadcatch.estimation.predictors._math import mahalanobis2_3
from quadcatch.estimation.predictors.config import PredictorConfig, chi2_quantile_999, f_over_chi2
from quadcatch.estimation.predictors.points import Point, Rejection, Sums
from quadcatch.estimation.protocols import MeasuredPoint


class BallisticPredictor(abc.ABC):
    """Gravity-informed ballistic fit, refined in O(1) per measurement (paper Sec. III-C): what
    every fit shares — the running sums, the points kept, the outlier gate, the early check and
    the re-examination, the queries. How the fit is solved is its subclass's
    (:class:`~quadcatch.estimation.predictors.closed_form.PaperPredictor`, ``OlsPredictor``,
    ``KnownGPredictor``; :class:`~quadcatch.estimation.predictors.weighted.WeightedPredictor`);
    ``BallisticPredictor(cfg)`` makes the one of ``cfg.kind``.

    Absolute times in and out; coefficients are relative to :attr:`t0`, the time of the first
    accepted point. Fewer than 3 points (or a degenerate time set) → :attr:`ready` is False and
    queries raise :class:`NotReadyError`; :meth:`update` never raises for that.
    """

    #: the fit of each kind, registered by the subclasses (``class F(..., kind="ols")``)
    by_kind: ClassVar[dict[str, type[BallisticPredictor]]] = {}

    def __init_subclass__(cls, kind: str | None = None, **kw: object) -> None:
        super().__init_subclass__(**kw)
        if kind is not None:
            BallisticPredictor.by_kind[kind] = cls

    def __new__(cls, cfg: PredictorConfig | None = None) -> BallisticPredictor:
        # BallisticPredictor(cfg) makes the predictor of ``cfg.kind`` (the fits are subclasses)
        if cls is BallisticPredictor:
            cls = BallisticPredictor.by_kind[(cfg or PredictorConfig()).kind]
        return super().__new__(cls)

    def __init__(self, cfg: PredictorConfig | None = None):
        self.cfg = cfg if cfg is not None else PredictorConfig()
        self.reset()

    def reset(self) -> None:
        """Forget every point (a new throw)."""
        self._t0: float | None = None
        self._t_last: float | None = None  # the latest time offered (times must increase)
        self._s2_pooled = 0.0  # residual variance over all axes (the adaptive gate's σ²)
        self._s = Sums()
        self._points: list[Point] = []
        self._pending: list[Point] = []
        self._theta: np.ndarray | None = None
        self._th: tuple[float, ...] = ()  # θ as floats (paper, ols, known-g: the gate reads it)
        self._P: np.ndarray | None = None
        self._dirty = True
        self._ready = False
        self._chi2 = 0.0  # the fit's χ², set by each solve
        self.rejections: list[Rejection] = []
        self._reset_fit_state()

    @property
    def kind(self) -> str:
        return self.cfg.kind

    @property
    def n_used(self) -> int:
        """Number of points in the fit."""
        return self._s.n

    @property
    def t0(self) -> float:
        """Time origin of the coefficients [s] (the first accepted point)."""
        if self._t0 is None:
            raise NotReadyError("no point accepted yet, so there is no t0")
        return self._t0

    @property
    def ready(self) -> bool:
        """True once there are ≥ 3 points with distinct enough times to fit."""
        self._solve()
        return self._ready

    def accepted_times(self) -> list[float]:
        """Capture times of the points in the fit (the most recent ``max_stored_points``)."""
        return [q.t_s for q in self._points]

    @property
    def n_params_z(self) -> int:
        """Parameters of z(τ) (3: a_z, b_z, c_z; a fit that knows g has 2)."""
        return 3

    def update(self, t_s: float, p_C_m: npt.ArrayLike, cov: npt.ArrayLike | None = None) -> bool:
        """Add one measurement (absolute capture time, point in C, optional 3×3 covariance).

        Returns:
            True if the point entered the fit, False if it was rejected (see :attr:`rejections`).
        """
        p = np.asarray(p_C_m, dtype=float)
        if p.shape != (3,):
            raise InvalidMeasurement("shape", f"p_C_m must be a 3-vector, got shape {p.shape}")
        t_s = float(t_s)
        x, y, z = p.tolist()
        if not (math.isfinite(t_s) and math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            self.rejections.append(Rejection(t_s, p, "nan"))
            return False
        r = self.cfg.max_range_m
        if x * x + y * y + z * z > r * r:
            self.rejections.append(Rejection(t_s, p, "out_of_range"))
            return False
        if self._t_last is not None and t_s <= self._t_last:
            self.rejections.append(Rejection(t_s, p, "time_order"))
            return False
        self._t_last = t_s
        c = None
        c6 = None
        if cov is not None:
            c = np.asarray(cov, dtype=float)
            if c.shape != (3, 3):
                raise InvalidMeasurement("cov", "cov must be a finite 3×3 matrix")
            r0, r1, r2 = c.tolist()
            # one float sum of the nine entries: NaN and ±inf propagate (an overflowing sum of
            # huge finite entries is refused too — no covariance is that large)
            if not math.isfinite(sum(r0) + sum(r1) + sum(r2)):
                raise InvalidMeasurement("cov", "cov must be a finite 3×3 matrix")
            c6 = (r0[0], r0[1], r0[2], r1[1], r1[2], r2[2])
        pt = Point(t_s, p, c, (x, y, z), c6)
        cfg = self.cfg
        if cfg.gate:
            self._solve()  # what ``ready`` does, without the property
        if cfg.gate and self._ready:
            d2 = self._mahalanobis2(pt)
            pt.d2 = d2
            if d2 > self._gate_threshold():
                self._pending.append(pt)
                self.rejections.append(Rejection(t_s, p, "gate", d2))
                if len(self._pending) >= cfg.gate_reset_after:
                    self._reexamine()
                    return any(q is pt for q in self._points)
                return False
        self._pending.clear()
        if self._t0 is None:
            self._t0 = t_s
        self._add(pt, +1)
        points = self._points
        points.append(pt)
        if len(points) > cfg.max_stored_points:
            points.pop(0)
        if cfg.gate and 4 <= self._s.n <= cfg.early_window:
            self._early_check()
            points = self._points  # the check may drop a point (a new list)
        return bool(points) and points[-1] is pt

    def update_measurement(self, m: MeasuredPoint) -> bool:
        """Convenience: add a :class:`~quadcatch.perception.measurement.Measurement` if valid."""
        if not m.ok or m.p_C_m is None:
            return False
        return self.update(m.t_capture_s, m.p_C_m, m.cov_C_m2)

    def _add(self, pt: Point, sign: int) -> None:
        assert self._t0 is not None
        s = self._s
        tau = pt.t_s - self._t0
        x, y, z = pt.xyz
        t2 = tau * tau
        if sign > 0:  # the common case: the same sums without the factor 1 (1·v is v exactly)
            s.n += 1
            s.s1 += tau
            s.s2 += t2
            s.s3 += t2 * tau
            s.s4 += t2 * t2
            s.sx += x
            s.sxt += x * tau
            s.sxx += x * x
            s.sy += y
            s.syt += y * tau
            s.syy += y * y
            s.sz += z
            s.szt += z * tau
            s.sztt += z * t2
            s.szz += z * z
        else:
            s.n += sign
            s.s1 += sign * tau
            s.s2 += sign * t2
            s.s3 += sign * t2 * tau
            s.s4 += sign * t2 * t2
            s.sx += sign * x
            s.sxt += sign * x * tau
            s.sxx += sign * x * x
            s.sy += sign * y
            s.syt += sign * y * tau
            s.syy += sign * y * y
            s.sz += sign * z
            s.szt += sign * z * tau
            s.sztt += sign * z * t2
            s.szz += sign * z * z
        c6 = pt.c6
        if c6 is not None:
            if sign > 0:  # as above: 1·v is v exactly
                s.vx += c6[0]
                s.vy += c6[3]
                s.vz += c6[5]
            else:
                s.vx += sign * c6[0]
                s.vy += sign * c6[3]
                s.vz += sign * c6[5]
            s.n_cov += sign
        self._add_more(pt, tau, sign)
        self._dirty = True

    def _sigma2_model(self) -> tuple[float, float, float]:
        s = self._s
        if s.n_cov > 0:
            k = s.n_cov
            return (max(s.vx / k, 1e-12), max(s.vy / k, 1e-12), max(s.vz / k, 1e-12))
        v = self.cfg.measurement_sigma_m**2
        return (v, v, v)

    def _solve(self) -> None:
        if not self._dirty:
            return
        self._dirty = False
        self._ready = False
        self._theta = None
        self._P = None
        s = self._s
        if s.n < 3:
            return
        n = float(s.n)
        det_t = n * s.s2 - s.s1 * s.s1
        if det_t <= 1e-12 * n * n:  # fewer than two distinct times
            return
        self._solve_fit(s, n, det_t)

    def _require(self) -> np.ndarray:
        self._solve()
        if not self._ready:
            raise NotReadyError(
                f"the {self.cfg.kind} predictor has {self._s.n} usable point(s); it needs at least "
                "3 with distinct capture times"
            )
        if self._theta is None:  # paper, ols, known-g: the solve leaves θ as floats
            self._theta = np.array(self._th)
        return self._theta

    def position(self, t_s: float) -> np.ndarray:
        """(3,) predicted position in C at absolute time ``t_s`` [m]."""
        th = self._require()
        tau = float(t_s) - self.t0
        return np.array(
            [th[0] * tau + th[1], th[2] * tau + th[3], (th[4] * tau + th[5]) * tau + th[6]]
        )

    def velocity(self, t_s: float) -> np.ndarray:
        """(3,) predicted velocity in C at absolute time ``t_s`` [m/s]."""
        th = self._require()
        tau = float(t_s) - self.t0
        return np.array([th[0], th[2], 2 * th[4] * tau + th[5]])

    def time_at_x(self, x_m: float) -> float | None:
        """Absolute time at which x(t) = ``x_m`` (past or future), None if x does not change."""
        th = self._require()
        if abs(th[0]) < 1e-9:
            return None
        result: float | None = self.t0 + (float(x_m) - th[1]) / th[0]
        return result

    def coefficients(self) -> dict[str, list[float]]:
        """``{"x": [a, b], "y": [a, b], "z": [a, b, c]}``, highest power first, τ = t − t0."""
        ax, bx, ay, by, az, bz, cz = self._require().tolist()
        return {"x": [ax, bx], "y": [ay, by], "z": [az, bz, cz]}

    def theta(self) -> np.ndarray:
        """(7,) ``[a_x, b_x, a_y, b_y, a_z, b_z, c_z]`` (copy)."""
        return self._require().copy()

    def parameter_covariance(self) -> np.ndarray:
        """(7, 7) covariance of :meth:`theta`."""
        self._require()
        if self._P is None:
            self._P = self._parameter_covariance()
        return self._P.copy()

    def _cov6(self, t_s: float) -> tuple[float, ...]:
        """Prediction covariance at ``t_s`` as its 6 upper entries (xx, xy, xz, yy, yz, zz)."""
        return self._cov6_at(float(t_s) - self.t0)

    def covariance(self, t_s: float) -> np.ndarray:
        """(3, 3) covariance of :meth:`position` at ``t_s`` [m²]."""
        self._require()
        xx, xy, xz, yy, yz, zz = self._cov6(t_s)
        return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])

    def chi2(self) -> float:
        """χ² of the current fit against the noise model (prior included)."""
        self._require()
        return float(self._chi2)

    def chi2_dof(self) -> int:
        """Degrees of freedom of :meth:`chi2`: 3n less the 7 parameters, plus 1 for a prior on
        a_z (paper, weighted) — known g has 6 parameters, so 3n − 6 too."""
        return 3 * self._s.n - 6

    def _meas_cov(self, pt: Point) -> np.ndarray:
        if pt.cov is not None:
            return pt.cov
        return np.eye(3) * self.cfg.measurement_sigma_m**2

    def _gate_threshold(self) -> float:
        """``gate_chi2``, widened while the gate's σ is the fit's own estimate from few degrees
        of freedom: a residual judged against an estimated scale follows F(3, dof), not χ²₃
        (the ratio of their 0.999 quantiles: 2.9 at dof 8, 1.5 at 20, → 1 for large dof)."""
        if not self.cfg.adaptive_sigma or self._s.n_cov > 0:
            return self.cfg.gate_chi2
        v = self.cfg.measurement_sigma_m**2
        if self._s2_pooled <= v:
            return self.cfg.gate_chi2
        dof = 3 * self._s.n - 4 - self.n_params_z
        return self.cfg.gate_chi2 * f_over_chi2(dof)

    def _remove(self, pt: Point, reason: str) -> None:
        self._add(pt, -1)
        self._points = [q for q in self._points if q is not pt]
        self.rejections.append(Rejection(pt.t_s, pt.p, reason, pt.d2))

    def _early_check(self) -> None:
        self._solve()
        if not self._ready:
            return
        dof = self.chi2_dof()
        if self._chi2 <= chi2_quantile_999(dof):
            return
        best: Point | None = None
        best_chi2 = math.inf
        for q in list(self._points):
            self._add(q, -1)
            self._solve()
            c = self._chi2 if self._ready else math.inf
            self._add(q, +1)
            if c < best_chi2:
                best, best_chi2 = q, c
        if best is not None and self.cfg.adaptive_sigma and self._s.n_cov == 0:
            # σ unknown (no covariances): judge the fit against the scale of the other points,
            # so that a configured σ that is too small does not make every fit "implausible"
            # an F test: the worst point's share of χ² against the others' scale
            self._solve()
            dof_rest = dof - 3
            if dof_rest <= 0:
                return
            scale = max(best_chi2 / dof_rest, 1e-300)
            if (self._chi2 - best_chi2) / scale <= chi2_quantile_999(3) * f_over_chi2(dof_rest):
                return
        if best is not None:
            self._remove(best, "early_outlier")
        self._solve()

    def _reexamine(self) -> None:
        """Fit the consecutive rejected points alone; adopt that fit if it explains more."""
        pending = list(self._pending)
        cand = type(self)(replace(self.cfg, gate=False))
        for q in pending:
            cand.update(q.t_s, q.p, q.cov)
        if not cand.ready:
            return
        inliers = [q for q in self._points if cand._mahalanobis2(q) <= self.cfg.gate_chi2]
        if len(inliers) + len(pending) <= len(self._points):
            self._pending = pending[1:]  # keep a sliding window
            return
        keep = sorted(inliers + pending, key=lambda q: q.t_s)
        dropped = [q for q in self._points if all(q is not k for k in keep)]
        # rebuild from the adopted set (rare event; O(stored points))
        self.rejections = [r for r in self.rejections if all(r.t_s != q.t_s for q in pending)]
        for q in dropped:
            self.rejections.append(Rejection(q.t_s, q.p, "replaced", None))
        self._t0 = keep[0].t_s
        self._s = Sums()
        self._reset_fit_state()
        self._points = []
        self._pending = []
        for q in keep:
            q.W = None
            self._add(q, +1)
            self._points.append(q)
        self._solve()

    def _residual(
        self, pt: Point, th: Sequence[float] | np.ndarray
    ) -> tuple[float, float, float, float]:
        """(τ, the point's residual to the fit θ ``th`` along x, y, z)."""
        t0 = self._t0
        assert t0 is not None  # a fit exists
        tau = pt.t_s - t0
        x, y, z = pt.xyz
        r0 = x - (th[0] * tau + th[1])
        r1 = y - (th[2] * tau + th[3])
        r2 = z - ((th[4] * tau + th[5]) * tau + th[6])
        return tau, r0, r1, r2

    def _distance2(
        self, pt: Point, cov6: tuple[float, ...], r0: float, r1: float, r2: float
    ) -> float:
        """rᵀ (prediction covariance ``cov6`` + the point's) ⁻¹ r: the gate's measure."""
        xx, xy, xz, yy, yz, zz = cov6
        if pt.c6 is not None:
            c = pt.c6
            S = (xx + c[0], xy + c[1], xz + c[2], yy + c[3], yz + c[4], zz + c[5])
        else:
            vx, vy, vz = self._sigma2_gate()
            S = (xx + vx, xy, xz, yy + vy, yz, zz + vz)
        return mahalanobis2_3(S, r0, r1, r2)

    # --- what each fit does its own way (the abstract ones: a fit without them cannot be made)
    def _reset_fit_state(self) -> None:
        """Forget the fit's own state beyond the shared sums (a new throw, a re-examination);
        the closed forms keep none."""
        return None

    def _add_more(self, pt: Point, tau: float, sign: int) -> None:
        """Add (``sign`` +1) or remove (−1) a point in the fit's own state, after the sums; the
        closed forms solve from the sums alone."""
        return None

    @abc.abstractmethod
    def _solve_fit(self, s: Sums, n: float, det_t: float) -> None:
        """Solve the fit from the sums ``s`` (n ≥ 3 points, two distinct times: ``det_t`` =
        n Στ² − (Στ)² > 0); set θ, the covariances, χ² and ``_ready``."""

    @abc.abstractmethod
    def _parameter_covariance(self) -> np.ndarray:
        """(7, 7) covariance of θ, when the solve did not build it."""

    @abc.abstractmethod
    def _cov6_at(self, tau: float) -> tuple[float, ...]:
        """The prediction's covariance at ``τ = t − t0`` as its 6 upper entries."""

    @abc.abstractmethod
    def _sigma2_gate(self) -> tuple[float, float, float]:
        """Per-axis variance of a point without a covariance, for the gate."""

    @abc.abstractmethod
    def _mahalanobis2(self, pt: Point) -> float:
        """The point's squared Mahalanobis distance to the prediction (the gate's measure)."""
