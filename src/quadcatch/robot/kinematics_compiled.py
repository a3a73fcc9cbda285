"""Compiled (numba) kernels of the leg kinematics the catch controller runs every tick — an
opt-in (``CatchControllerConfig.compiled``) beside :mod:`quadcatch.robot.kinematics`, which stays
the reference.

:func:`gravity_torques` is :func:`quadcatch.robot.kinematics.gravity_torques` for the two front
legs: τ = −Σᵢ mᵢ J_iᵀ g with the link frames ``R0 = R_x(q0)``, ``R1 = R0 R_y(q1)``,
``R2 = R1 R_y(q2)`` and the moments ``(a × (com − p)) · f`` about the abduction axis at the hip,
the rotated y axis at the thigh joint and at the knee. The reference forms the frames with
numpy's ``matmul`` (BLAS kernels, which fuse multiply-adds); here they are plain sums, so the
results agree to ≈ 1e-15 N m, not bit for bit (``tests/robot/test_kinematics_compiled.py``): a
controller that uses it makes new bits in every episode, hence an opt-in recorded in the
controller's config (and so in every campaign id).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from quadcatch.errors import ConfigError
from quadcatch.robot.go1_constants import FRONT_LEGS
from quadcatch.robot.kinematics import link_tables


@functools.lru_cache(maxsize=1)
def _kernel() -> Callable[..., None] | None:
    """The compiled gravity kernel, or ``None`` without numba (built at first use)."""
    try:
        import numba
    except ImportError:
        return None

    @numba.njit(cache=True, nogil=True)
    def gravity(  # pragma: no cover - compiled; tested against the reference
        q: np.ndarray, g: np.ndarray, hips: np.ndarray, vecs: np.ndarray, masses: np.ndarray,
        out: np.ndarray,
    ) -> None:  # fmt: skip
        rv = np.empty((5, 3))
        for leg in range(hips.shape[0]):
            q0, q1, q2 = q[3 * leg], q[3 * leg + 1], q[3 * leg + 2]
            c0, s0 = np.cos(q0), np.sin(q0)
            c1, s1 = np.cos(q1), np.sin(q1)
            c2, s2 = np.cos(q2), np.sin(q2)
            # R1 = R_x(q0) R_y(q1), R2 = R1 R_y(q2), row by row
            r1 = np.array([[c1, 0.0, s1], [s0 * s1, c0, -s0 * c1], [-c0 * s1, s0, c0 * c1]])
            r2 = np.empty((3, 3))
            for i in range(3):
                r2[i, 0] = r1[i, 0] * c2 - r1[i, 2] * s2
                r2[i, 1] = r1[i, 1]
                r2[i, 2] = r1[i, 0] * s2 + r1[i, 2] * c2
            for k in range(5):
                v0, v1, v2 = vecs[leg, k, 0], vecs[leg, k, 1], vecs[leg, k, 2]
                if k == 0 or k == 2:  # R0 v: the lateral offset, the hip's centre of mass
                    rv[k, 0] = v0
                    rv[k, 1] = c0 * v1 - s0 * v2
                    rv[k, 2] = s0 * v1 + c0 * v2
                elif k == 1 or k == 3:  # R1 v: the calf's length, the thigh's centre of mass
                    for i in range(3):
                        rv[k, i] = r1[i, 0] * v0 + r1[i, 1] * v1 + r1[i, 2] * v2
                else:  # R2 v: the calf's centre of mass
                    for i in range(3):
                        rv[k, i] = r2[i, 0] * v0 + r2[i, 1] * v1 + r2[i, 2] * v2
            hx, hy, hz = hips[leg, 0], hips[leg, 1], hips[leg, 2]
            p1x, p1y, p1z = hx + rv[0, 0], hy + rv[0, 1], hz + rv[0, 2]
            p2x, p2y, p2z = p1x + rv[1, 0], p1y + rv[1, 1], p1z + rv[1, 2]
            t0 = t1 = t2 = 0.0
            for i in range(3):
                if i == 0:
                    cx, cy, cz = hx + rv[2, 0], hy + rv[2, 1], hz + rv[2, 2]
                elif i == 1:
                    cx, cy, cz = p1x + rv[3, 0], p1y + rv[3, 1], p1z + rv[3, 2]
                else:
                    cx, cy, cz = p2x + rv[4, 0], p2y + rv[4, 1], p2z + rv[4, 2]
                m = masses[leg, i]
                f0, f1, f2 = m * g[0], m * g[1], m * g[2]
                # (x × r) · f about the hip
                r0_, r1_, r2_ = cx - hx, cy - hy, cz - hz
                t0 -= (0.0 * r2_ - 0.0 * r1_) * f0 + (0.0 * r0_ - r2_) * f1 + r1_ * f2
                if i >= 1:  # ((0, c0, s0) × r) · f about the thigh joint
                    r0_, r1_, r2_ = cx - p1x, cy - p1y, cz - p1z
                    t1 -= (c0 * r2_ - s0 * r1_) * f0 + (s0 * r0_) * f1 + (-c0 * r0_) * f2
                if i == 2:  # ... and about the knee
                    r0_, r1_, r2_ = cx - p2x, cy - p2y, cz - p2z
                    t2 -= (c0 * r2_ - s0 * r1_) * f0 + (s0 * r0_) * f1 + (-c0 * r0_) * f2
            out[3 * leg], out[3 * leg + 1], out[3 * leg + 2] = t0, t1, t2

    result: Callable[..., None] = gravity
    return result


def available() -> bool:
    """Whether the compiled kernels can run here (numba importable)."""
    return _kernel() is not None


class FrontGravity:
    """The front legs' gravity torques (6,) [N m], compiled: ``gravity(q6, g_trunk)`` with the
    front legs' angles (FR then FL) [rad] and gravity in the trunk frame [m/s²]."""

    def __init__(self) -> None:
        kernel = _kernel()
        if kernel is None:
            raise ConfigError(
                "the compiled kinematics need numba (pip install numba); without it set the "
                "controller's compiled = false (numpy's gravity compensation)"
            )
        self._kernel = kernel
        self._tables = link_tables(FRONT_LEGS)
        self._out = np.empty(6)

    def __call__(self, q6: np.ndarray, g_trunk_m_s2: np.ndarray) -> np.ndarray:
        hips, vecs, masses = self._tables
        self._kernel(np.ascontiguousarray(q6, dtype=float), np.asarray(g_trunk_m_s2, float),
                     hips, vecs, masses, self._out)  # fmt: skip
        return self._out
