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

import functools
import math
from collections.abc import Sequence
from math import cos, sin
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


def _angles(q_leg: np.ndarray | Sequence[float]) -> list[float]:
    q = q_leg.tolist() if isinstance(q_leg, np.ndarray) else [float(v) for v in q_leg]
    if len(q) != 3:
        raise ValueError(f"q_leg must hold 3 angles (abduction, thigh, knee), got {len(q)}")
    return q


def foot_position(leg: str, q_leg: np.ndarray | Sequence[float]) -> np.ndarray:
    """Foot-sphere centre of ``leg`` in the trunk frame [m], (3,).

    Args:
        leg: "FR", "FL", "RR" or "RL".
        q_leg: (abduction, thigh, knee) angles [rad].
    """
    if leg not in _HIP:
        _check_leg(leg)
    q0, q1, q2 = _angles(q_leg)
    return np.array(foot_position_floats(leg, q0, q1, q2))


def foot_position_floats(leg: str, q0: float, q1: float, q2: float) -> tuple[float, float, float]:
    """:func:`foot_position` as three floats, from the three angles as floats (no checks: the
    trunk-pose estimate's hot path; ``leg`` must be valid)."""
    hx, hy, hz = _HIP[leg]
    sd = _SIDE[leg] * D
    q12 = q1 + q2
    xp = -L1 * sin(q1) - L2 * sin(q12)
    zp = -L1 * cos(q1) - L2 * cos(q12)
    s0, c0 = sin(q0), cos(q0)
    return (hx + xp, hy + sd * c0 - zp * s0, hz + sd * s0 + zp * c0)


def foot_jacobian(leg: str, q_leg: np.ndarray | Sequence[float]) -> np.ndarray:
    """∂(foot position in the trunk frame)/∂(q₀, q₁, q₂), (3, 3) [m/rad].

    With y_r = s d cos q₀ − z_p sin q₀ and z_r = s d sin q₀ + z_p cos q₀ (foot relative to the
    abduction joint): column 0 = (0, −z_r, y_r); columns 1, 2 = (∂x_p, −∂z_p sin q₀, ∂z_p cos q₀)
    with ∂x_p/∂q₁ = z_p, ∂z_p/∂q₁ = −x_p, ∂x_p/∂q₂ = −l₂ cos(q₁+q₂), ∂z_p/∂q₂ = l₂ sin(q₁+q₂).
    """
    return foot_position_and_jacobian(leg, q_leg)[1]


