"""The joint side of the catch controller: the rear legs' kneeling hold and the joint limits
the controller keeps to itself, so that the safety layer (the last line, not the mechanism)
never has to intervene."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from quadcatch.catching.controller.layout import REAR_MASK, frozen
from quadcatch.conventions import CONTROL_DT_S
from quadcatch.robot.go1_constants import N_JOINTS
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.safety import SafetyConfig, torque_bounds


class RearHold:
    """The rear legs' part of a hold command (``state → JointCommand``; the simulator's or the
    hardware's ``kneel_hold_command``), cached while the command object is the same one.

    Attributes (after :meth:`update`): ``tau`` (6,) the rear feed-forward torques [N m];
    ``q_des``, ``dq_des``, ``kp``, ``kd`` (12,) with the front entries zero.
    """

    def __init__(self, hold_command: Callable[[RobotState], JointCommand]) -> None:
        self._hold = hold_command
        self._cached: JointCommand | None = None
        self.tau = np.zeros(int(REAR_MASK.sum()))
        self.q_des = np.zeros(N_JOINTS)
        self.dq_des = self.kp = self.kd = frozen(np.zeros(N_JOINTS))

    def update(self, state: RobotState) -> None:
        """Take the hold command for ``state`` (recomputed whenever another one comes)."""
        hold = self._hold(state)
        if hold is self._cached:
            return
        self._cached = hold
        z = np.zeros(N_JOINTS)
        self.tau = np.asarray(hold.tau_ff_nm, dtype=float)[REAR_MASK].copy()
        self.q_des = np.where(REAR_MASK, hold.q_des_rad, 0.0)
        self.dq_des = frozen(np.where(REAR_MASK, hold.dq_des_rad_s, z))
        self.kp = frozen(np.where(REAR_MASK, hold.kp_nm_rad, z))
        self.kd = frozen(np.where(REAR_MASK, hold.kd_nms_rad, z))


class JointLimitGuard:
    """Keep a command inside the joint limits the safety layer enforces, in place: a front joint
    past its soft position limit, or over its velocity limit, gets no torque pushing it further
    (the restoring bound of :func:`~quadcatch.robot.safety.torque_bounds`), and the rear targets
    move at most the target-rate limit per tick from the previous target (from the measured pose
    on the first tick). Inside the limits nothing changes.

    Args:
        limits: the bounds (the safety layer's defaults).
    """

    def __init__(self, limits: SafetyConfig | None = None) -> None:
        self.limits = SafetyConfig() if limits is None else limits
        self._q_lo = self.limits.soft_lower_rad
        self._q_hi = self.limits.soft_upper_rad
        self._rate_step = self.limits.target_rate_max_rad_s * CONTROL_DT_S
        mid6 = 0.5 * (self._q_hi[:6] + self._q_lo[:6])
        half6 = 0.5 * (self._q_hi[:6] - self._q_lo[:6])
        # the front bounds as floats, for the per-tick check in plain Python
        self._rows6 = list(
            zip(
                mid6.tolist(),
                half6.tolist(),
                self.limits.velocity_max_rad_s[:6].tolist(),
                strict=True,
            )
        )
        #: the front joints' band (6, 3): mid, half-width [rad], velocity limit [rad/s]
        self.front_band = np.array(self._rows6)
        self.reset()

    def reset(self) -> None:
        """Forget the previous rear target (the next one is rated from the measured pose)."""
        self._prev_q_des: np.ndarray | None = None
        self._prev_active = np.zeros(N_JOINTS, dtype=bool)
        self._settled: np.ndarray | None = None  # the rear target the rate limit let through

    def respect(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_des: np.ndarray,
        tau: np.ndarray,
        rear: RearHold,
        ql: list[float] | None = None,
        front_outside: bool | None = None,
    ) -> None:
        """Bound ``tau`` (12,) [N m] and ``q_des`` (12,) [rad] in place for the measured ``q``
        [rad], ``dq`` [rad/s] (``ql``: ``q`` as floats, when the caller has it); ``rear`` gives
        which joints are position-controlled and their hold target; ``front_outside``: whether
        a front joint is outside :attr:`front_band`, when the caller checked already (the
        compiled law does)."""
        if front_outside is None:
            qf = q[:6].tolist() if ql is None else ql[:6]
            rows = zip(qf, dq[:6].tolist(), self._rows6, strict=True)
            front_outside = any(abs(qj - mid) > half or abs(dqj) > vmax
                                for qj, dqj, (mid, half, vmax) in rows)  # fmt: skip
        if front_outside:
            lo, hi = torque_bounds(self.limits, q, dq)
            np.clip(tau[:6], lo[:6], hi[:6], out=tau[:6])
        if self._settled is rear.q_des:
            return  # the rear targets reached their (unchanged) hold target: nothing to rate
        active = rear.kp > 0
        ref = np.clip(q, self._q_lo, self._q_hi)
        if self._prev_q_des is not None:
            ref = np.where(self._prev_active, self._prev_q_des, ref)
        rated = np.clip(q_des, ref - self._rate_step, ref + self._rate_step)
        if np.array_equal(rated[active], q_des[active]):
            self._settled = rear.q_des
        q_des[:] = np.where(active, rated, q_des)
        self._prev_q_des = np.where(active, q_des, q)
        self._prev_active = active
