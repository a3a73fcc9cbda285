"""The 1 kHz stand-up tracker: mirroring, the PD + feed-forward law (paper Eq. (3)), clamping,
the final hold."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.errors import ConfigError
from quadcatch.robot import go1_constants as g1
from quadcatch.robot.interface import RobotState
from quadcatch.standup.artifact import interpolate, load_artifact
from quadcatch.standup.tracking import StandupTracker, TrackingConfig, mirror_to_joints

DENSE = interpolate(load_artifact().trajectory)
I = g1.joint_index


def _state(q: np.ndarray, dq: np.ndarray) -> RobotState:
    return RobotState(0.0, q, dq, np.zeros(12), np.array([1.0, 0, 0, 0]), np.zeros(3), np.zeros(3))


def test_mirroring_left_equals_right_and_halves_the_torque() -> None:
    q, dq, tau = mirror_to_joints(DENSE)
    np.testing.assert_allclose(dq[:, I("FL", "calf")], DENSE.v[:, 4])
    for a, b in (("FR", "FL"), ("RR", "RL")):
        for kind in ("thigh", "calf"):
            np.testing.assert_array_equal(q[:, I(a, kind)], q[:, I(b, kind)])
            np.testing.assert_array_equal(tau[:, I(a, kind)], tau[:, I(b, kind)])
    np.testing.assert_allclose(q[:, I("FR", "thigh")], DENSE.q[:, 3])
    np.testing.assert_allclose(q[:, I("RL", "calf")], DENSE.q[:, 6])
    np.testing.assert_allclose(tau[:, I("RR", "calf")], 0.5 * DENSE.tau_nm[:, 3])
    # abduction: from the standing to the kneeling keyframe, no feed-forward
    np.testing.assert_allclose(q[0, I("FR", "hip")], g1.home_q()[I("FR", "hip")])
    np.testing.assert_allclose(q[-1, I("FL", "hip")], g1.kneel_q()[I("FL", "hip")])
    assert np.all(tau[:, I("FL", "hip")] == 0)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 0.999), st.integers(0, 2**31 - 1))
def test_torque_is_pd_plus_feedforward_within_limits(frac: float, seed: int) -> None:
    trk = StandupTracker(DENSE)
    rng = np.random.default_rng(seed)
    i = round(frac * (trk.n - 1))
    t = i * trk.dt_s
    q = trk.q_d[i] + rng.normal(0, 0.05, 12)
    dq = rng.normal(0, 0.5, 12)
    expected = trk.kp * (trk.q_d[i] - q) + trk.kd * (trk.dq_d[i] - dq) + trk.tau_d[i]
    expected = np.clip(expected, -g1.TORQUE_LIMITS_NM, g1.TORQUE_LIMITS_NM)
    np.testing.assert_allclose(trk.torque(t, q, dq), expected, atol=1e-12)
    # motor-PD form: the motor evaluates the same law (then clamps)
    cmd = trk.command(t, _state(q, dq))
    lim = g1.TORQUE_LIMITS_NM
    np.testing.assert_allclose(np.clip(cmd.torque_at(q, dq), -lim, lim), expected, atol=1e-12)
    # torque form: evaluated and clamped here
    trk2 = StandupTracker(DENSE, TrackingConfig(motor_pd=False))
    cmd2 = trk2.command(t, _state(q, dq))
    np.testing.assert_allclose(cmd2.tau_ff_nm, expected, atol=1e-12)
    assert np.all(cmd2.kp_nm_rad == 0) and np.all(cmd2.kd_nms_rad == 0)


def test_large_errors_are_clamped() -> None:
    trk = StandupTracker(DENSE)
    tau = trk.torque(0.0, trk.q_d[0] - 10.0, np.zeros(12))
    np.testing.assert_allclose(tau, g1.TORQUE_LIMITS_NM)


def test_hold_after_the_plan() -> None:
    trk = StandupTracker(DENSE)
    assert trk.done(trk.duration_s) and not trk.done(0.5 * trk.duration_s)
    q = g1.kneel_q()
    np.testing.assert_allclose(trk.torque(trk.duration_s + 3.0, q, np.zeros(12)), trk.tau_d[-1])
    hold = trk.hold_command()
    np.testing.assert_allclose(hold.torque_at(q, np.zeros(12)), trk.tau_d[-1])


def test_pd_only_has_no_feedforward() -> None:
    trk = StandupTracker(DENSE, TrackingConfig(feedforward=False))
    i = 400
    q = trk.q_d[i].copy()
    np.testing.assert_allclose(trk.torque(i * trk.dt_s, q, trk.dq_d[i]), 0.0, atol=1e-12)


def test_bad_gains_are_refused() -> None:
    with pytest.raises(ConfigError, match="kp_leg_nm_rad"):
        TrackingConfig(kp_leg_nm_rad=-1.0)
    with pytest.raises(ConfigError, match="torque_scale"):
        TrackingConfig(torque_scale=1.5)
