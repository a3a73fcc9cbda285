"""The ballistic predictors' settings (:class:`PredictorConfig`, the paper's by default) and the
χ² and F quantiles their gates use."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Final

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import GRAVITY_M_S2, RIDGE_LAMBDA

#: The built-in predictors by name: ``paper`` (the paper's ridge on a_z), ``ols``, ``known-g``,
#: ``weighted`` (each a class: :mod:`quadcatch.estimation.predictors`).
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
    """Configuration of a :class:`~quadcatch.estimation.predictors.BallisticPredictor`
    (defaults: the paper's, Sec. III-C).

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
def f_over_chi2(dof: int) -> float:
    """3·F(3, dof)'s 0.999 quantile over χ²₃'s (the gate's widening with an estimated σ)."""
    from scipy.stats import chi2, f

    if dof < 1:
        return 1.0
    return float(3.0 * f.ppf(0.999, 3, dof) / chi2.ppf(0.999, 3))
