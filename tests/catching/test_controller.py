"""The catching controller: the Cartesian PD law, the trunk-pose estimate, the closing rule and
the target freeze (seed paper Sec. III-D2)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.catching.controller import CatchController
from quadcatch.catching.controller.target import FeetState
from quadcatch.catching.controller_config import CatchControllerConfig
from quadcatch.catching.presets import controller_config
from quadcatch.errors import ConfigError
from quadcatch.estimation.trunk_pose import TrunkPoseEstimator
from quadcatch.geometry import quat_to_matrix as quat_wxyz_to_matrix
from quadcatch.robot import kinematics
from quadcatch.robot.go1_constants import (
    JOINT_LOWER_RAD,
    JOINT_UPPER_RAD,
    KNEEL_TRUNK_QUAT,
    TORQUE_LIMITS_NM,
    kneel_q,
)
from quadcatch.robot.interface import JointCommand, RobotState


class BoxWorkspace:
    """A box-shaped stand-in workspace with a known nearest point (clipping)."""

    def __init__(self, lo: tuple[float, float, float], hi: tuple[float, float, float]) -> None:
        self.lo = np.array(lo)
        self.hi = np.array(hi)
        self.nominal_center_C = 0.5 * (self.lo + self.hi)

    def nearest_reachable(self, p_C: np.ndarray, closed: bool) -> np.ndarray:
        return np.clip(p_C, self.lo, self.hi)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def _state(t: float, q: np.ndarray, dq: np.ndarray | None = None, quat=KNEEL_TRUNK_QUAT):
    z = np.zeros(12)
    return RobotState(
        t_s=t,
        q_rad=np.asarray(q, dtype=float),
        dq_rad_s=z if dq is None else np.asarray(dq, dtype=float),
        tau_nm=z,
        imu_quat_wxyz=np.asarray(quat, dtype=float),
        imu_gyro_rad_s=np.zeros(3),
        imu_acc_m_s2=np.zeros(3),
    )


def _T_C_trunk0() -> np.ndarray:
    """The kneeling trunk in C: rotation = world ← trunk (C's axes are the world's here), origin
    such that the front hips' midpoint (0.1881, 0, 0) in the trunk frame is C's origin."""
    R = quat_wxyz_to_matrix(np.array(KNEEL_TRUNK_QUAT))
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ np.array([0.1881, 0.0, 0.0])
    return T


def _hold(state: RobotState) -> JointCommand:
    return JointCommand.pd(kneel_q(), 50.0, 1.0)


WS = BoxWorkspace((0.17, -0.10, -0.25), (0.33, 0.10, 0.15))


def _controller(**kw) -> CatchController:
    cfg = CatchControllerConfig(**({"t_thresh_s": 0.1} | kw))
    c = CatchController(cfg, WS, _hold)
    c.reset(_state(0.0, kneel_q()), _T_C_trunk0())
    return c


def test_config_defaults_are_the_papers():
    cfg = CatchControllerConfig()
    assert (cfg.kp_n_m, cfg.kd_n_s_m, cfg.kd_joint_nm_s_rad) == (400.0, 8.0, 1.0)
    assert (cfg.y_opened_m, cfg.y_closed_m) == (0.15, 0.01)


@pytest.mark.parametrize(
    "kw",
    [
        {"kp_n_m": -1.0},
        {"kd_n_s_m": -0.1},
        {"y_opened_m": 0.01, "y_closed_m": 0.02},
        {"t_thresh_s": 0.0},
        {"torque_scale": 1.5},
    ],
)
def test_bad_config_is_refused(kw):
    with pytest.raises(ConfigError):
        CatchControllerConfig(**kw)


def test_quaternion_matrix_is_a_rotation():
    R = quat_wxyz_to_matrix(np.array(KNEEL_TRUNK_QUAT))
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(R), 1.0, abs_tol=1e-12)
    w, x, y, z = KNEEL_TRUNK_QUAT
    n2 = w * w + y * y
    # a rotation about y: closed form R[2, 0] = −2wy, R[0, 0] = 1 − 2y² (normalised)
    assert x == z == 0.0
    assert R[2, 0] == pytest.approx(-2 * w * y / n2, abs=1e-12)
    assert R[0, 0] == pytest.approx(1 - 2 * y * y / n2, abs=1e-12)
    assert R[2, 0] > 0.9  # the trunk's nose points up: kneeling


def test_trunk_pose_estimator_recovers_a_moved_trunk():
    """Rotate the trunk about the rear feet's midpoint, solve the rear legs so that the feet stay
    on their world anchors: the estimator must return the new pose."""
    T0 = _T_C_trunk0()
    q0 = kneel_q()
    est = TrunkPoseEstimator(kinematics)
    est.reset(_state(0.0, q0), T0)
    R0, p0 = T0[:3, :3], T0[:3, 3]
    anchors = {
        leg: p0 + R0 @ kinematics.foot_position(leg, q0[6 + 3 * i : 9 + 3 * i])
        for i, leg in enumerate(("RR", "RL"))
    }
    dq = np.array([math.cos(0.02), 0.0, math.sin(0.02), 0.0])  # +2.3° about y (pitch)
    quat1 = _quat_mul(dq, np.array(KNEEL_TRUNK_QUAT))
    R1 = quat_wxyz_to_matrix(quat1)
    pivot = 0.5 * (anchors["RR"] + anchors["RL"])
    dR = R1 @ R0.T
    p1 = pivot + dR @ (p0 - pivot)
    q1 = q0.copy()
    for i, leg in enumerate(("RR", "RL")):
        target_trunk = R1.T @ (anchors[leg] - p1)
        ql, ok = kinematics.inverse_kinematics(leg, target_trunk, q0[6 + 3 * i : 9 + 3 * i])
        assert ok
        q1[6 + 3 * i : 9 + 3 * i] = ql
    R_est, p_est = est.pose(_state(0.1, q1, quat=quat1))
    assert np.allclose(R_est, R1, atol=1e-12)
    assert np.allclose(p_est, p1, atol=1e-9)


def test_imu_yaw_reference_is_taken_from_the_reset():
    """An IMU whose world frame is yawed against C (hardware) gives the same trunk pose."""
    yaw = np.array([math.cos(0.4), 0.0, 0.0, math.sin(0.4)])
    q = kneel_q()
    a = TrunkPoseEstimator(kinematics)
    b = TrunkPoseEstimator(kinematics)
    a.reset(_state(0.0, q), _T_C_trunk0())
    b.reset(_state(0.0, q, quat=_quat_mul(yaw, np.array(KNEEL_TRUNK_QUAT))), _T_C_trunk0())
    tilt = np.array([math.cos(0.01), math.sin(0.01), 0.0, 0.0])
    qa = _quat_mul(tilt, np.array(KNEEL_TRUNK_QUAT))
    qb = _quat_mul(yaw, qa)
    Ra, _ = a.pose(_state(0.1, q, quat=qa))
    Rb, _ = b.pose(_state(0.1, q, quat=qb))
    assert np.allclose(Ra, Rb, atol=1e-12)


def test_pd_law_matches_the_papers_equation():
    """τ = Jᵀ[K_p (p_d − p) − K_d J q̇] − K_d,joint q̇ per front leg, p_d mapped into the trunk."""
    c = _controller()
    rng = np.random.default_rng(3)
    q = kneel_q() + 0.05 * rng.standard_normal(12)
    dq = 0.5 * rng.standard_normal(12)
    st_ = _state(0.0, q, dq)
    tau = c.front_torques(st_)
    R = _T_C_trunk0()[:3, :3]
    _, p_est = c._pose.pose(st_)
    for k, leg in enumerate(("FR", "FL")):
        ql, dql = q[3 * k : 3 * k + 3], dq[3 * k : 3 * k + 3]
        sign = -1.0 if leg == "FR" else 1.0
        p_d_C = WS.nominal_center_C + np.array([0.0, sign * 0.15, 0.0])
        p_d = R.T @ (p_d_C - p_est)
        J = kinematics.foot_jacobian(leg, ql)
        p = kinematics.foot_position(leg, ql)
        expected = J.T @ (400.0 * (p_d - p) - 8.0 * (J @ dql)) - dql
        assert np.allclose(tau[3 * k : 3 * k + 3], expected, atol=1e-9)


def test_virtual_work_of_the_pd_force():
    """With q̇ = 0 the torque is Jᵀ F: for a small joint move δq, τ·δq = F·δp (finite
    differences through the kinematics)."""
    c = _controller(kd_joint_nm_s_rad=0.0)
    q = kneel_q()
    st_ = _state(0.0, q)
    tau = c.front_torques(st_)
    R, p_est = c._pose.pose(st_)
    rng = np.random.default_rng(0)
    for k, leg in enumerate(("FR", "FL")):
        ql = q[3 * k : 3 * k + 3]
        p_d_C = c.feet_desired_C()[leg]
        F = 400.0 * (R.T @ (p_d_C - p_est) - kinematics.foot_position(leg, ql))
        dqv = 1e-6 * rng.standard_normal(3)
        dp = kinematics.foot_position(leg, ql + dqv) - kinematics.foot_position(leg, ql - dqv)
        assert math.isclose(
            float(tau[3 * k : 3 * k + 3] @ (2 * dqv)), float(F @ dp), rel_tol=1e-5, abs_tol=1e-12
        )


def test_no_torque_at_the_target_at_rest():
    """Put the feet exactly on their open targets (IK): the Cartesian PD torque vanishes."""
    c = _controller()
    q = kneel_q()
    st0 = _state(0.0, q)
    R, p_est = c._pose.pose(st0)
    for k, leg in enumerate(("FR", "FL")):
        p_d = R.T @ (c.feet_desired_C()[leg] - p_est)
        ql, ok = kinematics.inverse_kinematics(leg, p_d, q[3 * k : 3 * k + 3])
        assert ok
        q[3 * k : 3 * k + 3] = ql
    tau = c.front_torques(_state(0.0, q))
    assert np.allclose(tau, 0.0, atol=1e-9)


def test_rear_legs_keep_the_hold_and_front_legs_are_pure_torque():
    c = _controller()
    cmd = c.step(_state(0.0, kneel_q()))
    hold = _hold(_state(0.0, kneel_q()))
    assert np.array_equal(cmd.kp_nm_rad[6:], hold.kp_nm_rad[6:])
    assert np.array_equal(cmd.q_des_rad[6:], hold.q_des_rad[6:])
    assert np.all(cmd.kp_nm_rad[:6] == 0) and np.all(cmd.kd_nms_rad[:6] == 0)


def test_torques_are_clamped_to_the_limits():
    c = _controller()
    c.set_target(np.array([0.33, 0.10, 0.15]), 5.0)
    q = np.clip(kneel_q() + np.array([0.8, -0.6, 0.9] * 4), JOINT_LOWER_RAD, JOINT_UPPER_RAD)
    cmd = c.step(_state(0.0, q, dq=np.full(12, 20.0)))
    assert np.all(np.abs(cmd.tau_ff_nm) <= TORQUE_LIMITS_NM + 1e-12)
    assert np.any(np.isclose(np.abs(cmd.tau_ff_nm[:6]), TORQUE_LIMITS_NM[:6]))


def test_waits_open_around_the_nominal_centre_without_a_target():
    c = _controller()
    feet = c.feet_desired_C()
    assert np.allclose(feet["FL"] - feet["FR"], [0.0, 0.30, 0.0])
    assert np.allclose(0.5 * (feet["FL"] + feet["FR"]), WS.nominal_center_C)
    for t in np.arange(0.0, 1.0, 0.001):
        c.step(_state(float(t), kneel_q()))
    assert not c.closed


def test_closes_on_the_tick_between_frames():
    """One target at t = 0 with t_catch = 0.2 s and t_thresh = 0.1 s: the feet close at the first
    tick with t_remain < 0.1 s — at 1 kHz resolution, with no new frame in between."""
    c = _controller(t_thresh_s=0.1)
    assert c.set_target(np.array([0.25, 0.02, -0.05]), 0.2)
    ticks = np.round(np.arange(0.0, 0.2, 0.001), 6)
    t_closed = None
    for t in ticks:
        c.step(_state(float(t), kneel_q()))
        if c.closed and t_closed is None:
            t_closed = float(t)
    assert t_closed == pytest.approx(0.101, abs=1e-9)
    assert c.t_close_s == t_closed
    feet = c.feet_desired_C()
    assert np.allclose(feet["FL"] - feet["FR"], [0.0, 0.02, 0.0])


def test_target_freezes_on_close():
    c = _controller(t_thresh_s=0.1)
    c.set_target(np.array([0.25, 0.02, -0.05]), 0.15)
    c.step(_state(0.06, kneel_q()))
    assert c.closed
    frozen = c.center_C_m
    assert not c.set_target(np.array([0.30, -0.05, 0.0]), 0.5)
    assert np.array_equal(c.center_C_m, frozen)
    assert c.t_catch_s == 0.15


def test_target_is_clipped_to_the_workspace():
    c = _controller()
    assert c.set_target(np.array([0.50, 0.0, -0.60]), 1.0)
    assert np.allclose(c.center_C_m, [0.33, 0.0, -0.25])
    assert c.clip_distance_m == pytest.approx(math.hypot(0.17, 0.35))
    assert np.allclose(c.raw_target_C_m, [0.50, 0.0, -0.60])
    c2 = _controller(clip_to_workspace=False)
    c2.set_target(np.array([0.50, 0.0, -0.60]), 1.0)
    assert np.allclose(c2.center_C_m, [0.50, 0.0, -0.60])


def test_non_finite_targets_are_ignored():
    c = _controller()
    assert not c.set_target(np.array([np.nan, 0.0, 0.0]), 1.0)
    assert not c.set_target(np.array([0.25, 0.0, 0.0]), math.inf)
    assert not c.set_target(None, None)
    assert c.t_catch_s is None


@settings(max_examples=40, deadline=None)
@given(
    t_catch=st.floats(0.0, 2.0),
    thresh=st.floats(0.01, 0.3),
    t=st.floats(0.0, 2.0),
)
def test_closing_rule_property(t_catch, thresh, t):
    """closed ⇔ (some tick so far had t_catch − t < t_thresh); here a single tick at t."""
    c = _controller(t_thresh_s=thresh)
    c.set_target(np.array([0.25, 0.0, -0.05]), t_catch)
    c.step(_state(t, kneel_q()))
    assert c.closed == (t_catch - t < thresh)


def test_feet_converge_on_a_kinematic_double_integrator():
    """Unit-mass joints driven by the controller's torques (no gravity) settle with the feet on
    their targets: the PD is stable and its fixed point is the target."""
    c = _controller(t_thresh_s=0.05)
    c.set_target(np.array([0.26, 0.01, -0.04]), 10.0)
    q, dq = kneel_q().copy(), np.zeros(12)
    inertia = 0.02
    for i in range(3000):
        st_ = _state(i * 1e-3, q, dq)
        tau = c.step(st_).torque_at(q, dq)
        tau[6:] = 0.0
        dq = dq + 1e-3 * tau / inertia
        q = q + 1e-3 * dq
    R, p_est = c._pose.pose(_state(3.0, q, dq))
    for k, leg in enumerate(("FR", "FL")):
        p = kinematics.foot_position(leg, q[3 * k : 3 * k + 3])
        assert np.allclose(R @ p + p_est, c.feet_desired_C()[leg], atol=2e-3)


# ---------------------------------------------------------------- closing profile, squeeze, hold
@pytest.mark.parametrize(
    "kw",
    [
        {"kp_closed_n_m": (400.0, 0.0, 400.0)},
        {"kp_closed_n_m": (400.0, 400.0)},
        {"kd_closed_n_s_m": (8.0, -1.0, 8.0)},
        {"closed_offset_C_m": (0.0, 0.0, 0.5)},
        {"hold_offset_C_m": (0.0, math.nan, 0.0)},
        {"hold_move_s": 0.0},
        {"close_duration_s": -0.01},
        {"follow_s": -0.1},
    ],
)
def test_bad_closing_settings_are_refused(kw):
    with pytest.raises(ConfigError):
        CatchControllerConfig(**kw)


def _closed_controller(t_catch: float = 0.2, **kw) -> CatchController:
    """A controller that closed at t = 0.101 s (t_thresh 0.1 s before t_catch = 0.2 s)."""
    c = _controller(t_thresh_s=0.1, **kw)
    c.set_target(np.array([0.25, 0.02, -0.05]), t_catch, np.array([-4.0, 0.0, -3.0]))
    for t in np.round(np.arange(0.0, 0.102, 0.001), 6):
        c.step(_state(float(t), kneel_q()))
    assert c.closed and c.t_close_s == pytest.approx(0.101)
    return c


def test_step_close_is_the_papers_rule():
    c = _closed_controller()
    assert c.gap_m(0.101) == c.gap_m(0.5) == 0.01


@given(st.floats(0.0, 0.3))
@settings(max_examples=40, deadline=None)
def test_closing_profile_is_a_monotone_smoothstep(dt):
    c = _closed_controller(close_duration_s=0.04)
    t0 = 0.101
    g = c.gap_m(t0 + dt)
    assert 0.01 - 1e-12 <= g <= 0.15 + 1e-12
    assert c.gap_m(t0 + dt + 0.001) <= g + 1e-12  # never opens again
    s = min(dt / 0.04, 1.0)
    assert g == pytest.approx(0.15 - 0.14 * (3 * s * s - 2 * s**3), abs=1e-12)
    assert c.gap_m(t0) == pytest.approx(0.15)
    assert c.gap_m(t0 + 0.02) == pytest.approx(0.08)
    assert c.gap_m(t0 + 0.04) == pytest.approx(0.01)


def test_closed_gains_act_per_axis_after_closing_only():
    """After closing the PD uses kp_closed/kd_closed per trunk axis: τ = Jᵀ[K_p,c ⊙ (p_d − p) −
    K_d,c ⊙ J q̇] − K_d,joint q̇; before closing the paper's scalar gains."""
    kp_c, kd_c = (150.0, 900.0, 250.0), (4.0, 12.0, 6.0)
    c = _controller(kp_closed_n_m=kp_c, kd_closed_n_s_m=kd_c)
    rng = np.random.default_rng(5)
    q = kneel_q() + 0.05 * rng.standard_normal(12)
    dq = 0.5 * rng.standard_normal(12)
    open_tau = c.front_torques(_state(0.0, q, dq))
    ref = _controller()
    assert np.allclose(open_tau, ref.front_torques(_state(0.0, q, dq)), atol=1e-12)
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.05)
    c.step(_state(0.0, kneel_q()))
    assert c.closed
    st_ = _state(0.0, q, dq)
    tau = c.front_torques(st_)
    R, p_est = c._pose.pose(st_)
    for k, leg in enumerate(("FR", "FL")):
        ql, dql = q[3 * k : 3 * k + 3], dq[3 * k : 3 * k + 3]
        p_d = R.T @ (c.feet_desired_C(0.0)[leg] - p_est)
        J = kinematics.foot_jacobian(leg, ql)
        p = kinematics.foot_position(leg, ql)
        F = np.array(kp_c) * (p_d - p) - np.array(kd_c) * (J @ dql)
        assert np.allclose(tau[3 * k : 3 * k + 3], J.T @ F - dql, atol=1e-9)


