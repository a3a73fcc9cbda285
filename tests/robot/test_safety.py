"""The safety layer: limits (property-tested), rate limit, watchdog, emergency stop, dry run."""

from __future__ import annotations

import io
import itertools
import os
import signal
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.errors import ConfigError, SafetyError
from quadcatch.robot.go1_constants import (
    JOINT_LOWER_RAD,
    JOINT_UPPER_RAD,
    KNEEL_TRUNK_QUAT,
    N_JOINTS,
    TORQUE_LIMITS_NM,
    VELOCITY_LIMITS_RAD_S,
    kneel_q,
)
from quadcatch.robot.interface import JointCommand, Robot, RobotState
from quadcatch.robot.safety import (
    EmergencyStop,
    SafeRobot,
    SafetyConfig,
    SafetyLayer,
    check_kneeling,
    torque_bounds,
    trunk_elevation_rad,
)

DT = 0.001
EPS = 1e-9


def make_state(q: np.ndarray, dq: np.ndarray | None = None, t_s: float = 0.0) -> RobotState:
    return RobotState(
        t_s=t_s,
        q_rad=np.asarray(q, dtype=float),
        dq_rad_s=np.zeros(N_JOINTS) if dq is None else np.asarray(dq, dtype=float),
        tau_nm=np.zeros(N_JOINTS),
        imu_quat_wxyz=np.array(KNEEL_TRUNK_QUAT, dtype=float),
        imu_gyro_rad_s=np.zeros(3),
        imu_acc_m_s2=np.array([0.0, 0.0, 9.81]),
    )


class JointIntegrator:
    """A test robot: 12 decoupled unit-inertia joints integrated with the commanded PD torque
    (semi-implicit Euler); records every command it receives."""

    def __init__(self, q0: np.ndarray, dt: float = DT, freeze_after: int | None = None):
        self.q = np.array(q0, dtype=float)
        self.dq = np.zeros(N_JOINTS)
        self.t = 0.0
        self.dt = dt
        self.cmd = JointCommand.torque(np.zeros(N_JOINTS))
        self.received: list[JointCommand] = []
        self.freeze_after = freeze_after
        self._steps = 0
        self._frozen: RobotState | None = None

    @property
    def control_dt_s(self) -> float:
        return self.dt

    def state(self) -> RobotState:
        if self._frozen is not None:
            return self._frozen
        return make_state(self.q.copy(), self.dq.copy(), self.t)

    def command(self, cmd: JointCommand) -> None:
        self.cmd = cmd
        self.received.append(cmd)

    def step(self) -> RobotState:
        tau = np.clip(self.cmd.torque_at(self.q, self.dq), -TORQUE_LIMITS_NM, TORQUE_LIMITS_NM)
        self.dq = self.dq + tau * self.dt
        self.q = self.q + self.dq * self.dt
        self.t += self.dt
        self._steps += 1
        if self.freeze_after is not None and self._steps == self.freeze_after:
            self._frozen = self.state()
        return self.state()


# ---------------------------------------------------------------------------------------------
# The guarantee, property-tested
# ---------------------------------------------------------------------------------------------
big = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False)
gain = st.floats(min_value=0.0, max_value=1e4, allow_nan=False)
vec = st.lists(big, min_size=N_JOINTS, max_size=N_JOINTS).map(np.array)
gains = st.lists(gain, min_size=N_JOINTS, max_size=N_JOINTS).map(np.array)
commands = st.builds(JointCommand, vec, vec, gains, gains, vec)
unit = st.lists(st.floats(min_value=-0.3, max_value=1.3), min_size=N_JOINTS, max_size=N_JOINTS).map(
    np.array
)
speeds = st.lists(
    st.floats(min_value=-45.0, max_value=45.0), min_size=N_JOINTS, max_size=N_JOINTS
).map(np.array)


