"""The safety filter's fast path (:meth:`SafetyLayer._passes`: does a command need no change?)
as a numba kernel, for the compiled per-tick path (``SafetyLayer(compiled=True)``; the episode's
``tick_path = "compiled"``). The same comparisons and the same torque arithmetic,
``τ = k_p (q_d − q) + k_d (q̇_d − q̇) + τ_ff``, joint by joint in the same order: the same bits as
the Python loop (``tests/robot/test_safety.py``). Imported only where numba is
installed."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def passes(  # pragma: no cover - compiled; tested against the Python loop
    q: np.ndarray, dq: np.ndarray, kp: np.ndarray, kd: np.ndarray, tff: np.ndarray,
    qd: np.ndarray, dqd: np.ndarray, limits: np.ndarray, kp_max: float, kd_max: float,
    prev: np.ndarray, prev_on: np.ndarray, tau: np.ndarray, new_prev: np.ndarray,
    new_on: np.ndarray,
) -> bool:  # fmt: skip
    """Whether the command passes every limit unchanged (NaN fails every comparison); if so,
    its torques into ``tau`` and the next tick's rate references into ``new_prev``, ``new_on``.

    Args:
        q, dq: the measured joint state [rad], [rad/s] (12,).
        kp, kd, tff, qd, dqd: the command's fields (12,).
        limits: per joint (lo, hi, v_max, τ_max, target step) (12, 5).
        kp_max, kd_max: the gain limits.
        prev, prev_on: the previous targets and which joints were under PD (the measured ``q``
            and all False on the first tick).
    """
    for j in range(q.shape[0]):
        qj, dqj, kpj, kdj, tffj = q[j], dq[j], kp[j], kd[j], tff[j]
        qdj, dqdj = qd[j], dqd[j]
        lo, hi, vmax, tmax, step = (
            limits[j, 0],
            limits[j, 1],
            limits[j, 2],
            limits[j, 3],
            limits[j, 4],
        )
        if kpj > kp_max or kdj > kd_max or not (lo <= qj <= hi) or not (-vmax <= dqj <= vmax):
            return False
        if kpj > 0:
            ref = prev[j] if prev_on[j] else qj
            if not (lo <= qdj <= hi) or not (-step <= qdj - ref <= step):
                return False
            new_prev[j] = qdj
            new_on[j] = True
        else:
            new_prev[j] = qj
            new_on[j] = False
        if kdj > 0 and not (-vmax <= dqdj <= vmax):
            return False
        t = kpj * (qdj - qj) + kdj * (dqdj - dqj) + tffj
        if not (-tmax <= t <= tmax) or not (-tmax <= tffj <= tmax):
            return False
        tau[j] = t
    return True
