"""The rear legs' hold and the joint limits the controller keeps to itself."""

from __future__ import annotations

import numpy as np

from quadcatch.catching.controller.joints import JointLimitGuard, RearHold
from quadcatch.robot.go1_constants import kneel_q
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.safety import SafetyConfig


def _state(q: np.ndarray, dq: np.ndarray | None = None) -> RobotState:
    z = np.zeros(12)
    return RobotState(0.0, q, z if dq is None else dq, z, np.array([1.0, 0, 0, 0]), np.zeros(3),
                      np.zeros(3))  # fmt: skip


def test_the_rear_hold_keeps_only_the_rear_entries_and_caches_by_identity():
    cmd = JointCommand.pd(kneel_q(), 50.0, 1.0, tau_ff_nm=np.arange(12.0))
    calls = []

    def hold(state: RobotState) -> JointCommand:
        calls.append(state)
        return cmd

    rear = RearHold(hold)
    rear.update(_state(kneel_q()))
    np.testing.assert_array_equal(rear.tau, np.arange(6.0, 12.0))
    np.testing.assert_array_equal(rear.kp[:6], 0.0)
    np.testing.assert_array_equal(rear.kp[6:], 50.0)
    np.testing.assert_array_equal(rear.q_des[6:], kneel_q()[6:])
    first = rear.q_des
    rear.update(_state(kneel_q()))
    assert rear.q_des is first and len(calls) == 2  # asked every tick, rebuilt only on change


def test_inside_the_limits_nothing_changes():
    guard = JointLimitGuard()
    rear = RearHold(lambda s: JointCommand.pd(kneel_q(), 50.0, 1.0))
    q = kneel_q()
    rear.update(_state(q))
    tau, q_des = np.full(12, 3.0), rear.q_des.copy()
    q_des[:6] = q[:6]
    guard.respect(q, np.zeros(12), q_des, tau, rear)
    np.testing.assert_array_equal(tau, 3.0)
    np.testing.assert_array_equal(q_des[6:], kneel_q()[6:])


def test_a_front_joint_past_its_soft_limit_gets_no_torque_pushing_it_further():
    guard, cfg = JointLimitGuard(), SafetyConfig()
    rear = RearHold(lambda s: JointCommand.pd(kneel_q(), 50.0, 1.0))
    q = kneel_q()
    q[1] = cfg.soft_upper_rad[1] + 0.05
    rear.update(_state(q))
    tau = np.full(12, 5.0)
    guard.respect(q, np.zeros(12), rear.q_des.copy(), tau, rear)
    assert tau[1] <= 0.0  # restoring only
    assert tau[0] == 5.0 and tau[2] == 5.0


def test_the_rear_target_moves_at_most_the_rate_limit_per_tick():
    guard, cfg = JointLimitGuard(), SafetyConfig()
    far = kneel_q()
    far[6:] += 0.3
    rear = RearHold(lambda s: JointCommand.pd(far, 50.0, 1.0))
    q = kneel_q()
    rear.update(_state(q))
    step = cfg.target_rate_max_rad_s[6:] * 0.001
    q_des = rear.q_des.copy()
    guard.respect(q, np.zeros(12), q_des, np.zeros(12), rear)
    np.testing.assert_allclose(q_des[6:] - q[6:], step)
    q_des2 = rear.q_des.copy()
    guard.respect(q, np.zeros(12), q_des2, np.zeros(12), rear)  # from the previous target
    np.testing.assert_allclose(q_des2[6:] - q[6:], 2 * step)
    guard.reset()
    q_des3 = rear.q_des.copy()
    guard.respect(q, np.zeros(12), q_des3, np.zeros(12), rear)  # from the measured pose again
    np.testing.assert_allclose(q_des3[6:] - q[6:], step)
