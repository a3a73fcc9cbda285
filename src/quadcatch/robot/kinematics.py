"""Analytic leg kinematics of the Go1 in the trunk frame: forward kinematics, foot Jacobian and
inverse kinematics, from :mod:`quadcatch.robot.go1_constants` (the same numbers as the MJCF).

Each leg is an abduction joint about the trunk's x axis at ``h = (f·0.1881, s·0.04675, 0)``, a
thigh joint about y offset laterally by ``s·d`` (d = 0.08 m), and a knee about y with thigh and
calf lengths l₁ = l₂ = 0.213 m (f = ±1 front/rear, s = ±1 left/right). With ``q = (q₀, q₁, q₂)``
and the planar foot position in the thigh's sagittal plane

.. math::

    x_p = -l_1 \\sin q_1 - l_2 \\sin(q_1 + q_2), \\qquad
    z_p = -l_1 \\cos q_1 - l_2 \\cos(q_1 + q_2),

the foot centre in the trunk frame is

.. math::

    p = h + \\begin{pmatrix} x_p \\\\ s d \\cos q_0 - z_p \\sin q_0 \\\\
    s d \\sin q_0 + z_p \\cos q_0
    \\end{pmatrix}.

This is the map MuJoCo computes for the ``<leg>_foot`` sites (tests check 1e-9 m agreement, and
the Jacobian against ``mj_jacSite`` and finite differences). Scalar ``math`` keeps one call to a
few microseconds, because the catch controller evaluates FK + J of two legs every 1 ms.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np

from quadcatch.robot import go1_constants as c

L1: Final[float] = c.THIGH_LENGTH_M
L2: Final[float] = c.CALF_LENGTH_M
D: Final[float] = c.THIGH_OFFSET_Y_M


def _hip(leg: str) -> tuple[float, float, float]:
    h = c.hip_position_in_trunk(leg)
    return (float(h[0]), float(h[1]), float(h[2]))


_HIP: Final[dict[str, tuple[float, float, float]]] = {leg: _hip(leg) for leg in c.LEGS}
_SIDE: Final[dict[str, float]] = {leg: c.leg_signs(leg)[1] for leg in c.LEGS}
_LO: Final[tuple[float, ...]] = tuple(c.JOINT_RANGE_RAD[k][0] for k in c.JOINT_KINDS)
_HI: Final[tuple[float, ...]] = tuple(c.JOINT_RANGE_RAD[k][1] for k in c.JOINT_KINDS)


def _check_leg(leg: str) -> None:
    if leg not in _HIP:
        raise ValueError(f"unknown leg {leg!r}; valid legs: {', '.join(c.LEGS)}")


def foot_position(leg: str, q_leg: np.ndarray) -> np.ndarray:
    """Foot-sphere centre of ``leg`` in the trunk frame [m], (3,).

    Args:
        leg: "FR", "FL", "RR" or "RL".
        q_leg: (abduction, thigh, knee) angles [rad].
    """
    if leg not in _HIP:
        _check_leg(leg)
    q0, q1, q2 = float(q_leg[0]), float(q_leg[1]), float(q_leg[2])
    hx, hy, hz = _HIP[leg]
    sd = _SIDE[leg] * D
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    xp = -L1 * s1 - L2 * s12
    zp = -L1 * c1 - L2 * c12
    s0, c0 = math.sin(q0), math.cos(q0)
    return np.array([hx + xp, hy + sd * c0 - zp * s0, hz + sd * s0 + zp * c0])


def foot_jacobian(leg: str, q_leg: np.ndarray) -> np.ndarray:
    """∂(foot position in the trunk frame)/∂(q₀, q₁, q₂), (3, 3) [m/rad]."""
    if leg not in _HIP:
        _check_leg(leg)
    q0, q1, q2 = float(q_leg[0]), float(q_leg[1]), float(q_leg[2])
    sd = _SIDE[leg] * D
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    zp = -L1 * c1 - L2 * c12
    dxp1 = -L1 * c1 - L2 * c12  # ∂xp/∂q1
    dxp2 = -L2 * c12
    dzp1 = L1 * s1 + L2 * s12  # ∂zp/∂q1
    dzp2 = L2 * s12
    s0, c0 = math.sin(q0), math.cos(q0)
    return np.array(
        [
            [0.0, dxp1, dxp2],
            [-sd * s0 - zp * c0, -dzp1 * s0, -dzp2 * s0],
            [sd * c0 - zp * s0, dzp1 * c0, dzp2 * c0],
        ]
    )


def foot_position_and_jacobian(leg: str, q_leg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`foot_position` and :func:`foot_jacobian` in one pass (the controller's hot path)."""
    if leg not in _HIP:
        _check_leg(leg)
    q0, q1, q2 = float(q_leg[0]), float(q_leg[1]), float(q_leg[2])
    hx, hy, hz = _HIP[leg]
    sd = _SIDE[leg] * D
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    xp = -L1 * s1 - L2 * s12
    zp = -L1 * c1 - L2 * c12
    dzp1 = -xp
    dzp2 = L2 * s12
    dxp2 = -L2 * c12
    s0, c0 = math.sin(q0), math.cos(q0)
    y_rel = sd * c0 - zp * s0
    z_rel = sd * s0 + zp * c0
    p = np.array([hx + xp, hy + y_rel, hz + z_rel])
    J = np.array(
        [
            [0.0, zp, dxp2],
            [-z_rel, -dzp1 * s0, -dzp2 * s0],
            [y_rel, dzp1 * c0, dzp2 * c0],
        ]
    )
    return p, J