def foot_position_and_jacobian(
    leg: str, q_leg: np.ndarray | Sequence[float]
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`foot_position` and :func:`foot_jacobian` in one pass (one allocation, the two
    results are views of it)."""
    if leg not in _HIP:
        _check_leg(leg)
    out = np.array(_position_and_jacobian_floats(leg, *_angles(q_leg)))
    return out[:3], out[3:].reshape(3, 3)


def feet_position_and_jacobian(
    legs: Sequence[str], q_legs: Sequence[Sequence[float]]
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`foot_position_and_jacobian` of several legs in one allocation — the catch
    controller's hot path: ((n, 3) positions, (n, 3, 3) Jacobians), views of one array.

    Args:
        legs: leg names (unknown names raise ``KeyError``; checked by the caller).
        q_legs: per leg its three angles as floats [rad].
    """
    out = np.array(
        [_position_and_jacobian_floats(leg, *q) for leg, q in zip(legs, q_legs, strict=True)]
    )
    return out[:, :3], out[:, 3:].reshape(len(legs), 3, 3)


def _position_and_jacobian_floats(leg: str, q0: float, q1: float, q2: float) -> list[float]:
    """The foot position (3) then the row-major Jacobian (9) as floats."""
    hx, hy, hz = _HIP[leg]
    sd = _SIDE[leg] * D
    q12 = q1 + q2
    s12 = L2 * sin(q12)
    c12 = L2 * cos(q12)
    xp = -L1 * sin(q1) - s12
    zp = -L1 * cos(q1) - c12
    s0, c0 = sin(q0), cos(q0)
    y_r = sd * c0 - zp * s0
    z_r = sd * s0 + zp * c0
    return [
        hx + xp, hy + y_r, hz + z_r,
        0.0, zp, -c12,
        -z_r, xp * s0, -s12 * s0,
        y_r, -xp * c0, s12 * c0,
    ]  # fmt: skip


_LINKS: Final[dict[str, tuple[tuple[float, np.ndarray], ...]]] = {
    leg: tuple(
        (float(i.mass_kg), np.asarray(i.com_m, dtype=float))
        for i in (c.hip_inertial(leg), c.thigh_inertial(leg), c.calf_inertial(leg))
    )
    for leg in c.LEGS
}
# per leg, the five vectors the link frames rotate (as (5, 3, 1) columns): the thigh joint's
# lateral offset, the calf's length along −z, and the hip, thigh and calf centres of mass
_FRAME_VECTORS: Final[dict[str, np.ndarray]] = {
    leg: np.array([[0.0, _SIDE[leg] * D, 0.0], [0.0, 0.0, -L1], *(com for _, com in _LINKS[leg])])[
        :, :, None
    ]
    for leg in c.LEGS
}
_MASSES: Final[dict[str, tuple[float, float, float]]] = {
    leg: (_LINKS[leg][0][0], _LINKS[leg][1][0], _LINKS[leg][2][0]) for leg in c.LEGS
}


@functools.lru_cache(maxsize=32)
def _frame_vectors(legs: tuple[str, ...]) -> np.ndarray:
    """:data:`_FRAME_VECTORS` of these legs stacked, (len(legs), 5, 3, 1) (cached)."""
    return np.stack([_FRAME_VECTORS[leg] for leg in legs])


def _moment(
    a0: float, a1: float, a2: float, r0: float, r1: float, r2: float, f0: float, f1: float,
    f2: float,
) -> float:  # fmt: skip
    """(a × r) · f, in the order of ``np.dot(np.cross(a, r), f)`` (bit for bit)."""
    return ((a1 * r2 - a2 * r1) * f0 + (a2 * r0 - a0 * r2) * f1) + (a0 * r1 - a1 * r0) * f2


def link_tables(legs: Sequence[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The constants :func:`gravity_torques` uses, as arrays for compiled code: per leg the hip
    position (n, 3) [m], the five vectors the link frames rotate (n, 5, 3) — the thigh joint's
    lateral offset, the calf's length along −z, the hip, thigh and calf centres of mass [m] — and
    the three link masses (n, 3) [kg]."""
    for leg in legs:
        _check_leg(leg)
    hips = np.array([_HIP[leg] for leg in legs])
    vecs = np.array([_FRAME_VECTORS[leg][:, :, 0] for leg in legs])
    masses = np.array([_MASSES[leg] for leg in legs])
    return hips, vecs, masses


def leg_table(legs: Sequence[str]) -> np.ndarray:
    """Per leg ``(h_x, h_y, h_z, s·d)`` (n, 4) [m]: the abduction joint in the trunk frame and
    the thigh joint's signed lateral offset — what the compiled foot kinematics
    (:mod:`quadcatch.robot.kinematics_kernels`) read."""
    hips, vecs, _ = link_tables(legs)
    return np.ascontiguousarray(np.column_stack([hips, vecs[:, 0, 1]]))


def gravity_torque(
    leg: str, q_leg: np.ndarray | Sequence[float], g_trunk_m_s2: np.ndarray
) -> np.ndarray:
    """The torques (abduction, thigh, knee) [N m] that hold the leg's own links (hip, thigh,
    calf with the foot; masses and centres of mass from :mod:`go1_constants`) still against
    gravity ``g_trunk_m_s2`` given in the trunk frame: τ = −Σᵢ mᵢ J_iᵀ g, J_i the Jacobian of
    link i's centre of mass — MuJoCo's ``qfrc_bias`` of these joints at rest (tests check it).
    The catching controller adds it so that the feet do not sag under the legs' weight."""
    if leg not in _HIP:
        _check_leg(leg)
    result: np.ndarray = gravity_torques((leg,), [_angles(q_leg)], g_trunk_m_s2)[0]
    return result


def gravity_torques(
    legs: Sequence[str], q_legs: Sequence[Sequence[float]], g_trunk_m_s2: np.ndarray
) -> np.ndarray:
    """:func:`gravity_torque` of several legs at once, (len(legs), 3) [N m] — the controller's
    hot path: the link frames of all legs in two batched matrix products and one batched
    matrix–vector product, the joint moments in plain floats. The same numbers bit for bit as
    one leg at a time (the same BLAS products, the same order of the scalar sums).

    Args:
        legs: leg names (checked by the caller: unknown names raise ``KeyError``).
        q_legs: per leg its (abduction, thigh, knee) angles [rad] as floats.
        g_trunk_m_s2: gravity in the trunk frame [m/s²], (3,).
    """
    n = len(legs)
    # per leg seven 3×3 slots: the link frames R0, R1, R0, R1, R2 (the order of the rotated
    # vectors, _FRAME_VECTORS), then R_y(q1), R_y(q2); R0 = R_x(q0), R1 = R0 R_y(q1),
    # R2 = R1 R_y(q2)
    buf = np.empty((n, 7, 3, 3))
    flat: list[float] = []
    trig = []
    for q0, q1, q2 in q_legs:
        c0, s0, c1, s1, c2, s2 = cos(q0), sin(q0), cos(q1), sin(q1), cos(q2), sin(q2)
        trig.append((c0, s0))
        rx = (1.0, 0.0, 0.0, 0.0, c0, -s0, 0.0, s0, c0)
        flat += rx
        flat += rx  # slot 1: overwritten by R1
        flat += rx
        flat += rx  # slot 3: R1 again
        flat += rx  # slot 4: overwritten by R2
        flat += (c1, 0.0, s1, 0.0, 1.0, 0.0, -s1, 0.0, c1, c2, 0.0, s2, 0.0, 1.0, 0.0, -s2, 0.0, c2)
    buf.reshape(-1)[:] = flat
    np.matmul(buf[:, 0], buf[:, 5], out=buf[:, 1])
    buf[:, 3] = buf[:, 1]
    np.matmul(buf[:, 1], buf[:, 6], out=buf[:, 4])
    vecs = _frame_vectors(tuple(legs))
    rv = (buf[:, :5] @ vecs).tolist()  # R0 v_off, R1 v_calf, R0 com_hip, R1 com_thigh, R2 com_calf
    g0, g1, g2 = (float(v) for v in g_trunk_m_s2)
    out = []
    for leg, (c0, s0), (off, calf, ch, ct, cc) in zip(legs, trig, rv, strict=True):
        hx, hy, hz = _HIP[leg]
        p1x, p1y, p1z = hx + off[0][0], hy + off[1][0], hz + off[2][0]
        p2x, p2y, p2z = p1x + calf[0][0], p1y + calf[1][0], p1z + calf[2][0]
        m0, m1, m2 = _MASSES[leg]
        # link i's centre of mass (origin + R_i com_i) and weight f_i; τ_k −= (a_k × (com − p_k))
        # · f_i for the joints k ≤ i: the abduction axis x at the hip, the rotated y (0, c0, s0)
        # at the thigh joint p1 and at the knee p2
        hip = ((hx + ch[0][0], hy + ch[1][0], hz + ch[2][0]), m0)
        thigh = ((p1x + ct[0][0], p1y + ct[1][0], p1z + ct[2][0]), m1)
        shank = ((p2x + cc[0][0], p2y + cc[1][0], p2z + cc[2][0]), m2)
        tau0 = tau1 = tau2 = 0.0
        for i, ((cx, cy, cz), m) in enumerate((hip, thigh, shank)):
            f0, f1, f2 = m * g0, m * g1, m * g2
            tau0 -= _moment(1.0, 0.0, 0.0, cx - hx, cy - hy, cz - hz, f0, f1, f2)
            if i >= 1:
                tau1 -= _moment(0.0, c0, s0, cx - p1x, cy - p1y, cz - p1z, f0, f1, f2)
            if i == 2:
                tau2 -= _moment(0.0, c0, s0, cx - p2x, cy - p2y, cz - p2z, f0, f1, f2)
        out.append((tau0, tau1, tau2))
    return np.array(out)


_TWO_PI: Final[float] = 2.0 * math.pi
LIMIT_TOL_RAD: Final[float] = 1e-9  # round-off allowance at the joint limits


def inverse_kinematics(
    leg: str,
    p_trunk: np.ndarray | Sequence[float],
    q_init: np.ndarray | Sequence[float] | None = None,
) -> tuple[np.ndarray, bool]:
    """Joint angles that put ``leg``'s foot centre at ``p_trunk`` (trunk frame) [rad].

    Closed form: the knee from the distance to the thigh axis (law of cosines, knee bent
    backwards, q₂ < 0 as the joint range demands), the abduction from the lateral offset, the
    thigh from the planar angle. Of the two abduction branches (foot below or above the thigh
    axis), the one within the joint limits and nearest ``q_init`` is returned (the limits first,
    then the distance).

    Returns:
        (q_leg (3,), reachable). If the point is out of reach or needs angles outside the joint
        ranges, ``reachable`` is False and ``q_leg`` is clamped to the limits: the knee first
        (the leg then points at the target, as stretched or folded as its range allows), then
        abduction and thigh.
    """
    if leg not in _HIP:
        _check_leg(leg)
    hx, hy, hz = _HIP[leg]
    pt = p_trunk.tolist() if isinstance(p_trunk, np.ndarray) else [float(v) for v in p_trunk]
    px, py, pz = pt[0] - hx, pt[1] - hy, pt[2] - hz
    sd = _SIDE[leg] * D
    lo0, lo1, lo2 = _LO
    hi0, hi1, hi2 = _HI
    reachable = True
    ryz2 = py * py + pz * pz
    if ryz2 < D * D:  # inside the cylinder of radius d about the abduction axis
        reachable = False
        ryz2 = D * D
    zl_abs = math.sqrt(ryz2 - D * D)
    cos_k = (px * px + zl_abs * zl_abs - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
    if cos_k > 1.0:
        reachable, cos_k = False, 1.0
    elif cos_k < -1.0:
        reachable, cos_k = False, -1.0
    q2 = -math.acos(cos_k)
    if q2 < lo2 - LIMIT_TOL_RAD or q2 > hi2 + LIMIT_TOL_RAD:
        reachable = False  # out of the knee range: clamp it first, then aim the thigh with it
    q2 = min(max(q2, lo2), hi2)
    beta = math.atan2(L2 * sin(q2), L1 + L2 * cos(q2))
    phi = math.atan2(pz, py)
    qi = None if q_init is None else _angles(q_init)
    best: tuple[float, float, float, float] | None = None  # (violation, distance, q0, q1)
    for zl in (-zl_abs, zl_abs):
        q0 = phi - math.atan2(zl, sd)
        if q0 > math.pi:
            q0 -= _TWO_PI
        elif q0 < -math.pi:
            q0 += _TWO_PI
        q1 = math.atan2(-px, -zl) - beta
        if q1 < lo1 - LIMIT_TOL_RAD:  # on a limit up to rounding: keep it, do not wrap
            q1 += _TWO_PI
        elif q1 > hi1 + LIMIT_TOL_RAD:
            q1 -= _TWO_PI
        viol = max(lo0 - q0, 0.0, q0 - hi0) + max(lo1 - q1, 0.0, q1 - hi1)
        if viol <= LIMIT_TOL_RAD:  # on a limit up to rounding: as valid as inside it
            viol = 0.0
        dist = 0.0 if qi is None else (q0 - qi[0]) ** 2 + (q1 - qi[1]) ** 2
        if best is None or (viol, dist) < (best[0], best[1]):
            best = (viol, dist, q0, q1)
        if zl_abs == 0.0:
            break
    assert best is not None
    viol, _, q0, q1 = best
    if viol > LIMIT_TOL_RAD:
        reachable = False
    q0 = min(max(q0, lo0), hi0)
    q1 = min(max(q1, lo1), hi1)
    return np.array([q0, q1, q2]), reachable