@given(st.floats(400.0, 20000.0), st.floats(-1.0, 1.0))
@settings(max_examples=30, deadline=None)
def test_squeeze_stays_within_the_torque_limits(kp_y, dq_scale):
    """However stiff the squeeze, the commanded front torques stay within the Go1's limits."""
    c = _controller(kp_closed_n_m=(400.0, kp_y, 400.0))
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.05)
    q = kneel_q()
    cmd = c.step(_state(0.0, q, dq=np.full(12, 10.0 * dq_scale)))
    assert c.closed
    assert np.all(np.abs(cmd.tau_ff_nm) <= TORQUE_LIMITS_NM + 1e-12)


def test_closed_offset_moves_the_catch_point_once_closed():
    c = _closed_controller(closed_offset_C_m=(0.0, 0.0, -0.02))
    assert np.allclose(c.center_desired_C(0.15), [0.25, 0.02, -0.07])
    assert np.allclose(c.center_C_m, [0.25, 0.02, -0.05])  # the frozen target itself is kept
    feet = c.feet_desired_C(0.15)
    assert np.allclose(0.5 * (feet["FL"] + feet["FR"]), [0.25, 0.02, -0.07])


def test_follow_gives_way_along_the_velocity_and_stops():
    """From the predicted arrival the centre moves by v (τ − τ²/2T): v T/2 at τ = T, then rests;
    capped at follow_distance_max_m."""
    c = _closed_controller(follow_s=0.02, follow_distance_max_m=0.5)
    v = np.array([-4.0, 0.0, -3.0])
    base = np.array([0.25, 0.02, -0.05])
    assert np.allclose(c.center_desired_C(0.19), base)  # before the arrival
    assert np.allclose(c.center_desired_C(0.21), base + v * (0.01 - 0.01**2 / 0.04))
    assert np.allclose(c.center_desired_C(0.22), base + v * 0.01)
    assert np.allclose(c.center_desired_C(0.5), base + v * 0.01)
    capped = _closed_controller(follow_s=0.02, follow_distance_max_m=0.03)
    d = capped.center_desired_C(0.5) - base
    assert np.linalg.norm(d) == pytest.approx(0.03)
    assert np.allclose(d / np.linalg.norm(d), v / np.linalg.norm(v))


