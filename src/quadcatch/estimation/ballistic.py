"""The ballistic predictor of the seed paper (Sec. III-C) and its variants, one interface.

Model (no drag), time ``τ = t − t0`` from the first accepted point::

    x(τ) = a_x τ + b_x,   y(τ) = a_y τ + b_y,   z(τ) = a_z τ² + b_z τ + c_z      (a_z ≈ −g/2)

Kinds (:attr:`PredictorConfig.kind`):

* ``"paper"`` — the paper's gravity-informed normal equations: per axis OLS, for z with λ added to
  the Σ τ⁴ entry and −λ·g/2 to the Σ z τ² entry (λ = 1, g = 9.81)::

      [Στ⁴+λ  Στ³  Στ²] [a_z]   [Σzτ² − λg/2]
      [Στ³    Στ²  Στ ] [b_z] = [Σzτ        ]
      [Στ²    Στ   n  ] [c_z]   [Σz         ]

* ``"ols"`` — the same with λ = 0 (gravity estimated freely; needs three distinct times, else it
  stays not ready rather than returning a degenerate parabola).
* ``"known-g"`` — a_z = −g/2 exactly; z − a_z τ² is fitted by a line.
* ``"weighted"`` — weighted least squares with each measurement's 3×3 covariance (the sensor
  model's, range dependent, correlated across axes in C) and a Gaussian prior
  a_z ~ N(−g/2, σ_az²): the 7×7 information matrix and vector are updated in O(1) per point
  (as moment sums), and once the fit exists it is carried forward by recursive least squares
  (one 3×3 innovation per point, no 7×7 inverse; exactly the batch solution). With
  range-dependent noise this is the efficient (Cramér–Rao) estimator of the linear model.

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

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Any, Final

import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import GRAVITY_M_S2, RIDGE_LAMBDA
from quadcatch.errors import ConfigError, InvalidMeasurement, NotReadyError
from quadcatch.registry import Registry

PREDICTOR_KINDS: Final[tuple[str, ...]] = ("paper", "ols", "known-g", "weighted")
_Z999: Final[float] = 3.090232306167813  # standard normal quantile of 0.999


def chi2_quantile_999(dof: int) -> float:
    """χ² 0.999 quantile (Wilson–Hilferty approximation, within 1 % for dof ≥ 1)."""
    q = _CHI2_999.get(dof)
    if q is None:
        q = _CHI2_999[dof] = _chi2_quantile_999(dof)
    return q


_CHI2_999: dict[int, float] = {}  # chi2_quantile_999's values so far (the early check asks)


def _chi2_quantile_999(dof: int) -> float:
    k = max(int(dof), 1)
    c = 2.0 / (9.0 * k)
    return k * (1.0 - c + _Z999 * math.sqrt(c)) ** 3


@dataclass(frozen=True)
class PredictorConfig:
    """Configuration of :class:`BallisticPredictor` (defaults: the paper's, Sec. III-C).

    Attributes:
        kind: ``"paper"``, ``"ols"``, ``"known-g"`` or ``"weighted"``.
        ridge_lambda: λ of the paper's normal equations (``"paper"`` only; 0 = ``"ols"``).
        gravity_m_s2: g [m/s²].
        measurement_sigma_m: per-axis σ of a measurement without a covariance [m] (≈ the
            D455's σ_z at 2 m).
        prior_sigma_az_m_s2: σ of the weighted fit's prior on a_z around −g/2 [m/s²].
        gate: reject measurements far outside the predicted uncertainty.
        gate_chi2: Mahalanobis² threshold (χ²₃ 0.999 quantile ≈ 16.27).
        gate_reset_after: consecutive rejections that trigger a re-examination.
        early_window: points during which an implausible fit χ² drops its worst point.
        max_stored_points: points kept for re-examination (the running sums keep all).
        max_range_m: a point further than this from C's origin is physically impossible for
            this camera (the D455 ranges ≈ 6 m) and refused (``"out_of_range"``) [m].
        adaptive_sigma: gate points without a covariance on the larger of
            ``measurement_sigma_m`` and the residual scale the fit measures (so a configured σ
            that is too small does not reject good points).
    """

    kind: str = "paper"
    ridge_lambda: float = RIDGE_LAMBDA
    gravity_m_s2: float = GRAVITY_M_S2
    measurement_sigma_m: float = 0.01
    prior_sigma_az_m_s2: float = 0.05
    gate: bool = True
    gate_chi2: float = 16.27
    gate_reset_after: int = 3
    early_window: int = 8
    max_stored_points: int = 256
    max_range_m: float = 20.0
    adaptive_sigma: bool = True

    def __post_init__(self) -> None:
        require(
            self.kind in PREDICTOR_KINDS,
            f"unknown predictor kind {self.kind!r}; choose one of {', '.join(PREDICTOR_KINDS)}",
        )
        require_non_negative("ridge_lambda", self.ridge_lambda)
        require_positive("gravity_m_s2", self.gravity_m_s2)
        require_positive("measurement_sigma_m", self.measurement_sigma_m)
        require_positive("prior_sigma_az_m_s2", self.prior_sigma_az_m_s2)
        require_positive("gate_chi2", self.gate_chi2)
        require(self.gate_reset_after >= 2, "gate_reset_after must be ≥ 2")
        require(self.early_window >= 3, "early_window must be ≥ 3")
        require(self.max_stored_points >= 8, "max_stored_points must be ≥ 8")
        require_positive("max_range_m", self.max_range_m)


@functools.lru_cache(maxsize=256)
def _f_over_chi2(dof: int) -> float:
    """3·F(3, dof)'s 0.999 quantile over χ²₃'s (the gate's widening with an estimated σ)."""
    from scipy.stats import chi2, f

    if dof < 1:
        return 1.0
    return float(3.0 * f.ppf(0.999, 3, dof) / chi2.ppf(0.999, 3))


def _builtin_predictor(kind: str, **overrides: Any) -> BallisticPredictor:
    cfg = PredictorConfig(kind=kind, **overrides)
    if kind == "ols":
        cfg = replace(cfg, ridge_lambda=0.0)
    return BallisticPredictor(cfg)


#: The predictors by name (:data:`PREDICTOR_KINDS`), and a user's by import path
#: (``pkg.module:Class``, instantiated without arguments; see
#: :class:`~quadcatch.estimation.protocols.Predictor`).
PREDICTORS: Registry[Any] = Registry(
    "predictor",
    {k: functools.partial(_builtin_predictor, k) for k in PREDICTOR_KINDS},
    required=("update", "position", "coefficients"),
)


def make_predictor(name: str = "paper", **overrides: Any) -> Any:
    """A predictor of kind ``name`` (``paper``, ``ols``, ``known-g``, ``weighted``) with
    :class:`PredictorConfig` ``overrides``, or a user class by import path.

    Raises:
        ConfigError: an unknown name, or overrides for a user class.
    """
    if name not in PREDICTOR_KINDS and overrides:
        raise ConfigError(
            f"predictor {name!r}: settings {sorted(overrides)} apply to the built-in kinds only"
        )
    return PREDICTORS.create(name, **overrides)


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


class _Point:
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
class _Sums:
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


def _inv3(a: float, b: float, c: float, d: float, e: float, f: float) -> tuple[float, ...] | None:
    """Inverse of the symmetric 3×3 [[a, b, c], [b, d, e], [c, e, f]] as its 6 upper entries
    (pure floats: ~10× faster than numpy at this size), None when singular."""
    A = d * f - e * e
    B = c * e - b * f
    C = b * e - c * d
    det = a * A + b * B + c * C
    if det == 0.0 or not math.isfinite(det):
        return None
    r = 1.0 / det
    return (A * r, B * r, C * r, (a * f - c * c) * r, (b * c - a * e) * r, (a * d - b * b) * r)


def _mahalanobis2_3(S: tuple[float, ...], r0: float, r1: float, r2: float) -> float:
    """rᵀ S⁻¹ r for a symmetric 3×3 S given as its 6 upper entries."""
    inv = _inv3(*S)
    if inv is None:
        return math.inf
    i00, i01, i02, i11, i12, i22 = inv
    return (
        i00 * r0 * r0
        + i11 * r1 * r1
        + i22 * r2 * r2
        + 2.0 * (i01 * r0 * r1 + i02 * r0 * r2 + i12 * r1 * r2)
    )


_AX = np.array([0, 0, 1, 1, 2, 2, 2])  # axis of each parameter of θ
_POW = np.array([1, 0, 1, 0, 2, 1, 0])  # power of τ that multiplies each parameter
_FLAT_INFO = (15 * _AX[:, None] + 5 * _AX[None, :] + _POW[:, None] + _POW[None, :]).ravel()
_FLAT_ETA = 3 * _AX + _POW  # flat indices into the moment arrays M (3, 3, 5) and E (3, 3)


def _H(tau: float) -> np.ndarray:
    H = np.zeros((3, 7))
    H[0, 0] = tau
    H[0, 1] = 1.0
    H[1, 2] = tau
    H[1, 3] = 1.0
    H[2, 4] = tau * tau
    H[2, 5] = tau
    H[2, 6] = 1.0
    return H


class BallisticPredictor:
    """Gravity-informed ballistic fit, refined in O(1) per measurement (paper Sec. III-C).

    Absolute times in and out; coefficients are relative to :attr:`t0`, the time of the first
    accepted point. Fewer than 3 points (or a degenerate time set) → :attr:`ready` is False and
    queries raise :class:`NotReadyError`; :meth:`update` never raises for that.
    """

    def __init__(self, cfg: PredictorConfig | None = None):
        self.cfg = cfg if cfg is not None else PredictorConfig()
        self.reset()

    # --- state ---------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget every point (a new throw)."""
        self._t0: float | None = None
        self._t_last: float | None = None  # the latest time offered (times must increase)
        self._s2_pooled = 0.0  # residual variance over all axes (the adaptive gate's σ²)
        self._s = _Sums()
        self._points: list[_Point] = []
        self._pending: list[_Point] = []
        self._theta: np.ndarray | None = None
        self._th: tuple[float, ...] = ()  # θ as floats (paper, ols, known-g: the gate reads it)
        self._P: np.ndarray | None = None
        self._dirty = True
        self._ready = False
        # weighted: (θ, Λ⁻¹) of the current sums, carried forward by recursive least squares
        self._rls: tuple[np.ndarray, np.ndarray, float] | None = None  # (θ, Λ⁻¹, χ²)
        self._unsummed: list[tuple[_Point, float]] = []  # in the RLS state, not yet in M, E
        self.rejections: list[Rejection] = []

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
        return 2 if self.cfg.kind == "known-g" else 3

    # --- updates -------------------------------------------------------------------------------
    def update(self, t_s: float, p_C_m: Any, cov: Any = None) -> bool:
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
        pt = _Point(t_s, p, c, (x, y, z), c6)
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

    def update_measurement(self, m: Any) -> bool:
        """Convenience: add a :class:`~quadcatch.perception.measurement.Measurement` if valid."""
        if not m.ok:
            return False
        return self.update(m.t_capture_s, m.p_C_m, m.cov_C_m2)

    def _add(self, pt: _Point, sign: int) -> None:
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
        if self.cfg.kind == "weighted":
            if sign > 0 and self._rls is not None and s.n > self.cfg.early_window:
                # Past the early window nothing is removed again (a re-examination rebuilds
                # from scratch), so the recursive state alone carries the fit; the moment sums
                # catch up with these points only if they are ever needed (_catch_up).
                self._rls = self._rls_step(self._rls, tau, pt)
                self._unsummed.append((pt, tau))
            else:
                self._catch_up()
                self._add_moments(pt, tau, sign)
                if sign > 0 and self._rls is not None:
                    self._rls = self._rls_step(self._rls, tau, pt)
                else:
                    self._rls = None  # a removal: the next solve inverts the information again
        self._dirty = True

    def _add_moments(self, pt: _Point, tau: float, sign: int) -> None:
        """The weighted fit's information in moment form: M[a, b, q] += W_ab τ^q, etc."""
        s = self._s
        if pt.W is None:
            if pt.c6 is not None:
                inv = _inv3(*pt.c6)
                if inv is None:
                    raise ValueError(f"measurement covariance is singular: {pt.cov!r}")
                i00, i01, i02, i11, i12, i22 = inv
                pt.W = np.array([[i00, i01, i02], [i01, i11, i12], [i02, i12, i22]])
            else:
                pt.W = np.eye(3) / self.cfg.measurement_sigma_m**2
        t2 = tau * tau
        tp = np.array([1.0, tau, t2, t2 * tau, t2 * t2])
        Wp = pt.W @ pt.p
        if sign < 0:
            tp = -tp
        s.M += pt.W[:, :, None] * tp
        s.E += Wp[:, None] * tp[:3]
        s.pwp += sign * float(pt.p @ Wp)

    def _catch_up(self) -> None:
        """Fold the points carried only by the recursive state into the moment sums."""
        for q, tau in self._unsummed:
            self._add_moments(q, tau, +1)
        self._unsummed.clear()

    def _rls_step(
        self, state: tuple[np.ndarray, np.ndarray, float], tau: float, pt: _Point
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """One recursive-least-squares (information-filter) step: the exact weighted solution
        with one more point, without inverting the 7×7 information matrix again. The fit's χ²
        grows by the innovation's Mahalanobis² rᵀ S⁻¹ r (the RLS identity)."""
        theta, P, chi2 = state
        cache = pt.gate_cache
        if cache is not None and cache[0] is state:
            _, H, PHt, HPH = cache
        else:
            H = _H(tau)
            PHt = P @ H.T
            HPH = H @ PHt
        S = HPH + self._meas_cov(pt)
        (a, b, c), (_, d, e), (_, _, f) = S.tolist()
        inv = _inv3(a, b, c, d, e, f)
        if inv is None:
            raise ValueError("singular innovation covariance")
        i00, i01, i02, i11, i12, i22 = inv
        K = PHt @ np.array([[i00, i01, i02], [i01, i11, i12], [i02, i12, i22]])
        r = pt.p - H @ theta
        r0, r1, r2 = r.tolist()
        chi2 += (
            i00 * r0 * r0
            + i11 * r1 * r1
            + i22 * r2 * r2
            + 2.0 * (i01 * r0 * r1 + i02 * r0 * r2 + i12 * r1 * r2)
        )
        return theta + K @ r, P - K @ PHt.T, chi2

    # --- the solve -----------------------------------------------------------------------------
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
        kind = self.cfg.kind
        g = self.cfg.gravity_m_s2
        if kind == "weighted":
            if self._rls is None:
                self._catch_up()
                w_prior = 1.0 / self.cfg.prior_sigma_az_m_s2**2
                eta = s.E.take(_FLAT_ETA)
                eta[4] += -0.5 * g * w_prior
                info = s.M.take(_FLAT_INFO).reshape(7, 7)
                info[4, 4] += w_prior
                try:
                    P0 = np.linalg.inv(info)
                except np.linalg.LinAlgError:
                    return
                P0 = (P0 + P0.T) * 0.5
                theta = P0 @ eta
                # χ² of the fit (measurements + prior), at the minimiser θᵀ Λ θ = θᵀ η
                chi2 = s.pwp - float(theta @ eta) + w_prior * (0.5 * g) ** 2
                self._rls = (theta, P0, chi2)
            else:
                theta, P0, chi2 = self._rls
            dof = 3 * s.n - 6
            scale = max(1.0, chi2 / dof) if (s.n >= 6 and dof > 0) else 1.0
            P = P0 * scale if scale != 1.0 else P0
            self._theta, self._P, self._chi2, self._wscale = theta, P, chi2, scale
            self._ready = True
            return
        # the sums as locals (the same expressions, fewer attribute reads)
        s1, s2, s3, s4 = s.s1, s.s2, s.s3, s.s4
        sx, sxt, sxx, sy, syt, syy = s.sx, s.sxt, s.sxx, s.sy, s.syt, s.syy
        sz, szt, sztt, szz = s.sz, s.szt, s.sztt, s.szz
        ax = (n * sxt - s1 * sx) / det_t
        bx = (s2 * sx - s1 * sxt) / det_t
        ay = (n * syt - s1 * sy) / det_t
        by = (s2 * sy - s1 * syt) / det_t
        lin = (n / det_t, -s1 / det_t, s2 / det_t)  # (A⁻¹)₀₀, ₀₁, ₁₁ of [[Στ², Στ], [Στ, n]]
        lam = 0.0
        if kind == "known-g":
            az = -0.5 * g
            zs = sz - az * s2  # Σ (z − a_z τ²)
            zts = szt - az * s3
            bz = (n * zts - s1 * zs) / det_t
            cz = (s2 * zs - s1 * zts) / det_t
            zinv: tuple[float, ...] = (0.0, 0.0, 0.0, lin[0], lin[1], lin[2])
        else:
            lam = self.cfg.ridge_lambda if kind == "paper" else 0.0
            inv = _inv3(s4 + lam, s3, s2, s2, s1, n)
            if inv is None:
                return
            if lam == 0.0:
                det = s4 * (s2 * n - s1 * s1) - s3 * (s3 * n - s1 * s2) + s2 * (s3 * s1 - s2 * s2)
                if det <= 1e-10 * s4 * s2 * n:  # fewer than three distinct times
                    return
            zinv = inv
            r0, r1, r2 = sztt - lam * 0.5 * g, szt, sz
            i00, i01, i02, i11, i12, i22 = inv
            az = i00 * r0 + i01 * r1 + i02 * r2
            bz = i01 * r0 + i11 * r1 + i12 * r2
            cz = i02 * r0 + i12 * r1 + i22 * r2
        self._th = (ax, bx, ay, by, az, bz, cz)  # θ as an array only when asked (_require)
        # residual sums of squares per axis (the data part, without the ridge's pseudo-point)
        rss_x = sxx - 2 * (ax * sxt + bx * sx) + ax * ax * s2 + 2 * ax * bx * s1 + bx * bx * n
        rss_y = syy - 2 * (ay * syt + by * sy) + ay * ay * s2 + 2 * ay * by * s1 + by * by * n
        rss_z = (
            szz
            - 2 * (az * sztt + bz * szt + cz * sz)
            + az * az * s4
            + 2 * az * bz * s3
            + (bz * bz + 2 * az * cz) * s2
            + 2 * bz * cz * s1
            + cz * cz * n
        )
        # max(r, 0.0) and max(σ², v) spelt out as max evaluates them (NaN and −0.0 alike)
        rx = 0.0 if 0.0 > rss_x else rss_x
        ry = 0.0 if 0.0 > rss_y else rss_y
        rz = 0.0 if 0.0 > rss_z else rss_z
        m = s.n
        n_cov = s.n_cov
        if n_cov > 0:  # _sigma2_model
            mx, my, mz = s.vx / n_cov, s.vy / n_cov, s.vz / n_cov
            mx = 1e-12 if 1e-12 > mx else mx
            my = 1e-12 if 1e-12 > my else my
            mz = 1e-12 if 1e-12 > mz else mz
        else:
            mx = my = mz = self.cfg.measurement_sigma_m**2
        gx, gy, gz = mx, my, mz
        npz = 2 if kind == "known-g" else 3  # n_params_z
        if m >= 5:  # p_axis + 3 for x and y (2 parameters each)
            v = rx / (m - 2)
            gx = v if v > gx else gx
            v = ry / (m - 2)
            gy = v if v > gy else gy
        if m >= npz + 3:
            v = rz / (m - npz)
            gz = v if v > gz else gz
        dof_pool = 3 * m - 4 - npz
        pooled = self._s2_pooled = (rx + ry + rz) / dof_pool if dof_pool > 0 else 0.0
        if n_cov == 0 and self.cfg.adaptive_sigma:  # σ unknown: the data's scale, pooled
            gx = pooled if pooled > gx else gx
            gy = pooled if pooled > gy else gy
            gz = pooled if pooled > gz else gz
        if lam > 0:
            rz += lam * (az + 0.5 * g) ** 2
        self._lin = lin
        self._zinv = zinv
        self._sig2 = [gx, gy, gz]
        self._P = None  # built on request (parameter_covariance)
        self._chi2 = rx / mx + ry / my + rz / mz
        self._ready = True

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

    # --- queries -------------------------------------------------------------------------------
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
        return self.t0 + (float(x_m) - th[1]) / th[0]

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
            l00, l01, l11 = self._lin
            L = np.array([[l00, l01], [l01, l11]])
            i00, i01, i02, i11, i12, i22 = self._zinv
            Z = np.array([[i00, i01, i02], [i01, i11, i12], [i02, i12, i22]])
            P = np.zeros((7, 7))
            P[0:2, 0:2] = self._sig2[0] * L
            P[2:4, 2:4] = self._sig2[1] * L
            P[4:7, 4:7] = self._sig2[2] * Z
            self._P = P
        return self._P.copy()

    def _cov6(self, t_s: float) -> tuple[float, ...]:
        """Prediction covariance at ``t_s`` as its 6 upper entries (xx, xy, xz, yy, yz, zz)."""
        return self._cov6_at(float(t_s) - self.t0)

    def _cov6_at(self, tau: float) -> tuple[float, ...]:
        """:meth:`_cov6` at ``τ = t − t0``."""
        if self.cfg.kind == "weighted":
            assert self._P is not None
            H = _H(tau)
            (a, b, c), (_, d, e), (_, _, f) = (H @ self._P @ H.T).tolist()
            return (a, b, c, d, e, f)
        l00, l01, l11 = self._lin
        lin = l00 * tau * tau + 2 * l01 * tau + l11
        i00, i01, i02, i11, i12, i22 = self._zinv
        t2 = tau * tau
        zq = i00 * t2 * t2 + i11 * t2 + i22 + 2 * (i01 * t2 * tau + i02 * t2 + i12 * tau)
        return (self._sig2[0] * lin, 0.0, 0.0, self._sig2[1] * lin, 0.0, self._sig2[2] * zq)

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
        n = self._s.n
        if self.cfg.kind == "known-g":
            return 3 * n - 6
        if self.cfg.kind == "ols":
            return 3 * n - 7
        return 3 * n - 6  # paper / weighted: the prior acts as one more observation

    # --- gating --------------------------------------------------------------------------------
    def _meas_cov(self, pt: _Point) -> np.ndarray:
        if pt.cov is not None:
            return pt.cov
        return np.eye(3) * self.cfg.measurement_sigma_m**2

    def _gate_threshold(self) -> float:
        """``gate_chi2``, widened while the gate's σ is the fit's own estimate from few degrees
        of freedom: a residual judged against an estimated scale follows F(3, dof), not χ²₃
        (the ratio of their 0.999 quantiles: 2.9 at dof 8, 1.5 at 20, → 1 for large dof)."""
        if not self.cfg.adaptive_sigma or self._s.n_cov > 0 or self.cfg.kind == "weighted":
            return self.cfg.gate_chi2
        v = self.cfg.measurement_sigma_m**2
        if self._s2_pooled <= v:
            return self.cfg.gate_chi2
        dof = 3 * self._s.n - 4 - self.n_params_z
        return self.cfg.gate_chi2 * _f_over_chi2(dof)

    def _sigma2_gate(self) -> tuple[float, float, float]:
        """Per-axis variance of a point without a covariance, for the gate: the configured σ²,
        or — with ``adaptive_sigma`` — the fit's residual variance where that is larger."""
        v = self.cfg.measurement_sigma_m**2
        if not self.cfg.adaptive_sigma or self._s.n_cov > 0:
            return (v, v, v)
        if self.cfg.kind == "weighted":
            k = max(1.0, self._wscale)
            return (v * k, v * k, v * k)
        sig2 = self._sig2
        pooled = self._s2_pooled  # all axes together: usable from the 3rd point
        return (max(v, sig2[0], pooled), max(v, sig2[1], pooled), max(v, sig2[2], pooled))

    def _mahalanobis2(self, pt: _Point) -> float:
        if self.cfg.kind == "weighted":
            th = self._require().tolist()
        else:
            self._solve()
            th = self._th if self._ready else self._require().tolist()  # (raises)
        t0 = self._t0
        assert t0 is not None  # a fit exists
        tau = pt.t_s - t0
        x, y, z = pt.xyz
        r0 = x - (th[0] * tau + th[1])
        r1 = y - (th[2] * tau + th[3])
        r2 = z - ((th[4] * tau + th[5]) * tau + th[6])
        if self.cfg.kind == "weighted" and self._rls is not None:
            assert self._P is not None
            H = _H(tau)
            PHt = self._P @ H.T
            HPH = H @ PHt
            (xx, xy, xz), (_, yy, yz), (_, _, zz) = HPH.tolist()
            if self._wscale != 1.0:
                k = 1.0 / self._wscale
                PHt, HPH = PHt * k, HPH * k
            pt.gate_cache = (self._rls, H, PHt, HPH)
        else:
            xx, xy, xz, yy, yz, zz = self._cov6_at(tau)
        if pt.c6 is not None:
            c = pt.c6
            S = (xx + c[0], xy + c[1], xz + c[2], yy + c[3], yz + c[4], zz + c[5])
        else:
            vx, vy, vz = self._sigma2_gate()
            S = (xx + vx, xy, xz, yy + vy, yz, zz + vz)
        return _mahalanobis2_3(S, r0, r1, r2)

    def _remove(self, pt: _Point, reason: str) -> None:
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
        best: _Point | None = None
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
            if (self._chi2 - best_chi2) / scale <= chi2_quantile_999(3) * _f_over_chi2(dof_rest):
                return
        if best is not None:
            self._remove(best, "early_outlier")
        self._solve()

    def _reexamine(self) -> None:
        """Fit the consecutive rejected points alone; adopt that fit if it explains more."""
        pending = list(self._pending)
        cand = BallisticPredictor(replace(self.cfg, gate=False))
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
        self._s = _Sums()
        self._rls = None
        self._unsummed = []
        self._points = []
        self._pending = []
        for q in keep:
            q.W = None
            self._add(q, +1)
            self._points.append(q)
        self._solve()
