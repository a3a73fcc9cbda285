"""The weighted fit: weighted least squares with each measurement's 3×3 covariance (the sensor
model's, range dependent, correlated across axes in C) and a Gaussian prior a_z ~ N(−g/2, σ_az²).

The 7×7 information matrix and vector are updated in O(1) per point (as moment sums), and once
the fit exists it is carried forward by recursive least squares (one 3×3 innovation per point, no
7×7 inverse; exactly the batch solution). With range-dependent noise this is the efficient
(Cramér–Rao) estimator of the linear model.
"""

from __future__ import annotations

import numpy as np

from quadcatch.estimation.predictors._math import (
    FLAT_ETA,
    FLAT_INFO,
    inv3,
    observation_matrix,
)
from quadcatch.estimation.predictors.base import BallisticPredictor
from quadcatch.estimation.predictors.points import Point, Sums


class WeightedPredictor(BallisticPredictor, kind="weighted"):
    """Weighted least squares with the measurements' covariances and a prior on a_z."""

    def _reset_fit_state(self) -> None:
        # (θ, Λ⁻¹) of the current sums, carried forward by recursive least squares
        self._rls: tuple[np.ndarray, np.ndarray, float] | None = None  # (θ, Λ⁻¹, χ²)
        self._unsummed: list[tuple[Point, float]] = []  # in the RLS state, not yet in M, E

    def _add_more(self, pt: Point, tau: float, sign: int) -> None:
        s = self._s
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

    def _add_moments(self, pt: Point, tau: float, sign: int) -> None:
        """The weighted fit's information in moment form: M[a, b, q] += W_ab τ^q, etc."""
        s = self._s
        if pt.W is None:
            if pt.c6 is not None:
                inv = inv3(*pt.c6)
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
        self, state: tuple[np.ndarray, np.ndarray, float], tau: float, pt: Point
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """One recursive-least-squares (information-filter) step: the exact weighted solution
        with one more point, without inverting the 7×7 information matrix again. The fit's χ²
        grows by the innovation's Mahalanobis² rᵀ S⁻¹ r (the RLS identity)."""
        theta, P, chi2 = state
        cache = pt.gate_cache
        if cache is not None and cache[0] is state:
            _, H, PHt, HPH = cache
        else:
            H = observation_matrix(tau)
            PHt = P @ H.T
            HPH = H @ PHt
        S = HPH + self._meas_cov(pt)
        (a, b, c), (_, d, e), (_, _, f) = S.tolist()
        inv = inv3(a, b, c, d, e, f)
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

    def _solve_fit(self, s: Sums, n: float, det_t: float) -> None:
        g = self.cfg.gravity_m_s2
        if self._rls is None:
            self._catch_up()
            w_prior = 1.0 / self.cfg.prior_sigma_az_m_s2**2
            eta = s.E.take(FLAT_ETA)
            eta[4] += -0.5 * g * w_prior
            info = s.M.take(FLAT_INFO).reshape(7, 7)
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

    def _cov6_at(self, tau: float) -> tuple[float, ...]:
        """:meth:`_cov6` at ``τ = t − t0``: H P Hᵀ."""
        assert self._P is not None
        H = observation_matrix(tau)
        (a, b, c), (_, d, e), (_, _, f) = (H @ self._P @ H.T).tolist()
        return (a, b, c, d, e, f)

    def _parameter_covariance(self) -> np.ndarray:
        """(7, 7) covariance of θ: the solve's (Λ⁻¹ scaled by χ²/dof when above 1)."""
        assert self._P is not None  # every solve sets it
        return self._P

    def _gate_threshold(self) -> float:
        """``gate_chi2``: the covariances are the measurements' own (no estimated scale)."""
        return self.cfg.gate_chi2

    def _sigma2_gate(self) -> tuple[float, float, float]:
        """The configured σ², scaled by the fit's χ² per degree of freedom when larger than 1."""
        v = self.cfg.measurement_sigma_m**2
        if not self.cfg.adaptive_sigma or self._s.n_cov > 0:
            return (v, v, v)
        k = max(1.0, self._wscale)
        return (v * k, v * k, v * k)

    def _mahalanobis2(self, pt: Point) -> float:
        th = self._require().tolist()
        tau, r0, r1, r2 = self._residual(pt, th)
        if self._rls is not None:
            assert self._P is not None
            H = observation_matrix(tau)
            PHt = self._P @ H.T
            HPH = H @ PHt
            (xx, xy, xz), (_, yy, yz), (_, _, zz) = HPH.tolist()
            if self._wscale != 1.0:
                k = 1.0 / self._wscale
                PHt, HPH = PHt * k, HPH * k
            pt.gate_cache = (self._rls, H, PHt, HPH)
        else:
            xx, xy, xz, yy, yz, zz = self._cov6_at(tau)
        return self._distance2(pt, (xx, xy, xz, yy, yz, zz), r0, r1, r2)
