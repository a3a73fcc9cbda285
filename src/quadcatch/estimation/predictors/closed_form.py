"""The closed-form fits (seed paper Sec. III-C): x and y by ordinary least squares on lines in
τ = t − t0, z on a parabola — with the paper's pull of a_z towards −g/2 (:class:`PaperPredictor`),
freely (:class:`OlsPredictor`) or with a_z = −g/2 exactly (:class:`KnownGPredictor`). Every solve
is a handful of float operations on the running sums: O(1) per point.

* ``paper``: per axis OLS, for z with λ added to the Σ τ⁴ entry and −λ·g/2 to the Σ z τ² entry
  (λ = 1, g = 9.81)::

      [Στ⁴+λ  Στ³  Στ²] [a_z]   [Σzτ² − λg/2]
      [Στ³    Στ²  Στ ] [b_z] = [Σzτ        ]
      [Στ²    Στ   n  ] [c_z]   [Σz         ]

* ``ols``: the same with λ = 0 (gravity estimated freely; needs three distinct times, else it
  stays not ready rather than returning a degenerate parabola).
* ``known-g``: a_z = −g/2; z − a_z τ² is fitted by a line.
"""

from __future__ import annotations

import abc

import numpy as np

from quadcatch.estimation.predictors._math import inv3
from quadcatch.estimation.predictors.base import BallisticPredictor
from quadcatch.estimation.predictors.points import Point, Sums

#: (a_z, b_z, c_z, the z fit's inverse normal matrix as 6 upper entries, λ) of a z solve
ZFit = tuple[float, float, float, tuple[float, ...], float]


class ClosedFormPredictor(BallisticPredictor):
    """The closed-form fits' solve, covariances and gate; the z solve is the subclass's."""

    def _solve_fit(self, s: Sums, n: float, det_t: float) -> None:
        # the sums as locals (the same expressions, fewer attribute reads)
        s1, s2, s3, s4 = s.s1, s.s2, s.s3, s.s4
        sx, sxt, sxx, sy, syt, syy = s.sx, s.sxt, s.sxx, s.sy, s.syt, s.syy
        sz, szt, sztt, szz = s.sz, s.szt, s.sztt, s.szz
        ax = (n * sxt - s1 * sx) / det_t
        bx = (s2 * sx - s1 * sxt) / det_t
        ay = (n * syt - s1 * sy) / det_t
        by = (s2 * sy - s1 * syt) / det_t
        lin = (n / det_t, -s1 / det_t, s2 / det_t)  # (A⁻¹)₀₀, ₀₁, ₁₁ of [[Στ², Στ], [Στ, n]]
        z = self._solve_z(s, n, det_t, lin)
        if z is None:
            return
        az, bz, cz, zinv, lam = z
        g = self.cfg.gravity_m_s2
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
        npz = self.n_params_z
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

    @abc.abstractmethod
    def _solve_z(
        self, s: Sums, n: float, det_t: float, lin: tuple[float, float, float]
    ) -> ZFit | None:
        """The parabola of z: ``None`` when it cannot be fitted (not ready)."""

    def _parameter_covariance(self) -> np.ndarray:
        """(7, 7) covariance of θ: block diagonal, x and y from the line fit, z from the
        parabola's, each scaled by its axis' variance."""
        l00, l01, l11 = self._lin
        L = np.array([[l00, l01], [l01, l11]])
        i00, i01, i02, i11, i12, i22 = self._zinv
        Z = np.array([[i00, i01, i02], [i01, i11, i12], [i02, i12, i22]])
        P = np.zeros((7, 7))
        P[0:2, 0:2] = self._sig2[0] * L
        P[2:4, 2:4] = self._sig2[1] * L
        P[4:7, 4:7] = self._sig2[2] * Z
        return P

    def _cov6_at(self, tau: float) -> tuple[float, ...]:
        """:meth:`_cov6` at ``τ = t − t0``: x and y from the line fit's inverse, z from the
        parabola's (no cross terms: the axes are fitted apart)."""
        l00, l01, l11 = self._lin
        lin = l00 * tau * tau + 2 * l01 * tau + l11
        i00, i01, i02, i11, i12, i22 = self._zinv
        t2 = tau * tau
        zq = i00 * t2 * t2 + i11 * t2 + i22 + 2 * (i01 * t2 * tau + i02 * t2 + i12 * tau)
        return (self._sig2[0] * lin, 0.0, 0.0, self._sig2[1] * lin, 0.0, self._sig2[2] * zq)

    def _sigma2_gate(self) -> tuple[float, float, float]:
        """Per-axis variance of a point without a covariance, for the gate: the configured σ²,
        or — with ``adaptive_sigma`` — the fit's residual variance where that is larger."""
        v = self.cfg.measurement_sigma_m**2
        if not self.cfg.adaptive_sigma or self._s.n_cov > 0:
            return (v, v, v)
        sig2 = self._sig2
        pooled = self._s2_pooled  # all axes together: usable from the 3rd point
        return (max(v, sig2[0], pooled), max(v, sig2[1], pooled), max(v, sig2[2], pooled))

    def _mahalanobis2(self, pt: Point) -> float:
        self._solve()
        th = self._th if self._ready else self._require().tolist()  # (raises)
        tau, r0, r1, r2 = self._residual(pt, th)
        xx, xy, xz, yy, yz, zz = self._cov6_at(tau)
        return self._distance2(pt, (xx, xy, xz, yy, yz, zz), r0, r1, r2)


