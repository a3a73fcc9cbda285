"""Catch-point selection (seed paper Sec. III-D1): where on the predicted trajectory to catch.

Each method takes the prediction (anything with ``ready``, ``t0`` and ``coefficients()`` like
:class:`~quadcatch.estimation.ballistic.BallisticPredictor`) and the current time, and returns a
:class:`CatchTarget` — a position in C and the time of arrival, or a falsy result with a reason.
Only the future counts, up to the end of the search horizon (:class:`SearchHorizon`): the object
reaching the robot's body plane, the ground, or a maximum time ahead, whichever comes first.

1. :class:`PlaneIntersection` — x_pred(t) = x_offset (0.25 m): t = (x_offset − b_x)/a_x.
2. :class:`MinDistanceToCenter` — the point closest to the nominal centre between the front feet.
   Along the parabola the squared distance is a quartic in τ; its minimum over the horizon is at
   a real root of the cubic derivative or at an end of the interval — evaluated exactly.
3. :class:`GmmMaxLikelihood` — the point of highest likelihood under a mixture of catch positions
   (:class:`~quadcatch.catching.reach_gmm.ReachGmm`). One component: maximum likelihood =
   minimum Mahalanobis distance, the same quartic argument, exact. Several: a dense search over
   the horizon, then bounded refinement around the best local maxima.

Reasons of a falsy target: ``"not_ready"`` (no prediction yet), ``"moving_away"`` (x not
decreasing towards the robot), ``"already_past"`` (the relevant point is behind ``t_now``),
``"never_in_reach"`` (the object hits the ground / leaves the horizon before, or is never close
enough).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
import numpy.typing as npt

from quadcatch.config import require, require_positive
from quadcatch.conventions import CATCH_METHODS, X_OFFSET_M
from quadcatch.errors import ConfigError
from quadcatch.estimation.protocols import Predictor
from quadcatch.registry import Registry

if TYPE_CHECKING:
    from quadcatch.catching.reach_gmm import ReachGmm

#: Front-hip height above the ground in the kneeling pose [m] (SIM-NOTES; the simulator passes
#: its own value through :class:`SearchHorizon`).
DEFAULT_GROUND_Z_C_M = -0.588
METHODS: tuple[str, ...] = CATCH_METHODS
_POWERS_0_4 = np.arange(5.0)


@dataclass(frozen=True)
class CatchTarget:
    """A catch point, or why there is none (falsy).

    Attributes:
        position_m: (3,) target in C [m], ``None`` when not found.
        t_s: absolute time of arrival at it [s], ``None`` when not found.
        reason: ``None`` when found, else ``"not_ready"``, ``"moving_away"``,
            ``"already_past"`` or ``"never_in_reach"``.
        score: the method's objective at the target (distance [m], log-likelihood, or 0).
    """

    position_m: np.ndarray | None
    t_s: float | None
    reason: str | None = None
    score: float | None = None

    def __bool__(self) -> bool:
        return self.position_m is not None

    @classmethod
    def none(cls, reason: str) -> CatchTarget:
        return cls(None, None, reason)


@dataclass(frozen=True)
class SearchHorizon:
    """Where the search for a catch point stops.

    Attributes:
        body_plane_x_m: the robot's body plane, x in C [m] (C's origin is at the front hips).
        ground_z_m: the ground, z in C [m].
        max_time_s: at most this far ahead of ``t_now`` [s].
    """

    body_plane_x_m: float = 0.0
    ground_z_m: float = DEFAULT_GROUND_Z_C_M
    max_time_s: float = 1.0

    def __post_init__(self) -> None:
        require_positive("max_time_s", self.max_time_s)
        require(
            math.isfinite(self.body_plane_x_m) and math.isfinite(self.ground_z_m),
            "body_plane_x_m and ground_z_m must be finite",
        )


class Selector(Protocol):
    def select(self, pred: Predictor, t_now_s: float) -> CatchTarget: ...


class _Traj:
    """r(τ) = P2 τ² + P1 τ + P0 in C, τ from t0: the coefficients as floats (``p0``, ``p1``,
    ``p2``, what the exact methods compute with) and, made on first use, as arrays (``P0``...,
    for the vectorised search of a mixture)."""

    __slots__ = ("_arrays", "p0", "p1", "p2", "t0")

    def __init__(
        self,
        t0: float,
        p0: tuple[float, float, float],
        p1: tuple[float, float, float],
        p2: tuple[float, float, float],
    ) -> None:
        self.t0 = t0
        self.p0, self.p1, self.p2 = p0, p1, p2
        self._arrays: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _arr(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._arrays is None:
            self._arrays = (np.array(self.p0), np.array(self.p1), np.array(self.p2))
        return self._arrays

    @property
    def P0(self) -> np.ndarray:
        return self._arr()[0]

    @property
    def P1(self) -> np.ndarray:
        return self._arr()[1]

    @property
    def P2(self) -> np.ndarray:
        return self._arr()[2]

    def at(self, tau: npt.ArrayLike) -> np.ndarray:
        tau = np.asarray(tau, dtype=float)
        result: np.ndarray = (tau[..., None] * self.P2 + self.P1) * tau[..., None] + self.P0
        return result

    def point(self, tau: float) -> np.ndarray:
        """r(τ) at one τ, (3,) — :meth:`at` in plain floats (the same operations per axis)."""
        p0, p1, p2 = self.p0, self.p1, self.p2
        return np.array([(tau * p2[i] + p1[i]) * tau + p0[i] for i in range(3)])


def _trajectory(pred: Predictor) -> _Traj | None:
    if not pred.ready:
        return None
    c = pred.coefficients()
    ax, bx = c["x"]
    ay, by = c["y"]
    az, bz, cz = c["z"]
    return _Traj(
        float(pred.t0),
        (float(bx), float(by), float(cz)),
        (float(ax), float(ay), float(bz)),
        (0.0, 0.0, float(az)),
    )


def _search(
    pred: Predictor, t_now_s: float, h: SearchHorizon
) -> tuple[_Traj, float, float] | CatchTarget:
    """The trajectory and its search window [τ_now, τ_end], or a falsy target with its reason
    (every selector starts here). A time that is not finite (NaN, ±inf) is refused:
    ``"bad_time"``."""
    if not math.isfinite(t_now_s):
        return CatchTarget.none("bad_time")
    tr = _trajectory(pred)
    if tr is None:
        return CatchTarget.none("not_ready")
    w = _window(tr, t_now_s, h)
    if isinstance(w, CatchTarget):
        return w
    return tr, w[0], w[1]


def _window(tr: _Traj, t_now_s: float, h: SearchHorizon) -> tuple[float, float] | CatchTarget:
    """[τ_now, τ_end] of the search, or a falsy target with its reason."""
    tau_now = float(t_now_s) - tr.t0
    ax, bx = tr.p1[0], tr.p0[0]
    if ax >= -1e-9:
        return CatchTarget.none("moving_away")
    tau_body = (h.body_plane_x_m - bx) / ax
    if tau_body <= tau_now:
        return CatchTarget.none("already_past")
    az, bz, cz = tr.p2[2], tr.p1[2], tr.p0[2] - h.ground_z_m
    z_now = (az * tau_now + bz) * tau_now + cz
    if z_now <= 0:
        return CatchTarget.none("already_past")
    tau_ground = math.inf
    if abs(az) > 1e-12:
        disc = bz * bz - 4 * az * cz
        if disc >= 0:
            sq = math.sqrt(disc)
            roots = [r for r in ((-bz - sq) / (2 * az), (-bz + sq) / (2 * az)) if r > tau_now]
            if roots:
                tau_ground = min(roots)
    elif bz < 0:
        tau_ground = -cz / bz
    tau_end = min(tau_body, tau_ground, tau_now + h.max_time_s)
    return tau_now, tau_end


def _real_roots_cubic(a: float, b: float, c: float, d: float) -> list[float]:
    """Real roots of a t³ + b t² + c t + d (closed form; degenerates to quadratic/linear)."""
    scale = max(abs(a), abs(b), abs(c), abs(d))
    if scale == 0.0:
        return []
    if abs(a) <= 1e-14 * scale:
        if abs(b) <= 1e-14 * scale:
            return [] if abs(c) <= 1e-14 * scale else [-d / c]
        disc = c * c - 4 * b * d
        if disc < 0:
            return []
        sq = math.sqrt(disc)
        q = -0.5 * (c + math.copysign(sq, c))
        roots = [q / b]
        if q != 0.0:
            roots.append(d / q)
        return roots
    # depressed cubic t = x − b/(3a):  x³ + p x + q = 0
    b, c, d = b / a, c / a, d / a
    shift = b / 3.0
    p = c - b * b / 3.0
    q = 2.0 * b * b * b / 27.0 - b * c / 3.0 + d
    disc = (q / 2.0) ** 2 + (p / 3.0) ** 3
    tol = 1e-12 * max((q / 2.0) ** 2, abs(p / 3.0) ** 3, 1e-300)
    if disc > tol:  # one real root (Cardano)
        sq = math.sqrt(disc)
        u = -q / 2.0 + sq
        v = -q / 2.0 - sq
        x = math.copysign(abs(u) ** (1 / 3), u) + math.copysign(abs(v) ** (1 / 3), v)
        roots = [x - shift]
    elif p >= 0.0 or p * math.sqrt(-p / 3.0) == 0.0:  # a triple root (or p underflows)
        roots = [math.copysign(abs(q) ** (1 / 3), -q) - shift]
    else:  # three real roots (two may coincide): the trigonometric form
        r = 2.0 * math.sqrt(-p / 3.0)
        arg = max(-1.0, min(1.0, 3.0 * q / (p * r)))
        phi = math.acos(arg) / 3.0
        roots = [r * math.cos(phi - 2.0 * math.pi * k / 3.0) - shift for k in range(3)]
    # one Newton step each polishes the closed form (kept only if it improves the residual)
    out = []
    for t in roots:
        f = ((t + b) * t + c) * t + d
        df = (3 * t + 2 * b) * t + c
        if df != 0.0:
            t2 = t - f / df
            if abs(((t2 + b) * t2 + c) * t2 + d) < abs(f):
                t = t2
        out.append(t)
    return out


def _dot3(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> float:
    """a · b of two 3-sequences of floats, in ``np.dot``'s order (bit for bit)."""
    return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]