def check_invariants(
    cfg: SafetyConfig, out: JointCommand, state: RobotState, q_ref: np.ndarray | None
):
    assert np.all(out.kp_nm_rad >= 0) and np.all(out.kp_nm_rad <= cfg.kp_max_nm_rad)
    assert np.all(out.kd_nms_rad >= 0) and np.all(out.kd_nms_rad <= cfg.kd_max_nms_rad)
    assert np.all(out.q_des_rad >= cfg.soft_lower_rad - EPS)
    assert np.all(out.q_des_rad <= cfg.soft_upper_rad + EPS)
    assert np.all(np.abs(out.dq_des_rad_s) <= cfg.velocity_max_rad_s + EPS)
    assert np.all(np.abs(out.tau_ff_nm) <= cfg.torque_max_nm + 1e-6)
    tau = out.torque_at(state.q_rad, state.dq_rad_s)
    tol = 1e-6 * (1 + np.abs(out.kp_nm_rad * out.q_des_rad).max())
    assert np.all(np.abs(tau) <= cfg.torque_max_nm + tol)
    # Never pushes further out of the soft range or faster past the velocity limit.
    over = state.q_rad > cfg.soft_upper_rad
    under = state.q_rad < cfg.soft_lower_rad
    assert np.all(tau[over] <= tol)
    assert np.all(tau[under] >= -tol)
    fast_up = state.dq_rad_s > cfg.velocity_max_rad_s
    fast_down = state.dq_rad_s < -cfg.velocity_max_rad_s
    assert np.all(tau[fast_up] <= tol)
    assert np.all(tau[fast_down] >= -tol)
    if q_ref is not None:
        step = cfg.target_rate_max_rad_s * DT
        pd = out.kp_nm_rad > 0
        assert np.all(np.abs(out.q_des_rad - q_ref)[pd] <= step[pd] + EPS)


@settings(max_examples=300, deadline=None)
@given(
    cmds=st.lists(commands, min_size=1, max_size=6),
    fracs=st.lists(unit, min_size=1, max_size=6),
    dqs=st.lists(speeds, min_size=1, max_size=6),
    torque_fraction=st.floats(min_value=0.1, max_value=1.0),
)
def test_no_command_beyond_a_limit_ever_leaves(cmds, fracs, dqs, torque_fraction):
    cfg = SafetyConfig(torque_limit_fraction=torque_fraction)
    layer = SafetyLayer(cfg, control_dt_s=DT)
    prev_q_des: np.ndarray | None = None
    prev_kp: np.ndarray | None = None
    for i, cmd in enumerate(cmds):
        q = JOINT_LOWER_RAD + fracs[i % len(fracs)] * (JOINT_UPPER_RAD - JOINT_LOWER_RAD)
        state = make_state(q, dqs[i % len(dqs)], t_s=i * DT)
        res = layer.filter(cmd, state)
        q_meas = np.clip(q, cfg.soft_lower_rad, cfg.soft_upper_rad)
        q_ref = q_meas if prev_q_des is None else np.where(prev_kp > 0, prev_q_des, q_meas)
        check_invariants(cfg, res.command, state, q_ref)
        np.testing.assert_allclose(
            res.torque_nm, res.command.torque_at(state.q_rad, state.dq_rad_s)
        )
        prev_q_des, prev_kp = res.command.q_des_rad, res.command.kp_nm_rad


