"""What the catch controller's parts share: the front legs' joint layout, the feet's lateral
directions, the kinematics adapter and the fast :class:`JointCommand` of the 1 kHz path."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from quadcatch.conventions import GRAVITY_M_S2
from quadcatch.estimation.trunk_pose import LegKinematics
from quadcatch.robot import kinematics
from quadcatch.robot.go1_constants import FRONT_LEGS, LEGS, N_JOINTS, REAR_LEGS
from quadcatch.robot.interface import JointCommand

GRAVITY_C = np.array([0.0, 0.0, -GRAVITY_M_S2])
FRONT_SLICES = {leg: slice(LEGS.index(leg) * 3, LEGS.index(leg) * 3 + 3) for leg in FRONT_LEGS}
REAR_MASK = np.zeros(N_JOINTS, dtype=bool)
for _leg in REAR_LEGS:
    REAR_MASK[LEGS.index(_leg) * 3 : LEGS.index(_leg) * 3 + 3] = True
#: +1 for the left foot, −1 for the right: y is to the left in C and in the trunk frame
LATERAL_SIGN = {"FL": 1.0, "FR": -1.0}
#: the feet's lateral unit directions from the catch point, rows in ``FRONT_LEGS`` order
LATERAL_ROWS = np.array([[0.0, LATERAL_SIGN[leg], 0.0] for leg in FRONT_LEGS])
# the joint layout the hot path relies on: front legs are joints 0–5, rear legs 6–11
if FRONT_LEGS != LEGS[:2] or REAR_LEGS != LEGS[2:]:  # pragma: no cover - go1_constants changed
    raise ImportError("the catch controller needs the joint order FR, FL, RR, RL")

PositionAndJacobian = Callable[[str, np.ndarray], tuple[np.ndarray, np.ndarray]]


def position_and_jacobian(kin: LegKinematics) -> PositionAndJacobian:
    """The kinematics' one-pass FK + Jacobian when it has one (``foot_position_and_jacobian``),
    else the two calls."""
    fpj = getattr(kin, "foot_position_and_jacobian", None)
    if callable(fpj):
        result: PositionAndJacobian = fpj
        return result

    def both(leg: str, q_leg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return kin.foot_position(leg, q_leg), kin.foot_jacobian(leg, q_leg)

    return both


class ModuleKinematics:
    """Adapter: the module-level functions of :mod:`quadcatch.robot.kinematics` as a
    :class:`~quadcatch.estimation.trunk_pose.LegKinematics`."""

    def __init__(self) -> None:
        self._fp = kinematics.foot_position
        self._fj = kinematics.foot_jacobian
        self.foot_position_and_jacobian = kinematics.foot_position_and_jacobian
        self.foot_position_floats = kinematics.foot_position_floats
        self.feet_position_and_jacobian = kinematics.feet_position_and_jacobian

    def foot_position(self, leg: str, q_leg: np.ndarray) -> np.ndarray:
        return np.asarray(self._fp(leg, q_leg), dtype=float)

    def foot_jacobian(self, leg: str, q_leg: np.ndarray) -> np.ndarray:
        return np.asarray(self._fj(leg, q_leg), dtype=float)


def numpy_gravity(q: np.ndarray, ql: list[float], g_trunk: np.ndarray) -> np.ndarray:
    """The front legs' gravity torques by the reference kinematics (numpy's products)."""
    result: np.ndarray = kinematics.gravity_torques(FRONT_LEGS, (ql[0:3], ql[3:6]), g_trunk)
    return result.reshape(6)


def frozen(a: np.ndarray) -> np.ndarray:
    """A read-only float copy of ``a``."""
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def fast_joint_command(
    q_des: np.ndarray, dq_des: np.ndarray, kp: np.ndarray, kd: np.ndarray, tau: np.ndarray
) -> JointCommand:
    """A :class:`JointCommand` from arrays that are (12,) floats by construction: the shape and
    sign checks of ``JointCommand.__post_init__`` hold already (gains come from a validated hold
    command), so only finiteness is checked here, in one float sum (NaN and ±inf propagate
    through it; a sum that overflows goes the slow way, which validates properly) — the
    constructor's checks cost more than the whole control law on this hot path. The safety
    layer re-validates whatever it sends on."""
    if not math.isfinite(sum(tau.tolist()) + sum(q_des.tolist())):
        return JointCommand(q_des, dq_des, kp, kd, tau)  # raises, naming the bad field
    cmd = object.__new__(JointCommand)
    object.__setattr__(cmd, "q_des_rad", q_des)
    object.__setattr__(cmd, "dq_des_rad_s", dq_des)
    object.__setattr__(cmd, "kp_nm_rad", kp)
    object.__setattr__(cmd, "kd_nms_rad", kd)
    object.__setattr__(cmd, "tau_ff_nm", tau)
    return cmd
