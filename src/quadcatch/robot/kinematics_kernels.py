"""The leg kinematics as numba kernels (module level, so that numba caches them on disk): the
foot position and Jacobian of one leg and the front legs' gravity torques, in plain float
arithmetic. Imported only where numba is installed (the compiled control law,
:mod:`quadcatch.catching.controller.compiled_law`, imports it lazily); the reference is
:mod:`quadcatch.robot.kinematics`, whose 3×3 products are BLAS kernels with fused multiply-adds —
the two agree to ≈ 1e-15 N m, not bit for bit (``tests/robot/test_kinematics_compiled.py``).

The leg tables (:func:`quadcatch.robot.kinematics.leg_table`) hold per leg
``(h_x, h_y, h_z, s·d)``: the abduction joint's position in the trunk frame [m] and the thigh
joint's signed lateral offset [m]; the formulas are those of :mod:`quadcatch.robot.kinematics`.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def foot_position(  # pragma: no cover - compiled; tested against the reference
    legs: np.ndarray, leg: int, l1: float, l2: float, q0: float, q1: float, q2: float,
    out: np.ndarray,
) -> None:  # fmt: skip
    """The foot centre of leg ``leg`` (row of ``legs``) in the trunk frame [m] into ``out`` (3,)."""
    hx, hy, hz, sd = legs[leg, 0], legs[leg, 1], legs[leg, 2], legs[leg, 3]
    q12 = q1 + q2
    xp = -l1 * math.sin(q1) - l2 * math.sin(q12)
    zp = -l1 * math.cos(q1) - l2 * math.cos(q12)
    s0, c0 = math.sin(q0), math.cos(q0)
    out[0] = hx + xp
    out[1] = hy + sd * c0 - zp * s0
    out[2] = hz + sd * s0 + zp * c0


@numba.njit(cache=True, nogil=True)
def foot_position_jacobian(  # pragma: no cover - compiled; tested against the reference
    legs: np.ndarray, leg: int, l1: float, l2: float, q0: float, q1: float, q2: float,
    p: np.ndarray, jac: np.ndarray,
) -> None:  # fmt: skip
    """The foot centre (3,) [m] and its Jacobian (3, 3) [m/rad] of leg ``leg`` into ``p``,
    ``jac``: column 0 ``(0, −z_r, y_r)``, columns 1, 2 ``(∂x_p, −∂z_p sin q₀, ∂z_p cos q₀)``."""
    hx, hy, hz, sd = legs[leg, 0], legs[leg, 1], legs[leg, 2], legs[leg, 3]
    q12 = q1 + q2
    s12 = l2 * math.sin(q12)
    c12 = l2 * math.cos(q12)
    xp = -l1 * math.sin(q1) - s12
    zp = -l1 * math.cos(q1) - c12
    s0, c0 = math.sin(q0), math.cos(q0)
    y_r = sd * c0 - zp * s0
    z_r = sd * s0 + zp * c0
    p[0], p[1], p[2] = hx + xp, hy + y_r, hz + z_r
    jac[0, 0], jac[0, 1], jac[0, 2] = 0.0, zp, -c12
    jac[1, 0], jac[1, 1], jac[1, 2] = -z_r, xp * s0, -s12 * s0
    jac[2, 0], jac[2, 1], jac[2, 2] = y_r, -xp * c0, s12 * c0


@numba.njit(cache=True, nogil=True)
def front_gravity(  # pragma: no cover - compiled; tested against the reference
    q: np.ndarray, g: np.ndarray, hips: np.ndarray, vecs: np.ndarray, masses: np.ndarray,
    out: np.ndarray,
) -> None:  # fmt: skip
    """The legs' gravity torques τ = −Σᵢ mᵢ J_iᵀ g into ``out`` (3 per leg) [N m], from the link
    tables of :func:`quadcatch.robot.kinematics.link_tables` (``hips`` (n, 3), ``vecs``
    (n, 5, 3), ``masses`` (n, 3)), the angles ``q`` (3 per leg) [rad] and gravity ``g`` in the
    trunk frame [m/s²]: the link frames ``R0 = R_x(q0)``, ``R1 = R0 R_y(q1)``,
    ``R2 = R1 R_y(q2)`` and the moments ``(a × (com − p)) · f`` about the abduction axis at the
    hip, the rotated y axis at the thigh joint and at the knee."""
    rv = np.empty((5, 3))
    r2 = np.empty((3, 3))
    for leg in range(hips.shape[0]):
        q0, q1, q2 = q[3 * leg], q[3 * leg + 1], q[3 * leg + 2]
        c0, s0 = np.cos(q0), np.sin(q0)
        c1, s1 = np.cos(q1), np.sin(q1)
        c2, s2 = np.cos(q2), np.sin(q2)
        # R1 = R_x(q0) R_y(q1), R2 = R1 R_y(q2), row by row
        r1 = np.array([[c1, 0.0, s1], [s0 * s1, c0, -s0 * c1], [-c0 * s1, s0, c0 * c1]])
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