def _min_quadratic_form(
    tr: _Traj, center: Sequence[float] | np.ndarray, M: np.ndarray | None, lo: float, hi: float
) -> tuple[float, float]:
    """argmin over τ ∈ [lo, hi] of q(τ) = (r(τ) − c)ᵀ M (r(τ) − c), exactly: q is a quartic, so
    its minimum is at a real root of the cubic q' or at an end. Returns (τ*, q(τ*)).

    ``M = None`` is the identity (the distance itself). The quartic's coefficients in plain
    floats; a general M multiplies the three vectors in one batched matrix–vector product (the
    same products as one at a time)."""
    c0, c1, c2 = center
    p0, p1, p2 = tr.p0, tr.p1, tr.p2
    P0 = (p0[0] - c0, p0[1] - c1, p0[2] - c2)
    if M is None:
        MP2, MP1, MP0 = p2, p1, P0
    else:
        MP2, MP1, MP0 = (M @ np.array((p2, p1, P0)).reshape(3, 3, 1)).reshape(3, 3).tolist()
    a4 = _dot3(p2, MP2)
    a3 = 2.0 * _dot3(p1, MP2)
    a2 = _dot3(p1, MP1) + 2.0 * _dot3(P0, MP2)
    a1 = 2.0 * _dot3(P0, MP1)
    a0 = _dot3(P0, MP0)
    cands = [lo, hi]
    cands += [r for r in _real_roots_cubic(4 * a4, 3 * a3, 2 * a2, a1) if lo < r < hi]
    best_t, best_q = lo, math.inf
    for t in cands:
        q = (((a4 * t + a3) * t + a2) * t + a1) * t + a0
        if q < best_q:
            best_t, best_q = t, q
    return best_t, max(best_q, 0.0)