@settings(max_examples=100, deadline=None)
@given(cmd=commands, frac=unit, dq=speeds)
def test_commands_already_inside_the_limits_pass_unchanged(cmd, frac, dq):
    """A command that respects every limit at the state leaves exactly as asked."""
    cfg = SafetyConfig()
    q = JOINT_LOWER_RAD + np.clip(frac, 0.1, 0.9) * (JOINT_UPPER_RAD - JOINT_LOWER_RAD)
    dq = np.clip(dq, -0.5 * VELOCITY_LIMITS_RAD_S, 0.5 * VELOCITY_LIMITS_RAD_S)
    tau = np.clip(cmd.tau_ff_nm, -0.5 * TORQUE_LIMITS_NM, 0.5 * TORQUE_LIMITS_NM) / 1e4
    inside = JointCommand.pd(q, 0.0, 0.0, tau_ff_nm=tau)  # pure torque, well inside
    res = SafetyLayer(cfg, control_dt_s=DT).filter(inside, make_state(q, dq))
    assert res.limited == ()
    np.testing.assert_array_equal(res.command.tau_ff_nm, inside.tau_ff_nm)
    np.testing.assert_array_equal(res.command.kp_nm_rad, inside.kp_nm_rad)


# ---------------------------------------------------------------------------------------------
# Each limit on a closed-form case
# ---------------------------------------------------------------------------------------------
def test_torque_clamped_to_the_go1_limits():
    cfg = SafetyConfig()
    q = kneel_q()
    res = SafetyLayer(cfg, control_dt_s=DT).filter(
        JointCommand.torque(np.full(N_JOINTS, 100.0)), make_state(q)
    )
    np.testing.assert_allclose(res.torque_nm, TORQUE_LIMITS_NM)
    assert "torque" in res.limited


def test_torque_fraction_scales_the_limit():
    cfg = SafetyConfig(torque_limit_fraction=0.5)
    res = SafetyLayer(cfg, control_dt_s=DT).filter(
        JointCommand.torque(np.full(N_JOINTS, -100.0)), make_state(kneel_q())
    )
    np.testing.assert_allclose(res.torque_nm, -0.5 * TORQUE_LIMITS_NM)


def test_soft_limit_never_pushes_further_out_and_pulls_back():
    cfg = SafetyConfig(soft_limit_margin_rad=0.05, soft_limit_kp_nm_rad=20.0)
    q = kneel_q()
    q[2] = JOINT_UPPER_RAD[2] - 0.01  # FR calf 0.04 rad beyond its upper soft limit
    res = SafetyLayer(cfg, control_dt_s=DT).filter(
        JointCommand.torque(np.full(N_JOINTS, 5.0)), make_state(q)
    )
    assert res.torque_nm[2] == pytest.approx(-20.0 * 0.04)
    assert "soft_position" in res.limited
    np.testing.assert_allclose(np.delete(res.torque_nm, 2), 5.0)  # other joints untouched
    # Pushing back in harder than the spring is allowed.
    res = SafetyLayer(cfg, control_dt_s=DT).filter(
        JointCommand.torque(np.full(N_JOINTS, -5.0)), make_state(q)
    )
    assert res.torque_nm[2] == pytest.approx(-5.0)


def test_velocity_limit_stops_accelerating():
    cfg = SafetyConfig(velocity_limit_fraction=0.5, velocity_limit_kd_nms_rad=1.0)
    q = kneel_q()
    dq = np.zeros(N_JOINTS)
    dq[0] = -0.5 * VELOCITY_LIMITS_RAD_S[0] - 2.0
    res = SafetyLayer(cfg, control_dt_s=DT).filter(
        JointCommand.torque(np.full(N_JOINTS, -3.0)), make_state(q, dq)
    )
    assert res.torque_nm[0] == pytest.approx(2.0)
    assert "velocity" in res.limited


def test_contradicting_restoring_bounds_give_zero_torque():
    cfg = SafetyConfig()
    q = kneel_q()
    q[1] = JOINT_UPPER_RAD[1]  # beyond the upper soft limit
    dq = np.zeros(N_JOINTS)
    dq[1] = -cfg.velocity_max_rad_s[1] - 5.0  # and moving inwards too fast
    lo, hi = torque_bounds(cfg, q, dq)
    assert lo[1] == hi[1] == 0.0