def test_hold_offset_ramps_in_after_the_arrival():
    c = _closed_controller(hold_offset_C_m=(-0.04, 0.0, 0.02), hold_move_s=0.1)
    base = np.array([0.25, 0.02, -0.05])
    assert np.allclose(c.center_desired_C(0.2), base)
    assert np.allclose(c.center_desired_C(0.25), base + 0.5 * np.array([-0.04, 0.0, 0.02]))
    assert np.allclose(c.center_desired_C(0.4), base + np.array([-0.04, 0.0, 0.02]))


# --- the strategy's ingredients beyond the paper ------------------------------------------------
def test_width_aware_opening_waits_a_margin_outside_the_faces():
    c = _controller(open_margin_m=0.03)
    assert c.open_gap_m() == pytest.approx(0.15)  # no width measured yet: the paper's gap
    c.set_target(np.array([0.25, 0.0, -0.05]), 1.0, half_width_m=0.035)
    assert c.half_width_m == 0.035
    assert c.open_gap_m() == pytest.approx(0.035 + 0.023 + 0.03)
    assert c.parts.gaps.contact_gap_m(c.target) == pytest.approx(0.058)
    c.set_target(np.array([0.25, 0.0, -0.05]), 1.0, half_width_m=0.2)  # wider than the paper's
    assert c.open_gap_m() == pytest.approx(0.15)
    c.set_target(np.array([0.25, 0.0, -0.05]), 1.0, half_width_m=math.nan)  # ignored
    assert c.half_width_m == 0.2