class PlaneIntersection:
    """Catch where the object crosses the plane x = ``x_offset_m`` (paper method 1)."""

    name = "plane"

    def __init__(self, x_offset_m: float = X_OFFSET_M, horizon: SearchHorizon | None = None):
        require(math.isfinite(x_offset_m), f"x_offset_m must be finite, got {x_offset_m!r}")
        self.x_offset_m = float(x_offset_m)
        self.horizon = horizon if horizon is not None else SearchHorizon()
        require(
            self.x_offset_m > self.horizon.body_plane_x_m,
            f"x_offset_m ({x_offset_m}) must lie in front of the body plane "
            f"({self.horizon.body_plane_x_m})",
        )

    def select(self, pred: Predictor, t_now_s: float) -> CatchTarget:
        found = _search(pred, t_now_s, self.horizon)
        if isinstance(found, CatchTarget):
            return found
        tr, lo, hi = found
        tau = (self.x_offset_m - tr.p0[0]) / tr.p1[0]
        if tau < lo:
            return CatchTarget.none("already_past")
        if tau > hi:
            return CatchTarget.none("never_in_reach")
        return CatchTarget(tr.point(tau), float(tr.t0 + tau), None, 0.0)


class MinDistanceToCenter:
    """Catch at the trajectory's closest future point to ``center_m`` (paper method 2).

    Args:
        center_m: the nominal centre between the front feet, in C [m]
            (:attr:`quadcatch.robot.workspace.Workspace.nominal_center_C`).
        horizon: the search horizon.
        max_distance_m: a closest approach farther than this is ``"never_in_reach"``
            (``None``: no limit).
    """

    name = "min-distance"

    def __init__(
        self,
        center_m: npt.ArrayLike,
        horizon: SearchHorizon | None = None,
        max_distance_m: float | None = None,
    ):
        c = np.asarray(center_m, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ConfigError(f"center_m must be 3 finite numbers in C [m], got {center_m!r}")
        if max_distance_m is not None:
            require_positive("max_distance_m", max_distance_m)
        self.center_m = c
        self._center = tuple(c.tolist())
        self.horizon = horizon if horizon is not None else SearchHorizon()
        self.max_distance_m = max_distance_m

    def select(self, pred: Predictor, t_now_s: float) -> CatchTarget:
        found = _search(pred, t_now_s, self.horizon)
        if isinstance(found, CatchTarget):
            return found
        tr, lo, hi = found
        tau, q = _min_quadratic_form(tr, self._center, None, lo, hi)
        d = math.sqrt(q)
        if self.max_distance_m is not None and d > self.max_distance_m:
            return CatchTarget.none("never_in_reach")
        return CatchTarget(tr.point(tau), float(tr.t0 + tau), None, d)


class GmmMaxLikelihood:
    """Catch at the future point of highest likelihood under ``gmm`` (paper method 3).

    Args:
        gmm: the mixture of catch positions in C.
        horizon: the search horizon.
        min_logpdf: a best log-likelihood below this is ``"never_in_reach"`` (``None``: no
            limit).
        n_dense: samples of the dense search (several components).
        n_refine: samples per refinement pass around each candidate peak.
    """

    name = "gmm"

    def __init__(
        self,
        gmm: ReachGmm,
        horizon: SearchHorizon | None = None,
        min_logpdf: float | None = None,
        n_dense: int = 48,
        n_refine: int = 12,
    ):
        require(n_dense >= 8 and n_refine >= 4, "n_dense must be ≥ 8 and n_refine ≥ 4")
        self.gmm = gmm
        self.horizon = horizon if horizon is not None else SearchHorizon()
        self.min_logpdf = min_logpdf
        self.n_dense = int(n_dense)
        self.n_refine = int(n_refine)
        self._u_dense = np.linspace(0.0, 1.0, self.n_dense)
        self._u_refine = np.linspace(0.0, 1.0, self.n_refine)
        if gmm.n_components == 1:
            self._precision = np.linalg.inv(gmm.covariances[0])
            self._mean = tuple(np.asarray(gmm.means[0], dtype=float).tolist())

    def select(self, pred: Predictor, t_now_s: float) -> CatchTarget:
        found = _search(pred, t_now_s, self.horizon)
        if isinstance(found, CatchTarget):
            return found
        tr, lo, hi = found
        if self.gmm.n_components == 1:
            # one component: maximum likelihood = minimum Mahalanobis² q, and lp = c − q / 2
            tau, q = _min_quadratic_form(tr, self._mean, self._precision, lo, hi)
            p = tr.point(tau)
            lp = float(self.gmm.log_norm[0]) - 0.5 * q
        else:
            tau, lp = self._search(tr, lo, hi)
            p = tr.point(tau)
        if self.min_logpdf is not None and lp < self.min_logpdf:
            return CatchTarget.none("never_in_reach")
        return CatchTarget(p, float(tr.t0 + tau), None, lp)

    def _search(self, tr: _Traj, lo: float, hi: float) -> tuple[float, float]:
        """(τ*, log-likelihood there) for several components.

        The mixture is evaluated along the parabola through each component's Mahalanobis
        quartic (:meth:`ReachGmm.quartics_along`), exact and cheaper than forming points:
        ``lp(τ) = logsumexp_k(c_k − ½ q_k(τ))``. The candidates are the dense samples' local
        maxima (ends included) and each component's own peak along the path (:meth:`_peak`,
        exact), so that a peak narrower than the dense step is not missed. *Every* candidate is
        refined on a grid a dense step either side (vectorised; keeping only the best two could
        leave both on one peak and miss a neighbouring, slightly higher one), and the best
        refined sample is polished by :meth:`_newton`."""
        Q, log_norm = self.gmm.quartics_along(tr.P0, tr.P1, tr.P2)
        Qh = -0.5 * Q

        def lp_at(taus: np.ndarray) -> np.ndarray:
            comp = (taus.reshape(-1, 1) ** _POWERS_0_4) @ Qh
            comp += log_norm
            mx = comp.max(axis=1)
            comp -= mx[:, None]
            result: np.ndarray = (mx + np.log(np.exp(comp).sum(axis=1))).reshape(taus.shape)
            return result

        taus = lo + (hi - lo) * self._u_dense
        lp = lp_at(taus)
        is_max = np.ones(lp.shape, dtype=bool)
        is_max[1:] &= lp[1:] >= lp[:-1]
        is_max[:-1] &= lp[:-1] >= lp[1:]
        qh = Qh.T.tolist()
        top = np.concatenate([taus[is_max], [self._peak(c, lo, hi) for c in qh]])
        step = (hi - lo) / (self.n_dense - 1)
        a = np.maximum(top - step, lo)
        b = np.minimum(top + step, hi)
        grid = a[:, None] + (b - a)[:, None] * self._u_refine[None, :]
        vals = lp_at(grid)
        k, j = (int(v) for v in np.unravel_index(int(np.argmax(vals)), vals.shape))
        # Newton may leave the refined window: its best sample can sit on the window's edge
        t = float(grid[k, j])
        h = float(grid[k, 1] - grid[k, 0])
        return self._newton(qh, log_norm.tolist(), t, max(lo, t - 2 * h), min(hi, t + 2 * h))

    @staticmethod
    def _peak(c: list[float], lo: float, hi: float) -> float:
        """argmax over [lo, hi] of one component's −½ q(τ) = Σ c_p τ^p, exactly: a real root of
        its cubic derivative or an end."""
        ts = [lo, hi]
        ts += [r for r in _real_roots_cubic(4 * c[4], 3 * c[3], 2 * c[2], c[1]) if lo < r < hi]
        vals = [c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * c[4]))) for t in ts]
        return ts[vals.index(max(vals))]

    @staticmethod
    def _newton(
        qh: list[list[float]], log_norm: list[float], t: float, t_lo: float, t_hi: float
    ) -> tuple[float, float]:
        """Safeguarded Newton on lp'(τ) = 0 inside [t_lo, t_hi] from the best refined sample.

        With a_k = −½ q_k'(τ), b_k = −½ q_k''(τ) and responsibilities r_k:
        lp' = Σ r_k a_k and lp'' = Σ r_k (a_k² + b_k) − lp'². A step is kept only if it raises
        lp, so the result is never worse than the sample; plain floats, since K is small and
        numpy's per-call overhead would dominate."""

        def lp_g_h(t: float) -> tuple[float, float, float]:
            comps, a_s, b_s = [], [], []
            for (c0, c1, c2, c3, c4), ln in zip(qh, log_norm, strict=True):
                comps.append(ln + c0 + t * (c1 + t * (c2 + t * (c3 + t * c4))))
                a_s.append(c1 + t * (2 * c2 + t * (3 * c3 + t * 4 * c4)))
                b_s.append(2 * c2 + t * (6 * c3 + t * 12 * c4))
            mx = max(comps)
            es = [math.exp(c - mx) for c in comps]
            tot = sum(es)
            g = sum(e * a for e, a in zip(es, a_s, strict=True)) / tot
            h = sum(e * (a * a + b) for e, a, b in zip(es, a_s, b_s, strict=True)) / tot - g * g
            return mx + math.log(tot), g, h

        best_lp, g, h = lp_g_h(t)
        for _ in range(6):
            # Newton where concave, else half-way towards the bracket's end uphill
            t_new = t - g / h if h < 0 else 0.5 * (t + (t_hi if g > 0 else t_lo))
            t_new = min(t_hi, max(t_lo, t_new))
            lp_new, g_new, h_new = lp_g_h(t_new)
            for _ in range(4):  # backtrack an overshooting step
                if lp_new > best_lp:
                    break
                t_new = 0.5 * (t + t_new)
                lp_new, g_new, h_new = lp_g_h(t_new)
            if lp_new <= best_lp:
                break
            if abs(t_new - t) < 1e-12:
                t, best_lp = t_new, lp_new
                break
            t, best_lp, g, h = t_new, lp_new, g_new, h_new
        return t, best_lp


