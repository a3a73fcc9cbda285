"""The catch controller's per-tick law compiled (``CatchControllerConfig.compiled``, issue 33):
the trunk pose, the front feet's kinematics, the Cartesian PD with the parts' shaping, the
gravity compensation, the torque clamp and the joint-limit check in two numba calls
(:mod:`quadcatch.catching.controller.law_kernels`) instead of some forty numpy calls.

The same law as the numpy reference path of :meth:`CatchController.step` to rounding (≈ 1e-13 N
m, ``tests/catching/controller/test_compiled_law.py``), not bit for bit (the reference's 3×3
products are BLAS kernels with fused multiply-adds): an opt-in recorded in the controller's
config, hence in every campaign id.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from quadcatch.catching.controller.layout import GRAVITY_C
from quadcatch.errors import ConfigError
from quadcatch.robot.go1_constants import FRONT_LEGS, LEGS
from quadcatch.robot.interface import RobotState
from quadcatch.robot.kinematics import L1, L2, leg_table, link_tables


def _kernels() -> Any:
    try:
        from quadcatch.catching.controller import law_kernels
    except ImportError:
        raise ConfigError(
            "the compiled control law needs numba (pip install numba); without it set the "
            "controller's compiled = false (the numpy reference)"
        ) from None
    return law_kernels


class CompiledLaw:
    """The buffers and constants of the compiled law, and its two calls.

    Args:
        kd_joint_nm_s_rad: the joint damping K_d,joint [N m s/rad].
        tau_max_nm: the torque limits (12,) [N m].
        guard: the joint-limit guard's front band (6, 3): mid, half-width [rad], velocity
            limit [rad/s].
        gravity: whether the legs' weight is compensated.
    """

    def __init__(
        self, kd_joint_nm_s_rad: float, tau_max_nm: np.ndarray, guard: np.ndarray, gravity: bool
    ) -> None:
        k = _kernels()
        self._measure, self._torques = k.measure, k.torques
        self._legs = leg_table(LEGS)
        self._hips, self._vecs, self._masses = link_tables(FRONT_LEGS)
        self._kdj = float(kd_joint_nm_s_rad)
        self._tau_max = np.ascontiguousarray(tau_max_nm, dtype=float)
        self._guard = np.ascontiguousarray(guard, dtype=float)
        self._gravity = bool(gravity)
        self._g_C = np.ascontiguousarray(GRAVITY_C, dtype=float)
        self.R = np.empty((3, 3))
        self.p = np.empty(3)
        self.P = np.empty((2, 3))
        self.J = np.empty((2, 3, 3))
        self.V = np.empty((2, 3))
        self._gains3: dict[int, tuple[float | np.ndarray, np.ndarray]] = {}
        self._warm_up()

    def _warm_up(self) -> None:
        """Call both kernels once on the types of a tick, so that numba compiles them (or loads
        them from its disk cache) here and not in the first control tick — on a robot the
        first tick must not stall."""
        z12, quat = np.zeros(12), np.array([1.0, 0.0, 0.0, 0.0])
        self._measure(z12, z12, quat, np.eye(3), np.zeros(3), True, self._legs, L1, L2,
                      self.R, self.p, self.P, self.J, self.V)  # fmt: skip
        self._torques(
            np.zeros((2, 3)), 0.0, np.zeros(3), np.zeros(3), 0.0, 0.0, math.inf, self.R, self.p,
            self.P, self.J, self.V, z12, z12, self._kdj, self._gravity, self._g_C, self._hips,
            self._vecs, self._masses, self._tau_max, np.zeros(6), self._guard, np.empty(12),
        )  # fmt: skip

    def gain3(self, gain: float | np.ndarray) -> np.ndarray:
        """``gain`` per axis (3,), cached per gain object (the controller's gains are its
        config's: a handful of objects)."""
        hit = self._gains3.get(id(gain))
        if hit is not None and hit[0] is gain:
            return hit[1]
        arr = gains3(gain)
        if len(self._gains3) > 16:  # not the config's (a gain computed per tick): no cache
            self._gains3.clear()
        self._gains3[id(gain)] = (gain, arr)
        return arr

    def measure(
        self, state: RobotState, R_C_w: np.ndarray, p_ref: np.ndarray, use_rear: bool
    ) -> None:
        """Fill :attr:`R`, :attr:`p` (the trunk's pose in C) and :attr:`P`, :attr:`J`,
        :attr:`V` (the front feet in the trunk frame) from the measured ``state``; ``R_C_w``,
        ``p_ref``: the pose estimate's anchors (:meth:`TrunkPoseEstimator.anchors`).

        Raises:
            ValueError: the IMU quaternion is zero or not finite.
        """
        ok = self._measure(
            _f64(state.q_rad), _f64(state.dq_rad_s), _f64(state.imu_quat_wxyz), _f64(R_C_w),
            _f64(p_ref), bool(use_rear), self._legs, L1, L2, self.R, self.p, self.P, self.J, self.V,
        )  # fmt: skip
        if not ok:
            raise ValueError(f"not a quaternion: {state.imu_quat_wxyz!r}")

    def torques(
        self,
        state: RobotState,
        feet_C: np.ndarray,
        follow: float,
        kp: np.ndarray,
        kd: np.ndarray,
        glide_rate_m_s: float,
        vz_des_m_s: float,
        bound_n: float | None,
        rear_tau: np.ndarray,
    ) -> tuple[np.ndarray, bool]:
        """The 12 clamped joint torques [N m] (a new array) and whether a front joint is outside
        the guard's band, from the buffers :meth:`measure` filled (arguments:
        :func:`~quadcatch.catching.controller.law_kernels.torques`)."""
        tau = np.empty(12)
        outside = self._torques(
            feet_C, float(follow), kp, kd, float(glide_rate_m_s), float(vz_des_m_s),
            math.inf if bound_n is None else float(bound_n), self.R, self.p, self.P, self.J,
            self.V, _f64(state.q_rad), _f64(state.dq_rad_s), self._kdj, self._gravity,
            self._g_C, self._hips, self._vecs, self._masses, self._tau_max, rear_tau,
            self._guard, tau,
        )  # fmt: skip
        return tau, bool(outside)


def _f64(a: np.ndarray) -> np.ndarray:
    """``a`` as a contiguous float64 array (itself when it is one already: the common case)."""
    if a.dtype == np.float64 and a.flags.c_contiguous:
        return a
    return np.ascontiguousarray(a, dtype=np.float64)


def gains3(gain: float | np.ndarray) -> np.ndarray:
    """A gain per axis (3,) from a scalar or a per-axis array."""
    if isinstance(gain, np.ndarray):
        return np.ascontiguousarray(gain, dtype=float)
    return np.full(3, float(gain))