@given(st.floats(0.02, 0.07), st.floats(0.0, 0.06), st.floats(-0.01, 0.01), st.floats(0.2, 0.6))
@settings(max_examples=60, deadline=None)
def test_close_from_time_to_contact_property(half_width, margin, lead, t):
    """With a measured width and contact_lead_s, the feet close exactly when the predicted
    contact (dead time + travel / speed) reaches t_catch + lead."""
    c = _controller(open_margin_m=margin, contact_lead_s=lead, close_dead_time_s=0.01,
                    close_speed_m_s=2.5)  # fmt: skip
    t_catch = 0.7
    c.set_target(np.array([0.25, 0.0, -0.05]), t_catch, half_width_m=half_width)
    ttc = c.time_to_contact_s()
    travel = max(0.0, c.open_gap_m() - half_width - 0.023)
    assert ttc == pytest.approx(0.01 + travel / 2.5)
    assert c.should_close(t) == (t + ttc >= t_catch + lead)


def test_squeeze_depth_closes_the_feet_that_far_inside_the_faces():
    c = _controller(squeeze_depth_m=0.02, t_thresh_s=0.05)
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.5)
    assert (
        c.parts.gaps.closed_gap_m(c.target) == c.cfg.y_closed_m
    )  # no width: the paper's closed gap
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.5, half_width_m=0.035)
    assert c.parts.gaps.closed_gap_m(c.target) == pytest.approx(0.035 + 0.023 - 0.02)
    c.advance(0.46)  # closes; the gap steps to the closed one and the width is frozen with it
    assert c.closed and c.gap_m(0.47) == pytest.approx(0.038)
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.5, half_width_m=0.05)
    assert c.gap_m(0.48) == pytest.approx(0.038)
    thin = _controller(squeeze_depth_m=0.05)
    thin.set_target(np.array([0.25, 0.0, -0.05]), 0.5, half_width_m=0.02)
    assert (
        thin.parts.gaps.closed_gap_m(thin.target) == thin.cfg.y_closed_m
    )  # never closer than y_closed
    with pytest.raises(ConfigError, match="squeeze_depth_m"):
        CatchControllerConfig(squeeze_depth_m=0.0)