class PaperPredictor(ClosedFormPredictor, kind="paper"):
    """The paper's fit: z's normal equations with the ridge λ pulling a_z towards −g/2."""

    def _ridge_lambda(self) -> float:
        return self.cfg.ridge_lambda

    def _solve_z(
        self, s: Sums, n: float, det_t: float, lin: tuple[float, float, float]
    ) -> ZFit | None:
        s1, s2, s3, s4 = s.s1, s.s2, s.s3, s.s4
        szt, sztt, sz = s.szt, s.sztt, s.sz
        g = self.cfg.gravity_m_s2
        lam = self._ridge_lambda()
        inv = inv3(s4 + lam, s3, s2, s2, s1, n)
        if inv is None:
            return None
        if lam == 0.0:
            det = s4 * (s2 * n - s1 * s1) - s3 * (s3 * n - s1 * s2) + s2 * (s3 * s1 - s2 * s2)
            if det <= 1e-10 * s4 * s2 * n:  # fewer than three distinct times
                return None
        r0, r1, r2 = sztt - lam * 0.5 * g, szt, sz
        i00, i01, i02, i11, i12, i22 = inv
        az = i00 * r0 + i01 * r1 + i02 * r2
        bz = i01 * r0 + i11 * r1 + i12 * r2
        cz = i02 * r0 + i12 * r1 + i22 * r2
        return az, bz, cz, inv, lam


class OlsPredictor(PaperPredictor, kind="ols"):
    """The paper's fit without its prior (λ = 0): a_z is estimated freely."""

    def _ridge_lambda(self) -> float:
        return 0.0

    def chi2_dof(self) -> int:
        """3n less the 7 parameters (no prior)."""
        return 3 * self._s.n - 7


class KnownGPredictor(ClosedFormPredictor, kind="known-g"):
    """a_z = −g/2 exactly: z − a_z τ² is fitted by a line."""

    @property
    def n_params_z(self) -> int:
        return 2

    def _solve_z(
        self, s: Sums, n: float, det_t: float, lin: tuple[float, float, float]
    ) -> ZFit | None:
        s1, s2, s3 = s.s1, s.s2, s.s3
        az = -0.5 * self.cfg.gravity_m_s2
        zs = s.sz - az * s2  # Σ (z − a_z τ²)
        zts = s.szt - az * s3
        bz = (n * zts - s1 * zs) / det_t
        cz = (s2 * zs - s1 * zts) / det_t
        return az, bz, cz, (0.0, 0.0, 0.0, lin[0], lin[1], lin[2]), 0.0
