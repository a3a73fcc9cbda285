"""The safety layer: limits (property-tested), rate limit, watchdog, emergency stop, dry run."""

from __future__ import annotations

import io
import itertools
import os
import signal
from dataclasses import replace

import mujoco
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


@settings(max_examples=150, deadline=None)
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
@given(
    cmds=st.lists(commands, min_size=1, max_size=4),
    frac=unit,
    dq=speeds,
    scale=st.sampled_from([1e-4, 1e-3, 1e-2, 1.0]),
)
def test_fast_path_equals_the_full_filter(cmds, frac, dq, scale):
    """The shortcut for commands inside every limit gives exactly what the full filter gives."""
    q = JOINT_LOWER_RAD + np.clip(frac, 0.0, 1.0) * (JOINT_UPPER_RAD - JOINT_LOWER_RAD)
    state = make_state(q, dq * scale)
    fast = SafetyLayer(control_dt_s=DT)
    full = SafetyLayer(control_dt_s=DT)
    for c in cmds:
        small = JointCommand(
            q + (c.q_des_rad - q) * scale * 1e-3,
            c.dq_des_rad_s * scale,
            c.kp_nm_rad * scale,
            c.kd_nms_rad * scale,
            c.tau_ff_nm * scale,
        )
        a = fast.filter(small, state)
        b = full._limit(small, state.q_rad, state.dq_rad_s)
        for name in ("q_des_rad", "dq_des_rad_s", "kp_nm_rad", "kd_nms_rad", "tau_ff_nm"):
            np.testing.assert_allclose(
                getattr(a.command, name), getattr(b.command, name), rtol=0, atol=1e-12
            )
        np.testing.assert_allclose(a.torque_nm, b.torque_nm, rtol=1e-12, atol=1e-9)
        if a.limited == ():
            assert b.limited == ()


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
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.array(KNEEL_TRUNK_QUAT, dtype=float))
    trunk_x_world = R.reshape(3, 3)[:, 0]
    elev = trunk_elevation_rad(np.array(KNEEL_TRUNK_QUAT))
    assert elev == pytest.approx(np.arcsin(trunk_x_world[2]), abs=1e-4)  # rounded quaternion
    assert 60.0 < np.degrees(elev) < 90.0  # nose up


# ---------------------------------------------------------------------------------------------
# Against the simulator (B's World / SimRobot)
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def world():
    from quadcatch.sim.world import World

    return World()


def test_kneel_hold_passes_untouched_after_the_first_tick(world):
    """The sim's own hold is inside every limit but one: on the first tick its calf targets may
    be farther from where the settled calves are (≈ 0.025 rad) than one tick of the target rate
    limit (20 rad/s · 1 ms); from then on it passes unchanged, and the run stays within
    1e-4 rad of the bare SimRobot's."""
    world.reset(0)
    bare = []
    for _ in range(300):
        world.robot.command(world.kneel_hold_command())
        bare.append(world.robot.step().q_rad)
    world.reset(0)
    robot = SafeRobot(world.robot, keep_records=True)
    safe = []
    for _ in range(300):
        robot.command(world.kneel_hold_command())
        safe.append(robot.step().q_rad)
    np.testing.assert_allclose(np.array(safe), np.array(bare), atol=1e-4)
    assert robot.records[0].limited in ((), ("target_rate",))
    assert all(r.limited == () for r in robot.records[1:])
    assert robot.layer.n_fast >= 299
    assert not robot.stopped


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_whatever_the_pipeline_asks_nothing_beyond_a_limit_reaches_the_simulator(world, seed):
    """Random, wildly out-of-range commands for 80 ticks on the simulated Go1: every command that
    left satisfied the limits at its state, and the torque the actuators applied stayed within
    the Go1's limits."""
    rng = np.random.default_rng(seed)
    world.reset(seed % 1000)
    cfg = SafetyConfig(torque_limit_fraction=0.6)
    robot = SafeRobot(world.robot, cfg, keep_records=True)
    prev = None
    for _ in range(80):
        st_now = robot.state()
        cmd = JointCommand(
            st_now.q_rad + rng.normal(0, 3.0, N_JOINTS),
            rng.normal(0, 100.0, N_JOINTS),
            np.abs(rng.normal(0, 1000.0, N_JOINTS)),
            np.abs(rng.normal(0, 50.0, N_JOINTS)),
            rng.normal(0, 200.0, N_JOINTS),
        )
        robot.command(cmd)
        sent = robot.records[-1].sent
        q_meas = np.clip(st_now.q_rad, cfg.soft_lower_rad, cfg.soft_upper_rad)
        q_ref = q_meas if prev is None else np.where(prev.kp_nm_rad > 0, prev.q_des_rad, q_meas)
        check_invariants(cfg, sent, st_now, q_ref)
        prev = sent
        after = robot.step()
        assert np.all(np.abs(after.tau_nm) <= cfg.torque_max_nm + 1e-6)