def _staged(**kw) -> CatchController:
    c = _controller(stage_clearance_m=-0.01, t_thresh_s=0.05, squeeze_fallback_s=0.01, **kw)
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.5, half_width_m=0.035)
    c.advance(0.46)  # the closing rule fires: the feet go to the faces and wait
    return c


def _feet_at(c: CatchController, gap: float, dy=(0.0, 0.0)) -> np.ndarray:
    """Feet (rows FR, FL) ``gap`` either side of the controller's centre, FR moved by dy[0]
    and FL by dy[1] along y — in the trunk frame of an identity trunk pose."""
    P = c.feet_around(c.center_C_m, gap)
    P[:, 1] += dy
    return P


def test_the_staged_close_waits_at_the_faces():
    c = _staged()
    assert c.closed and c.t_squeeze_s is None
    assert c.gap_m(0.47) == pytest.approx(0.035 + 0.023 - 0.01)  # the faces, 1 cm inside
    plain = _controller(t_thresh_s=0.05, stage_clearance_m=-0.01)
    plain.set_target(np.array([0.25, 0.0, -0.05]), 0.5)  # no width: the paper's step close
    plain.advance(0.46)
    assert plain.t_squeeze_s == 0.46 and plain.gap_m(0.47) == plain.cfg.y_closed_m


def test_a_touch_is_an_outward_jump_of_a_feet_acceleration():
    c, I, o = _staged(), np.eye(3), np.zeros(3)
    g = c.gap_m(0.47)
    still = np.zeros((2, 3))
    for t in (0.470, 0.471, 0.472):  # at rest at the targets: nothing
        assert not c.parts.staged.contact_detected(
            c.target, t, c.center_C_m, g, FeetState(_feet_at(c, g), still, I, o)
        )
    # decelerating smoothly inward (the PD settling): nothing
    for k, t in enumerate((0.473, 0.474, 0.475)):
        V = np.array([[0.0, 0.01 * k, 0.0], [0.0, -0.01 * k, 0.0]])
        assert not c.parts.staged.contact_detected(
            c.target, t, c.center_C_m, g, FeetState(_feet_at(c, g), V, I, o)
        )
    # FL (the + y side) knocked outward: its velocity jumps by 0.2 m/s in a tick (200 m/s²)
    V = np.array([[0.0, 0.02, 0.0], [0.0, -0.02 + 0.2, 0.0]])
    assert c.parts.staged.contact_detected(
        c.target, 0.476, c.center_C_m, g, FeetState(_feet_at(c, g), V, I, o)
    )


def test_a_slow_push_outward_is_a_touch_once_the_foot_had_arrived():
    c, I, o = _staged(), np.eye(3), np.zeros(3)
    g, still = c.gap_m(0.47), np.zeros((2, 3))
    # still gliding in from 2 cm outside: outside its target, but it has not arrived yet
    assert not c.parts.staged.contact_detected(
        c.target, 0.47, c.center_C_m, g, FeetState(_feet_at(c, g + 0.02), still, I, o)
    )
    assert not c.parts.staged.contact_detected(
        c.target, 0.471, c.center_C_m, g, FeetState(_feet_at(c, g), still, I, o)
    )
    # FR pushed 4 mm out (to −y) after it had arrived
    P = _feet_at(c, g, dy=(-0.004, 0.0))
    assert c.parts.staged.contact_detected(
        c.target, 0.472, c.center_C_m, g, FeetState(P, still, I, o)
    )


def test_the_staged_close_squeezes_at_the_fallback_without_a_touch():
    c = _staged()
    q = kneel_q()
    c.step(_state(0.505, q))
    assert c.t_squeeze_s is None  # before t_catch + 10 ms
    c.step(_state(0.511, q))
    assert c.t_squeeze_s == 0.511 and c.gap_m(0.512) == c.cfg.y_closed_m


