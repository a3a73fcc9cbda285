"""The :class:`Robot` protocol: what a controller may read and command, on the simulated and on
the real Go1 alike.

Measured state only — what a real Go1 reports (joint encoders, motor torque estimates, the IMU).
Ground truth that only a simulator knows (the trunk's world pose, contacts) lives on the simulator
(:mod:`quadcatch.sim.world`), never here. Commands follow the Unitree low-level SDK's per-motor
form, so that the same command drives both: the motor computes
``τ = kp (q_des − q) + kd (dq_des − dq) + tau_ff``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from quadcatch.robot.go1_constants import N_JOINTS


@dataclass(frozen=True)
class RobotState:
    """Measured state at one control tick (joint order: FR, FL, RR, RL × hip, thigh, calf).

    Attributes:
        t_s: time on the episode clock [s].
        q_rad: joint positions [rad], (12,).
        dq_rad_s: joint velocities [rad/s], (12,).
        tau_nm: joint torques as the motors report them [N m], (12,).
        imu_quat_wxyz: trunk orientation, world ← trunk, (4,) (w, x, y, z).
        imu_gyro_rad_s: trunk angular velocity in the trunk frame [rad/s], (3,).
        imu_acc_m_s2: specific force in the trunk frame [m/s²], (3,).
    """

    t_s: float
    q_rad: np.ndarray
    dq_rad_s: np.ndarray
    tau_nm: np.ndarray
    imu_quat_wxyz: np.ndarray
    imu_gyro_rad_s: np.ndarray
    imu_acc_m_s2: np.ndarray


_COMMAND_FIELDS = ("q_des_rad", "dq_des_rad_s", "kp_nm_rad", "kd_nms_rad", "tau_ff_nm")
_ZERO12 = np.zeros(N_JOINTS)
_ZERO12.flags.writeable = False


@dataclass(frozen=True)
class JointCommand:
    """Per-motor command in the Unitree SDK's form, (12,) each.

    ``τ = kp (q_des − q) + kd (dq_des − dq) + tau_ff``; a pure torque command has kp = kd = 0.
    """

    q_des_rad: np.ndarray
    dq_des_rad_s: np.ndarray
    kp_nm_rad: np.ndarray
    kd_nms_rad: np.ndarray
    tau_ff_nm: np.ndarray

    def __post_init__(self) -> None:
        # Hot path (built every 1 ms tick): convert only what is not already a float64 (12,)
        # array; then one concatenation checks finiteness (NaN/inf propagate through the sum)
        # and the gains' signs.
        fields = []
        for name in _COMMAND_FIELDS:
            a = getattr(self, name)
            if type(a) is not np.ndarray or a.dtype != np.float64:
                a = np.asarray(a, dtype=float)
                object.__setattr__(self, name, a)
            if a.shape != (N_JOINTS,):
                raise ValueError(f"JointCommand.{name} must have shape (12,), got {a.shape}")
            fields.append(a)
        flat = np.concatenate(fields)
        if not math.isfinite(flat.sum()):
            bad = [
                n for n, a in zip(_COMMAND_FIELDS, fields, strict=True) if not np.isfinite(a).all()
            ]
            raise ValueError(f"JointCommand.{', '.join(bad)} has non-finite entries")
        if flat[2 * N_JOINTS : 4 * N_JOINTS].min() < 0:
            raise ValueError("JointCommand gains must be non-negative")

    @classmethod
    def torque(cls, tau_nm: np.ndarray) -> JointCommand:
        z = _ZERO12
        return cls(z, z, z, z, np.asarray(tau_nm, dtype=float))

    @classmethod
    def pd(
        cls,
        q_des_rad: np.ndarray,
        kp_nm_rad: float | np.ndarray,
        kd_nms_rad: float | np.ndarray,
        dq_des_rad_s: np.ndarray | None = None,
        tau_ff_nm: np.ndarray | None = None,
    ) -> JointCommand:
        z = np.zeros(N_JOINTS)
        return cls(
            np.asarray(q_des_rad, dtype=float),
            z if dq_des_rad_s is None else np.asarray(dq_des_rad_s, dtype=float),
            np.broadcast_to(np.asarray(kp_nm_rad, dtype=float), (N_JOINTS,)).copy(),
            np.broadcast_to(np.asarray(kd_nms_rad, dtype=float), (N_JOINTS,)).copy(),
            z if tau_ff_nm is None else np.asarray(tau_ff_nm, dtype=float),
        )

    def torque_at(self, q_rad: np.ndarray, dq_rad_s: np.ndarray) -> np.ndarray:
        """The torque this command asks for at the given joint state [N m]."""
        result: np.ndarray = (
            self.kp_nm_rad * (self.q_des_rad - q_rad)
            + self.kd_nms_rad * (self.dq_des_rad_s - dq_rad_s)
            + self.tau_ff_nm
        )
        return result


@runtime_checkable
class Robot(Protocol):
    """A Go1, simulated or real, driven at a fixed control period."""

    @property
    def control_dt_s(self) -> float:
        """Control period [s] (1 ms)."""
        ...

    def state(self) -> RobotState:
        """The latest measured state."""
        ...

    def command(self, cmd: JointCommand) -> None:
        """Set the command applied from the next tick on (passes the safety layer first)."""
        ...

    def step(self) -> RobotState:
        """Advance one control period (sim: physics substeps; hardware: wait for the next tick)
        and return the new measured state."""
        ...