def test_target_rate_limit_ramps_from_the_measured_position():
    cfg = SafetyConfig(target_rate_limit_rad_s=2.0)
    layer = SafetyLayer(cfg, control_dt_s=DT)
    q = kneel_q()
    target = q + 0.5
    target = np.clip(target, cfg.soft_lower_rad, cfg.soft_upper_rad)
    out = [
        layer.filter(JointCommand.pd(target, 20.0, 1.0), make_state(q)).command.q_des_rad
        for _ in range(3)
    ]
    step = 2.0 * DT
    moving = np.abs(target - q) > 3 * step
    np.testing.assert_allclose((out[0] - q)[moving], step * np.sign(target - q)[moving])
    np.testing.assert_allclose((out[2] - q)[moving], 3 * step * np.sign(target - q)[moving])


def test_gains_clipped():
    cfg = SafetyConfig(kp_max_nm_rad=50.0, kd_max_nms_rad=3.0)
    q = kneel_q()
    res = SafetyLayer(cfg, control_dt_s=DT).filter(JointCommand.pd(q, 500.0, 30.0), make_state(q))
    np.testing.assert_array_equal(res.command.kp_nm_rad, 50.0)
    np.testing.assert_array_equal(res.command.kd_nms_rad, 3.0)
    assert "gain" in res.limited


def test_bad_config_named():
    with pytest.raises(ConfigError, match="torque_limit_fraction"):
        SafetyConfig(torque_limit_fraction=1.5)
    with pytest.raises(ConfigError, match="kd_stop_nms_rad"):
        SafetyConfig(kd_stop_nms_rad=50.0, kd_max_nms_rad=10.0)
    with pytest.raises(ConfigError, match="soft_limit_margin_rad"):
        SafetyConfig(soft_limit_margin_rad=2.0)


# ---------------------------------------------------------------------------------------------
# Watchdog, stops, arming
# ---------------------------------------------------------------------------------------------
def run_ticks(robot: Robot, n: int, cmd: JointCommand) -> None:
    for _ in range(n):
        robot.command(cmd)
        robot.step()


def is_damped_stop(cmd: JointCommand, cfg: SafetyConfig) -> bool:
    return bool(
        np.all(cmd.kp_nm_rad == 0)
        and np.all(cmd.kd_nms_rad == cfg.kd_stop_nms_rad)
        and np.all(cmd.tau_ff_nm == 0)
        and np.all(cmd.dq_des_rad_s == 0)
    )


def test_stale_state_trips_the_watchdog_into_a_damped_stop():
    raw = JointIntegrator(kneel_q(), freeze_after=5)
    robot = SafeRobot(raw, SafetyConfig(stale_state_timeout_s=0.003))
    hold = JointCommand.pd(kneel_q(), 20.0, 1.0)
    run_ticks(robot, 5, hold)
    assert not robot.stopped
    run_ticks(robot, 5, hold)
    assert robot.stopped and "stale state" in (robot.stop_reason or "")
    assert is_damped_stop(raw.received[-1], robot.layer.cfg)
    # Latched: fresh states do not release it.
    raw._frozen = None
    run_ticks(robot, 3, hold)
    assert robot.stopped and is_damped_stop(raw.received[-1], robot.layer.cfg)


def test_late_tick_on_the_wall_clock_trips_the_watchdog():
    clock = {"t": 0.0}
    raw = JointIntegrator(kneel_q())
    robot = SafeRobot(
        raw,
        SafetyConfig(max_tick_gap_s=0.005, stale_state_timeout_s=1.0),
        wall_clock=lambda: clock["t"],
    )
    hold = JointCommand.pd(kneel_q(), 20.0, 1.0)
    for _ in range(5):
        clock["t"] += 0.001
        robot.command(hold)
        robot.step()
    assert not robot.stopped
    clock["t"] += 0.02  # a 20 ms hiccup in the control loop
    robot.command(hold)
    assert "late control tick" in (robot.stop_reason or "")
    assert is_damped_stop(raw.received[-1], robot.layer.cfg)