def _gliding(**kw) -> CatchController:
    kw = {"stage_glide_end_s": 0.01, **kw}
    c = _controller(stage_clearance_m=-0.01, stage_glide_m_s=0.4, t_thresh_s=0.05,
                    squeeze_fallback_s=-0.008, **kw)  # fmt: skip
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.5, half_width_m=0.035)
    c.advance(0.46)
    return c


def test_the_gliding_stage_closes_on_the_faces_at_the_glide_speed_then_waits():
    c = _gliding()
    contact = 0.035 + 0.023
    # gap = contact + clearance + glide · max(0, t_catch − end − t), until 10 ms before 0.5 s
    assert c.gap_m(0.47) == pytest.approx(contact - 0.01 + 0.4 * 0.02)
    assert c.gap_m(0.48) == pytest.approx(contact - 0.01 + 0.4 * 0.01)
    assert c.gap_m(0.49) == pytest.approx(contact - 0.01)
    assert c.gap_m(0.491) == c.gap_m(0.49)  # arrived: it waits there
    assert (
        c.parts.gaps.glide_rate_m_s(c.target, 0.48) == 0.4
        and c.parts.gaps.glide_rate_m_s(c.target, 0.491) == 0.0
    )
    # far from the catch the glide's start is clamped at the open gap (no glide rate there)
    assert c.gap_m(0.10) == c.open_gap_m() and c.parts.gaps.glide_rate_m_s(c.target, 0.10) == 0.0


def test_the_gliding_stage_squeezes_before_the_arrival_at_a_negative_fallback():
    c = _gliding()
    q = kneel_q()
    c.step(_state(0.49, q))
    assert c.t_squeeze_s is None
    c.step(_state(0.492, q))  # t_catch − 8 ms
    assert c.t_squeeze_s == 0.492 and c.gap_m(0.493) == c.cfg.y_closed_m


def test_a_gliding_foot_that_slows_below_half_the_glide_has_been_touched():
    c, I, o = _gliding(), np.eye(3), np.zeros(3)
    t, g = 0.47, c.gap_m(0.47)
    inward = np.array([[0.0, 0.4, 0.0], [0.0, -0.4, 0.0]])  # FR moves +y, FL −y: inward
    assert not c.parts.staged.contact_detected(
        c.target, t, c.center_C_m, g, FeetState(_feet_at(c, g), inward, I, o)
    )
    slowed = inward.copy()
    slowed[1, 1] = -0.15  # FL stopped by the object's face
    assert c.parts.staged.contact_detected(
        c.target, t + 1e-3, c.center_C_m, g, FeetState(_feet_at(c, g), slowed, I, o)
    )
    fresh = _gliding()  # a foot that never glided (still settling) is not read as touched
    assert not fresh.parts.staged.contact_detected(
        fresh.target, t, fresh.center_C_m, g, FeetState(_feet_at(fresh, g), slowed, I, o)
    )


def test_touches_before_the_contact_window_are_ignored():
    c = _gliding(contact_window_s=0.02, squeeze_after_touch_s=0.0)
    I, o = np.eye(3), np.zeros(3)
    P = c.feet_around(c.center_C_m, c.gap_m(0.47))
    V = np.zeros((2, 3))
    # a jump of the FL foot's outward acceleration: a touch, but 30 ms before t_catch
    for k, t in enumerate((0.468, 0.469, 0.470)):
        V = np.array([[0.0, 0.0, 0.0], [0.0, 0.3 * k * k, 0.0]])
        c.parts.staged.squeeze_on_touch(
            c.target, t, c.center_C_m, c.gap_m(t), FeetState(P, V, I, o)
        )
    assert c.t_touch_s is None and c.t_squeeze_s is None
    late = _gliding(contact_window_s=0.04, squeeze_after_touch_s=0.0)
    for k, t in enumerate((0.468, 0.469, 0.470)):
        V = np.array([[0.0, 0.0, 0.0], [0.0, 0.3 * k * k, 0.0]])
        late.parts.staged.squeeze_on_touch(
            late.target, t, late.center_C_m, late.gap_m(t), FeetState(P, V, I, o)
        )
    assert late.t_touch_s == 0.470 and late.t_squeeze_s == 0.470


def test_the_stage_lateral_damping_replaces_only_the_lateral_gain_while_waiting():
    q = kneel_q()
    dq = np.zeros(12)
    dq[:6] = 0.5
    kw = dict(kd_closed_n_s_m=(50.0, 15.0, 50.0), stage_glide_end_s=0.05)
    a, b = _gliding(**kw), _gliding(stage_kd_lateral_n_s_m=60.0, **kw)
    np.testing.assert_array_equal(b.parts.staged.kd_waiting, [50.0, 60.0, 50.0])
    ta, tb = a.step(_state(0.47, q, dq)).tau_ff_nm, b.step(_state(0.47, q, dq)).tau_ff_nm
    assert not np.allclose(ta[:6], tb[:6])  # the front legs feel the other damping
    np.testing.assert_array_equal(ta[6:], tb[6:])


@pytest.mark.parametrize(
    "field,value",
    [("stage_glide_m_s", 0.0), ("stage_kd_lateral_n_s_m", -1.0), ("contact_window_s", -0.01),
     ("stage_glide_end_s", 0.5)],
)  # fmt: skip
def test_the_glide_settings_are_validated(field, value):
    with pytest.raises(ConfigError, match=field):
        CatchControllerConfig(**{field: value})


def test_time_to_contact_rule_falls_back_to_t_thresh_without_a_width():
    c = _controller(contact_lead_s=0.0, t_thresh_s=0.05)
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.5)
    assert not c.should_close(0.44) and c.should_close(0.46)