def search_horizon(ground_z_C_m: float | None = None) -> SearchHorizon:
    """The search horizon ending at the floor's height in C (``None``: the default)."""
    return (
        SearchHorizon() if ground_z_C_m is None else SearchHorizon(ground_z_m=float(ground_z_C_m))
    )


def _min_distance(
    center_m: npt.ArrayLike | None = None, horizon: SearchHorizon | None = None, **_: object
) -> MinDistanceToCenter:
    if center_m is None:
        raise ConfigError("min-distance needs center_m, the nominal centre between the feet")
    return MinDistanceToCenter(center_m=center_m, horizon=horizon)


def _gmm(
    gmm: ReachGmm | None = None, horizon: SearchHorizon | None = None, **_: object
) -> GmmMaxLikelihood:
    if gmm is None:
        raise ConfigError("gmm needs a fitted ReachGmm (ReachGmm.load(path))")
    return GmmMaxLikelihood(gmm, horizon=horizon)


def _plane(
    x_offset_m: float = X_OFFSET_M, horizon: SearchHorizon | None = None, **_: object
) -> PlaneIntersection:
    return PlaneIntersection(x_offset_m=x_offset_m, horizon=horizon)


#: The catch-point methods by name (paper Sec. III-D1), and a user's by import path
#: (``pkg.module:Class``, instantiated without arguments, with ``.select(prediction, t_now_s)``).
SELECTORS: Registry[Selector] = Registry(
    "catch method",
    {"plane": _plane, "min-distance": _min_distance, "gmm": _gmm},
    required=("select",),
)


def make_selector(
    name: str,
    *,
    x_offset_m: float = X_OFFSET_M,
    center_m: npt.ArrayLike | None = None,
    gmm: ReachGmm | None = None,
    horizon: SearchHorizon | None = None,
) -> Selector:
    """The catch-point method by name — ``"plane"`` (catch plane ``x_offset_m``),
    ``"min-distance"`` (nominal centre ``center_m``), ``"gmm"`` (a fitted ``gmm``) — or a user
    class by import path; ``horizon`` bounds the search (:func:`search_horizon`).

    Raises:
        ConfigError: an unknown name, or a missing centre / GMM.
        InputError: a user path that cannot be imported or builds no ``.select``.
    """
    return SELECTORS.create(
        name, x_offset_m=x_offset_m, center_m=center_m, gmm=gmm, horizon=horizon
    )
