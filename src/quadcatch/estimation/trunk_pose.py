"""The trunk's pose in the catch frame C from measured state (IMU orientation + rear-foot
odometry), as the catching controller needs it on a robot that does not know its pose."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from quadcatch.geometry import quat_to_matrix
from quadcatch.robot.go1_constants import LEGS, REAR_LEGS
from quadcatch.robot.interface import RobotState


class LegKinematics(Protocol):
    """What the controller needs from the leg kinematics (``quadcatch.robot.kinematics``)."""

    def foot_position(self, leg: str, q_leg: np.ndarray) -> np.ndarray: ...

    def foot_jacobian(self, leg: str, q_leg: np.ndarray) -> np.ndarray: ...


class TrunkPoseEstimator:
    """The trunk's pose in C from measured state: IMU orientation + rear-foot odometry.

    At :meth:`reset` the true pose ``T_C_trunk0`` is given (the catch frame is defined from the
    kneeling pose, so the pose at the start is known by construction); it fixes the IMU's yaw
    reference (``R_C_imuworld``) and the rear feet's anchors in C. Afterwards

    * ``R_C_trunk = R_C_imuworld · R_imuworld_trunk(IMU)``,
    * ``p_C_trunk = mean over rear legs of (anchor_C − R_C_trunk · foot_trunk(q_rear))``,

    i.e. the rear feet are assumed not to slip (they rest on the ground during the catch).
    """

    def __init__(self, kinematics: LegKinematics, use_rear_feet: bool = True) -> None:
        self._kin = kinematics
        # the kinematics' float-level foot position when it has one (the project's analytic
        # kinematics: ``foot_position_floats``): no arrays per rear leg on the 1 kHz path
        self._fp_floats = getattr(kinematics, "foot_position_floats", None)
        self._use_rear = use_rear_feet
        self._R_C_w = np.eye(3)
        self._p0 = np.zeros(3)
        self._anchors: dict[str, np.ndarray] = {}
        self._ready = False

    def reset(self, state: RobotState, T_C_trunk0: np.ndarray) -> None:
        T = np.asarray(T_C_trunk0, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError(f"T_C_trunk0 must be a finite 4×4 transform, got shape {T.shape}")
        R0 = T[:3, :3]
        self._R_C_w = R0 @ quat_to_matrix(state.imu_quat_wxyz).T
        self._p0 = T[:3, 3].copy()
        q = np.asarray(state.q_rad, dtype=float)
        self._anchors = {
            leg: self._p0 + R0 @ self._kin.foot_position(leg, _leg_q(q, leg)) for leg in REAR_LEGS
        }
        self._anchor_mean: np.ndarray = np.asarray(sum(self._anchors.values()) / len(REAR_LEGS))
        self._ready = True

    def anchors(self) -> tuple[np.ndarray, np.ndarray, bool]:
        """What :meth:`pose` computes from: ``(R_C_imuworld (3, 3), p_ref (3,) [m], use_rear)``
        with ``p_ref`` the rear feet's mean anchor (or the start position without them) — for
        a compiled pose (:mod:`quadcatch.catching.controller.law_kernels`)."""
        if not self._ready:
            raise RuntimeError("TrunkPoseEstimator.reset() must be called first")
        return self._R_C_w, (self._anchor_mean if self._use_rear else self._p0), self._use_rear

    def pose(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """(R_C_trunk (3,3), p_C_trunk (3,)) at this state."""
        if not self._ready:
            raise RuntimeError("TrunkPoseEstimator.reset() must be called first")
        R = self._R_C_w @ quat_to_matrix(state.imu_quat_wxyz)
        if not self._use_rear:
            return R, self._p0
        # mean over the rear legs of (anchor − R·foot) = mean anchor − R·(mean foot)
        q = state.q_rad
        fpf = self._fp_floats
        if fpf is not None:
            ql = q.tolist()
            a0, a1, a2 = fpf("RR", ql[6], ql[7], ql[8])
            b0, b1, b2 = fpf("RL", ql[9], ql[10], ql[11])
            half = np.array([0.5 * (a0 + b0), 0.5 * (a1 + b1), 0.5 * (a2 + b2)])
        else:
            fp = self._kin.foot_position
            half = 0.5 * (fp("RR", q[6:9]) + fp("RL", q[9:12]))
        return R, self._anchor_mean - R @ half


def _leg_q(q: np.ndarray, leg: str) -> np.ndarray:
    i = LEGS.index(leg) * 3
    return np.asarray(q[i : i + 3], dtype=float)
