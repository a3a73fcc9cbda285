"""The catch controller's per-tick law as numba kernels (module level: numba caches them on disk),
called by :class:`quadcatch.catching.controller.compiled_law.CompiledLaw`; imported only where
numba is installed. The reference is :meth:`CatchController.step`'s numpy path; the formulas and
their order are its own (docs in :mod:`quadcatch.catching.controller.core`), in plain float sums
(numpy's 3×3 products fuse multiply-adds, so the two agree to rounding, not bit for bit).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from quadcatch.robot.kinematics_kernels import foot_position, foot_position_jacobian, front_gravity


@numba.njit(cache=True, nogil=True)
def measure(  # pragma: no cover - compiled; tested against the reference
    q: np.ndarray, dq: np.ndarray, quat: np.ndarray, R_C_w: np.ndarray, p_ref: np.ndarray,
    use_rear: bool, legs: np.ndarray, l1: float, l2: float, R: np.ndarray, p: np.ndarray,
    P: np.ndarray, J: np.ndarray, V: np.ndarray,
) -> bool:  # fmt: skip
    """The trunk's pose in C and the front feet in the trunk frame, into the buffers:
    ``R = R_C_w · R(quat)``, ``p = p_ref − R · ½(foot_RR + foot_RL)`` (or ``p_ref`` without the
    rear feet), the feet ``P`` (2, 3), Jacobians ``J`` (2, 3, 3) and velocities ``V = J q̇``.
    Returns False (nothing written) for a zero or non-finite quaternion."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not n > 0.0:
        return False
    w, x, y, z = w / n, x / n, y / n, z / n
    m = np.empty((3, 3))
    m[0, 0], m[0, 1], m[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    m[1, 0], m[1, 1], m[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    m[2, 0], m[2, 1], m[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    for i in range(3):
        for j in range(3):
            R[i, j] = R_C_w[i, 0] * m[0, j] + R_C_w[i, 1] * m[1, j] + R_C_w[i, 2] * m[2, j]
    if use_rear:
        a = np.empty(3)
        b = np.empty(3)
        foot_position(legs, 2, l1, l2, q[6], q[7], q[8], a)
        foot_position(legs, 3, l1, l2, q[9], q[10], q[11], b)
        h0, h1, h2 = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])
        for i in range(3):
            p[i] = p_ref[i] - (R[i, 0] * h0 + R[i, 1] * h1 + R[i, 2] * h2)
    else:
        p[0], p[1], p[2] = p_ref[0], p_ref[1], p_ref[2]
    for f in range(2):
        foot_position_jacobian(legs, f, l1, l2, q[3 * f], q[3 * f + 1], q[3 * f + 2], P[f], J[f])
        for i in range(3):
            V[f, i] = (
                J[f, i, 0] * dq[3 * f] + J[f, i, 1] * dq[3 * f + 1] + J[f, i, 2] * dq[3 * f + 2]
            )
    return True


@numba.njit(cache=True, nogil=True)
def torques(  # pragma: no cover - compiled; tested against the reference
    feet_C: np.ndarray, follow: float, kp: np.ndarray, kd: np.ndarray, glide_rate: float,
    vz_des: float, bound: float, R: np.ndarray, p: np.ndarray, P: np.ndarray, J: np.ndarray,
    V: np.ndarray, q: np.ndarray, dq: np.ndarray, kdj: float, gravity: bool, g_C: np.ndarray,
    hips: np.ndarray, vecs: np.ndarray, masses: np.ndarray, tau_max: np.ndarray,
    rear_tau: np.ndarray, guard: np.ndarray, tau: np.ndarray,
) -> bool:  # fmt: skip
    """The 12 joint torques into ``tau`` [N m]: per front foot ``f = K_p (p_d − p) − K_d v``
    with ``p_d = R_C_trunkᵀ (p_d,C − p_C_trunk)`` (the desired feet ``feet_C`` (2, 3) [m, C];
    with ``follow`` β > 0 their lateral centre moved β of the way to the feet's own midpoint),
    the glide's lateral and the fall's vertical velocity references ``K_d v_ref``, the lateral
    force bounded by ``bound`` [N] (``inf``: none); ``τ = Jᵀ f − K_d,joint q̇`` plus the legs'
    gravity torques (with ``gravity``, ``g_C`` in C [m/s²]), the rear legs' ``rear_tau``, all
    clamped to ``±tau_max``. Returns whether a front joint is outside the guard's band
    (``guard`` (6, 3): mid, half-width [rad], velocity limit [rad/s])."""
    shift = 0.0
    if follow > 0.0:
        mid = 0.0
        for k in range(3):
            mid += R[1, k] * (0.5 * (P[0, k] + P[1, k]))
        mid += p[1]
        centre_y = 0.5 * (feet_C[0, 1] + feet_C[1, 1])
        shift = follow * (mid - centre_y)
    force = np.empty(3)
    for f in range(2):
        side = 1.0 if f == 0 else -1.0  # −LATERAL_ROWS @ R: +R[1] for FR, −R[1] for FL
        for j in range(3):
            d = 0.0
            for k in range(3):
                fk = feet_C[f, k] + (shift if k == 1 else 0.0)
                d += (fk - p[k]) * R[k, j]
            force[j] = kp[j] * (d - P[f, j]) - kd[j] * V[f, j]
            if glide_rate != 0.0:
                force[j] += kd[j] * (glide_rate * side * R[1, j])
        if force[1] > bound:
            force[1] = bound
        elif force[1] < -bound:
            force[1] = -bound
        if vz_des != 0.0:
            for j in range(3):
                force[j] += kd[j] * (vz_des * R[2, j])
        for j in range(3):
            tau[3 * f + j] = (
                force[0] * J[f, 0, j] + force[1] * J[f, 1, j] + force[2] * J[f, 2, j]
            ) - kdj * dq[3 * f + j]
    if gravity:
        g = np.empty(3)
        for j in range(3):
            g[j] = R[0, j] * g_C[0] + R[1, j] * g_C[1] + R[2, j] * g_C[2]
        grav = np.empty(6)
        front_gravity(q, g, hips, vecs, masses, grav)
        for j in range(6):
            tau[j] += grav[j]
    for j in range(6):
        tau[6 + j] = rear_tau[j]
    for j in range(12):
        if tau[j] > tau_max[j]:
            tau[j] = tau_max[j]
        elif tau[j] < -tau_max[j]:
            tau[j] = -tau_max[j]
    outside = False
    for j in range(6):
        if abs(q[j] - guard[j, 0]) > guard[j, 1] or abs(dq[j]) > guard[j, 2]:
            outside = True
    return outside
