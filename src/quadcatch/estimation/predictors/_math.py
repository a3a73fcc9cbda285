"""Small linear algebra the predictors run at every point, in pure floats (≈ 10× faster than
numpy at 3×3): a symmetric 3×3 inverse, a Mahalanobis distance, and the weighted fit's
observation matrix and moment indices."""

from __future__ import annotations

import math

import numpy as np


def inv3(a: float, b: float, c: float, d: float, e: float, f: float) -> tuple[float, ...] | None:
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


def mahalanobis2_3(S: tuple[float, ...], r0: float, r1: float, r2: float) -> float:
    """rᵀ S⁻¹ r for a symmetric 3×3 S given as its 6 upper entries."""
    inv = inv3(*S)
    if inv is None:
        return math.inf
    i00, i01, i02, i11, i12, i22 = inv
    return (
        i00 * r0 * r0
        + i11 * r1 * r1
        + i22 * r2 * r2
        + 2.0 * (i01 * r0 * r1 + i02 * r0 * r2 + i12 * r1 * r2)
    )


AX = np.array([0, 0, 1, 1, 2, 2, 2])  # axis of each parameter of θ
POW = np.array([1, 0, 1, 0, 2, 1, 0])  # power of τ that multiplies each parameter
FLAT_INFO = (15 * AX[:, None] + 5 * AX[None, :] + POW[:, None] + POW[None, :]).ravel()
FLAT_ETA = 3 * AX + POW  # flat indices into the moment arrays M (3, 3, 5) and E (3, 3)


def observation_matrix(tau: float) -> np.ndarray:
    H = np.zeros((3, 7))
    H[0, 0] = tau
    H[0, 1] = 1.0
    H[1, 2] = tau
    H[1, 3] = 1.0
    H[2, 4] = tau * tau
    H[2, 5] = tau
    H[2, 6] = 1.0
    return H