def test_watchdog_trip_in_the_simulator_brings_a_damped_stop(world):
    """A 20 ms stall of the control loop (wall clock) while the legs move: the damped stop goes
    out, and the joints' speed decays under it instead of following the old command."""
    world.reset(0)
    clock = {"t": 0.0}
    robot = SafeRobot(
        world.robot, SafetyConfig(stale_state_timeout_s=1.0), wall_clock=lambda: clock["t"]
    )
    swing = world.kneel_hold_command()
    q_swing = swing.q_des_rad.copy()
    q_swing[1] += 0.4  # FR thigh target moved: the leg swings
    push = JointCommand.pd(q_swing, 60.0, 2.0, tau_ff_nm=swing.tau_ff_nm)
    for _ in range(40):
        clock["t"] += 0.001
        robot.command(push)
        robot.step()
    assert not robot.stopped
    clock["t"] += 0.020
    robot.command(push)
    assert "late control tick" in (robot.stop_reason or "")
    speeds = []
    for _ in range(150):
        clock["t"] += 0.001
        robot.command(push)
        speeds.append(float(np.abs(robot.step().dq_rad_s[:3]).max()))
    assert is_damped_stop(robot.last_sent, robot.layer.cfg)
    assert max(speeds[-20:]) < 1.0


@settings(max_examples=150, deadline=None)
@given(
    cmds=st.lists(commands, min_size=1, max_size=6),
    fracs=st.lists(unit, min_size=1, max_size=6),
    dq=speeds,
    scales=st.lists(st.sampled_from([0.0, 1e-4, 1e-3, 1e-2, 1.0]), min_size=1, max_size=6),
)
def test_the_compiled_check_gives_the_same_bits_as_the_python_loop(cmds, fracs, dq, scales):
    """``SafetyLayer(compiled=True)`` (the compiled tick path's): every result the same, bit
    for bit, over sequences of commands that pass and commands that are limited (the previous
    targets carried from tick to tick either way)."""
    ref, fast = SafetyLayer(control_dt_s=DT), SafetyLayer(control_dt_s=DT, compiled=True)
    for i, c in enumerate(cmds):
        frac, scale = fracs[i % len(fracs)], scales[i % len(scales)]
        q = JOINT_LOWER_RAD + np.clip(frac, 0.0, 1.0) * (JOINT_UPPER_RAD - JOINT_LOWER_RAD)
        state = make_state(q, dq * scale, t_s=i * DT)
        cmd = JointCommand(
            q + (c.q_des_rad - q) * scale * 1e-3, c.dq_des_rad_s * scale, c.kp_nm_rad * scale,
            c.kd_nms_rad * scale, c.tau_ff_nm * scale,
        )  # fmt: skip
        a, b = ref.filter(cmd, state), fast.filter(cmd, state)
        assert a.limited == b.limited and a.stopped == b.stopped
        assert a.torque_nm.tobytes() == b.torque_nm.tobytes()
        for name in ("q_des_rad", "dq_des_rad_s", "kp_nm_rad", "kd_nms_rad", "tau_ff_nm"):
            assert getattr(a.command, name).tobytes() == getattr(b.command, name).tobytes()
    assert ref.n_fast == fast.n_fast


def test_the_compiled_check_refuses_a_nan_state_as_the_python_loop_does():
    q = kneel_q()
    for compiled in (False, True):
        layer = SafetyLayer(control_dt_s=DT, compiled=compiled)
        bad = q.copy()
        bad[4] = np.nan
        res = layer.filter(JointCommand.pd(q, 20.0, 1.0), make_state(bad))
        assert layer.n_fast == 0 and res.stopped and "non-finite" in str(res.stop_reason)