def test_damped_stop_slows_a_moving_joint():
    raw = JointIntegrator(kneel_q())
    raw.dq[:] = 3.0
    robot = SafeRobot(raw)
    robot.layer.estop.trigger("test")
    speeds = []
    for _ in range(200):
        robot.command(JointCommand.torque(np.full(N_JOINTS, 20.0)))  # ignored: stopped
        speeds.append(float(np.abs(robot.step().dq_rad_s).max()))
    assert speeds[-1] < 0.7 * speeds[0]
    assert all(b <= a + 1e-12 for a, b in itertools.pairwise(speeds))


def test_sigusr1_triggers_the_emergency_stop_before_the_next_tick():
    raw = JointIntegrator(kneel_q())
    estop = EmergencyStop()
    robot = SafeRobot(raw, SafetyLayer(control_dt_s=DT, estop=estop))
    estop.install_signal_handlers()
    try:
        robot.command(JointCommand.pd(kneel_q(), 20.0, 1.0))
        os.kill(os.getpid(), signal.SIGUSR1)
        assert estop.wait(1.0)
        robot.step()  # the stop goes out before this tick, without waiting for a command
        assert is_damped_stop(raw.received[-1], robot.layer.cfg)
        assert "SIGUSR1" in (robot.stop_reason or "")
    finally:
        estop.restore_signal_handlers()
    assert signal.getsignal(signal.SIGUSR1) == signal.SIG_DFL


def test_a_key_triggers_the_emergency_stop():
    estop = EmergencyStop()
    estop.watch_keys(io.StringIO("\n")).join(1.0)
    assert estop.is_set() and estop.reason == "key Enter"
    quiet = EmergencyStop()
    quiet.watch_keys(io.StringIO("")).join(1.0)  # EOF: no terminal, no key press
    assert not quiet.is_set()


def test_arming_and_reset():
    cfg = SafetyConfig(require_arming=True)
    layer = SafetyLayer(cfg, control_dt_s=DT)
    q = kneel_q()
    res = layer.filter(JointCommand.pd(q, 20.0, 1.0), make_state(q))
    assert res.stopped and res.stop_reason == "disarmed"
    layer.arm()
    assert not layer.filter(JointCommand.pd(q, 20.0, 1.0), make_state(q)).stopped
    layer.estop.trigger("test")
    with pytest.raises(SafetyError, match="emergency stop"):
        layer.arm()
    layer.reset()
    assert layer.stop_reason == "disarmed"


def test_dry_run_sends_nothing_and_logs_everything(tmp_path):
    raw = JointIntegrator(kneel_q())
    log = tmp_path / "cmds.jsonl"
    with SafeRobot(raw, dry_run=True, keep_records=True, log_path=log) as robot:
        run_ticks(robot, 4, JointCommand.torque(np.full(N_JOINTS, 50.0)))
    assert raw.received == []
    assert len(robot.records) == 4
    assert all(r.dry_run and "torque" in r.limited for r in robot.records)
    lines = log.read_text().splitlines()
    assert len(lines) == 4
    import json

    rec = json.loads(lines[0])
    np.testing.assert_allclose(rec["torque_nm"], TORQUE_LIMITS_NM)
    np.testing.assert_allclose(rec["requested"]["tau_ff_nm"], 50.0)


def test_kneel_check():
    q = kneel_q()
    ok, msg = check_kneeling(make_state(q))
    assert ok, msg
    q2 = q.copy()
    q2[4] += 0.5
    ok, msg = check_kneeling(make_state(q2))
    assert not ok and "FL_thigh_joint" in msg
    standing = replace(make_state(q), imu_quat_wxyz=np.array([1.0, 0.0, 0.0, 0.0]))
    ok, msg = check_kneeling(standing)
    assert not ok and "elevation" in msg
    assert np.degrees(trunk_elevation_rad(np.array(KNEEL_TRUNK_QUAT))) == pytest.approx(
        85.0, abs=1.0
    )