def test_gravity_compensation_adds_the_legs_weight():
    q = kneel_q()
    plain, comp = _controller(), _controller(gravity_compensation=True)
    a = plain.step(_state(0.0, q)).tau_ff_nm
    b = comp.step(_state(0.0, q)).tau_ff_nm
    R = quat_wxyz_to_matrix(np.array(KNEEL_TRUNK_QUAT))
    g = R.T @ np.array([0.0, 0.0, -9.81])
    for i, leg in enumerate(("FR", "FL")):
        expect = kinematics.gravity_torque(leg, q[3 * i : 3 * i + 3], g)
        np.testing.assert_allclose(b[3 * i : 3 * i + 3] - a[3 * i : 3 * i + 3], expect, atol=1e-12)
    np.testing.assert_array_equal(a[6:], b[6:])  # the rear legs keep the hold


def test_approach_speed_limits_the_open_feet_centre():
    c = _controller(approach_speed_m_s=1.0)
    start = c.center_C_m
    target = start + np.array([0.0, 0.0, 0.10])
    c.set_target(target, 5.0)
    for k in range(21):
        c.step(_state(0.001 * k, kneel_q()))
    # after 20 ms at 1 m/s the commanded centre is 2 cm along the way, not at the target
    np.testing.assert_allclose(c.parts.approach.cmd_center_C - start, [0.0, 0.0, 0.020], atol=1e-9)
    for k in range(21, 200):
        c.step(_state(0.001 * k, kneel_q()))
    np.testing.assert_allclose(c.parts.approach.cmd_center_C, target, atol=1e-12)


def test_the_deadline_glide_reaches_a_far_target_before_the_deadline():
    """With approach_deadline_s the open feet's centre glides at d / (t_catch − deadline − t)
    when the slow speed would be late, at most approach_speed_max_m_s: a 20 cm move with
    0.1 s to the deadline goes at 2 m/s (not 1), and is there by the deadline."""
    c = _controller(approach_speed_m_s=1.0, approach_deadline_s=0.05, approach_speed_max_m_s=3.0,
                    t_thresh_s=0.001)  # fmt: skip
    start = c.center_C_m
    target = start + np.array([0.0, 0.0, 0.20])
    c.set_target(target, 0.15)
    c.step(_state(0.0, kneel_q()))
    c.step(_state(0.001, kneel_q()))
    moved = float(np.linalg.norm(c.parts.approach.cmd_center_C - start))
    assert moved == pytest.approx(0.2 / 0.099 * 0.001, rel=1e-9)  # d / time left, one tick
    for k in range(2, 101):
        c.step(_state(0.001 * k, kneel_q()))
    np.testing.assert_allclose(
        c.parts.approach.cmd_center_C, target, atol=1e-9
    )  # there by t = 0.1 s
    # a near target keeps the slow speed: the same 20 ms move as without the deadline
    near = _controller(approach_speed_m_s=1.0, approach_deadline_s=0.05)
    near.set_target(near.center_C_m + np.array([0.0, 0.0, 0.10]), 5.0)
    for k in range(21):
        near.step(_state(0.001 * k, kneel_q()))
    np.testing.assert_allclose(
        near.parts.approach.cmd_center_C - start, [0.0, 0.0, 0.020], atol=1e-9
    )


@given(st.floats(0.0, 0.4), st.floats(0.0, 0.3))
@settings(max_examples=40, deadline=None)
def test_the_deadline_speed_is_bounded(d, left):
    """The deadline glide never goes slower than the slow speed nor faster than its cap."""
    c = _controller(approach_speed_m_s=1.0, approach_deadline_s=0.05, approach_speed_max_m_s=2.5)
    c.set_target(c.center_C_m + np.array([0.0, 0.0, d]), 0.05 + left)
    dist = float(
        np.linalg.norm(c.center_C_m - c.parts.approach.cmd_center_C)
    )  # after the workspace clip
    v = c.parts.approach.deadline_speed_m_s(c.t_catch_s - 0.05 - 0.0, 1.0, dist)
    assert 1.0 <= v <= 2.5
    if left > 0.0 and dist / left <= 2.5:
        assert v == pytest.approx(max(1.0, dist / left))


def test_the_hold_relaxes_the_lateral_squeeze_to_the_holding_force():
    """From hold_relax_after_s after the predicted arrival the lateral force bound falls
    linearly from squeeze_force_cap_n to hold_squeeze_n over hold_relax_ramp_s; the other
    axes and the open feet are not bounded."""
    c = _closed_controller(hold_squeeze_n=20.0, hold_relax_after_s=0.05, hold_relax_ramp_s=0.05,
                           kp_closed_n_m=(2500.0, 2400.0, 2500.0))  # fmt: skip
    assert c.hold_force_bound_n(0.2) is None and c.hold_force_bound_n(0.249) is None
    assert c.hold_force_bound_n(0.25 + 1e-9) == pytest.approx(110.0)
    assert c.hold_force_bound_n(0.275) == pytest.approx(65.0)
    assert c.hold_force_bound_n(0.3) == pytest.approx(20.0)
    assert c.hold_force_bound_n(1.0) == pytest.approx(20.0)
    # the commanded lateral force of each foot at the hold: |F_y| ≤ 20 N (the feet far apart,
    # so the stiff squeeze alone would ask for ≈ 2400 N/m × 0.12 m ≈ 290 N)
    q = kneel_q()
    st_ = _state(0.5, q)
    tau = c.front_torques(st_)
    ref = _closed_controller(kp_closed_n_m=(2500.0, 2400.0, 2500.0))
    tau_ref = ref.front_torques(st_)
    for i, leg in enumerate(("FR", "FL")):
        J = kinematics.foot_jacobian(leg, q[3 * i : 3 * i + 3])
        dq_free = tau[3 * i : 3 * i + 3]
        F = np.linalg.solve(J.T, dq_free)
        F_ref = np.linalg.solve(J.T, tau_ref[3 * i : 3 * i + 3])
        assert abs(F[1]) <= 20.0 + 1e-9 < abs(F_ref[1])
        np.testing.assert_allclose(F[[0, 2]], F_ref[[0, 2]], atol=1e-9)
    # the tick applies the same bound (the torques of step are front_torques', clamped)
    cmd = c.step(st_)
    np.testing.assert_allclose(
        cmd.tau_ff_nm[:6], np.clip(tau, -TORQUE_LIMITS_NM[:6], TORQUE_LIMITS_NM[:6]), atol=1e-9
    )
    off = _controller(t_thresh_s=0.1)
    assert off.hold_force_bound_n(1.0) is None