def _wrap_into(q: float, lo: float, hi: float) -> float:
    """Shift an angle by multiples of 2π into [lo, hi] if possible (else the nearest copy)."""
    best = q
    best_err = math.inf
    for k in (-1, 0, 1):
        v = q + 2.0 * math.pi * k
        err = max(lo - v, 0.0, v - hi)
        if err < best_err:
            best, best_err = v, err
    return best


def inverse_kinematics(
    leg: str, p_trunk: np.ndarray, q_init: np.ndarray | None = None
) -> tuple[np.ndarray, bool]:
    """Joint angles that put ``leg``'s foot centre at ``p_trunk`` (trunk frame) [rad].

    Closed form: the knee from the distance to the thigh axis (law of cosines, knee bent
    backwards, q₂ < 0 as the joint range demands), the abduction from the lateral offset, the
    thigh from the planar angle. Of the two abduction branches (foot below or above the thigh
    axis), the one within the joint limits and nearest ``q_init`` is returned.

    Returns:
        (q_leg (3,), reachable). If the point is out of reach or needs angles outside the joint
        ranges, ``reachable`` is False and ``q_leg`` is the nearest solution clamped to the
        limits (the foot then lies as close as the chain allows in the stretched/folded
        direction).
    """
    _check_leg(leg)
    hx, hy, hz = _HIP[leg]
    px = float(p_trunk[0]) - hx
    py = float(p_trunk[1]) - hy
    pz = float(p_trunk[2]) - hz
    sd = _SIDE[leg] * D
    reachable = True
    ryz2 = py * py + pz * pz
    if ryz2 < D * D:  # inside the cylinder of radius d about the abduction axis
        reachable = False
        ryz2 = D * D
    zl_abs = math.sqrt(max(ryz2 - D * D, 0.0))
    L2sum = px * px + zl_abs * zl_abs
    cos_k = (L2sum - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
    if cos_k > 1.0 or cos_k < -1.0:
        reachable = False
        cos_k = min(1.0, max(-1.0, cos_k))
    q2 = -math.acos(cos_k)
    a = L1 + L2 * math.cos(q2)
    b = L2 * math.sin(q2)
    candidates = []
    for zl in (-zl_abs, zl_abs):
        q0 = math.atan2(pz, py) - math.atan2(zl, sd)
        q1 = math.atan2(-px, -zl) - math.atan2(b, a)
        q0 = _wrap_into(q0, _LO[0], _HI[0])
        q1 = _wrap_into(q1, _LO[1], _HI[1])
        q = (q0, q1, q2)
        viol = sum(max(lo - v, 0.0, v - hi) for v, lo, hi in zip(q, _LO, _HI, strict=True))
        dist = (
            0.0
            if q_init is None
            else sum((v - float(w)) ** 2 for v, w in zip(q, q_init, strict=False))
        )
        candidates.append((viol > 1e-12, viol, dist, q))
        if zl_abs == 0.0:
            break
    candidates.sort(key=lambda t: (t[0], t[1] if t[0] else 0.0, t[2]))
    in_limits, _, _, q = candidates[0]
    if in_limits:  # the flag is "violates"
        reachable = False
    q_arr = np.array([min(max(v, lo), hi) for v, lo, hi in zip(q, _LO, _HI, strict=True)])
    return q_arr, reachable