@pytest.mark.parametrize(
    "kw",
    [{"approach_deadline_s": 0.5}, {"approach_speed_max_m_s": 0.0}, {"hold_squeeze_n": 0.0},
     {"hold_relax_ramp_s": 0.0}, {"hold_relax_after_s": -0.1}, {"squeeze_force_cap_n": -1.0}],
)  # fmt: skip
def test_the_hold_and_deadline_settings_are_validated(kw):
    with pytest.raises(ConfigError):
        CatchControllerConfig(**kw)


def test_self_centring_pinch_keeps_the_squeeze():
    """With closed_center_follow = 1 the lateral centre is the feet's own midpoint: the two feet
    get opposite lateral forces of equal size (the squeeze), whatever their common offset."""
    q = kneel_q().copy()
    q[0] += 0.05  # abduct the right leg: the feet's midpoint moves off the target
    c = _controller(closed_center_follow=1.0, kp_n_m=400.0, kd_n_s_m=0.0, kd_joint_nm_s_rad=0.0,
                    t_thresh_s=0.5)  # fmt: skip
    c.set_target(c.center_C_m, 0.1)
    c.step(_state(0.0, q))
    assert c.closed
    cmd = c.step(_state(0.001, q))
    forces = []
    for i, leg in enumerate(("FR", "FL")):
        J = kinematics.foot_jacobian(leg, q[3 * i : 3 * i + 3])
        forces.append(np.linalg.solve(J.T, cmd.tau_ff_nm[3 * i : 3 * i + 3]))
    assert forces[0][1] == pytest.approx(-forces[1][1], rel=1e-6)


def test_the_width_preset_is_catch_that_closes_on_the_measured_width():
    width, catch = controller_config("width"), controller_config("catch")
    # catch + the measured width's opening and close + the deadline glide
    assert dataclasses.replace(
        width, open_margin_m=None, contact_lead_s=None, approach_deadline_s=None
    ) == catch  # fmt: skip
    c = CatchController(width, WS, _hold)
    c.reset(_state(0.0, kneel_q()), _T_C_trunk0())
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.5)
    assert c.open_gap_m() == catch.y_opened_m  # no width measured: catch's opening and rule
    assert not c.should_close(0.5 - catch.t_thresh_s - 1e-4) and c.should_close(0.49)
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.5, half_width_m=0.03)
    assert c.open_gap_m() == pytest.approx(0.03 + 0.023 + 0.02)
    ttc = c.time_to_contact_s()
    assert ttc == pytest.approx(0.01 + 0.02 / 2.5)  # dead time + the margin's travel
    assert not c.should_close(0.5 - ttc - 1e-4) and c.should_close(0.5 - ttc)


@given(T=st.floats(0.005, 0.2), Ta=st.floats(0.0, 0.2), vz=st.floats(-6.0, 6.0))
@settings(max_examples=60, deadline=None)
def test_fall_matching_is_continuous_and_meets_the_box_at_its_speed(
    T: float, Ta: float, vz: float
) -> None:
    """With match_fall_s the centre's offset is h = −v T/2 at rest, reaches 0 with the object's
    v_z at the catch time (uniform acceleration), then decelerates to rest over
    match_fall_after_s; offset and rate are continuous and the rate is the offset's derivative."""
    c = _controller(match_fall_s=T, match_fall_after_s=Ta)
    assert c.fall_offset(0.1) == (0.0, 0.0)  # no target yet
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.3, np.array([-4.0, 0.0, vz]))
    assert c.fall_offset(0.3 - T - 0.05) == pytest.approx((-0.5 * vz * T, 0.0))
    assert c.fall_offset(0.3) == pytest.approx((0.0, vz), abs=1e-12)
    h = 1e-6
    after = (0.3 * Ta, 0.8 * Ta) if Ta > 0.001 else ()  # with T_a = 0 the rate stops at the catch
    for tau in (-0.9 * T, -0.5 * T, -0.1 * T, *after):
        z0, v0 = c.fall_offset(0.3 + tau - h)
        z1, v1 = c.fall_offset(0.3 + tau + h)
        assert (z1 - z0) / (2 * h) == pytest.approx(0.5 * (v0 + v1), abs=1e-6)
    end = c.fall_offset(0.3 + Ta + 0.01)
    assert end == pytest.approx((0.5 * vz * Ta, 0.0), abs=1e-12)


def test_fall_matching_moves_the_feet_and_feeds_their_velocity_forward() -> None:
    c = _controller(match_fall_s=0.03)
    c.set_target(np.array([0.25, 0.0, -0.05]), 0.3, np.array([-4.0, 0.0, -3.0]))
    center, _gap = c.advance(0.285)  # half-way (uniform acceleration): 3h/4 above, at v/2
    assert center[2] == pytest.approx(-0.05 + 0.75 * 0.045)
    assert c.fall_offset(0.285)[1] == pytest.approx(-1.5)
    feet = c.feet_desired_C(0.285)
    assert 0.5 * (feet["FL"][2] + feet["FR"][2]) == pytest.approx(center[2])
    # the damping's reference is the falling centre: feet moving with it feel no damping force
    still = c.front_torques(_state(0.285, kneel_q()))
    assert np.all(np.isfinite(still))
