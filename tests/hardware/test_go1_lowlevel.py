"""The Go1 low-level adapter against a stand-in for the SDK binding (fake_robot_interface), with
the MuJoCo simulator standing behind the stand-in's UDP link."""

from __future__ import annotations

import fake_robot_interface as fake
import numpy as np
import pytest

from quadcatch.errors import ConfigError, HardwareError
from quadcatch.hardware.go1_lowlevel import (
    LOWLEVEL,
    MOTOR_MODE_SERVO,
    POS_STOP_F,
    SDK_MOTOR_INDEX,
    SDK_MOTOR_NAMES,
    VEL_STOP_F,
    Go1Config,
    Go1LowLevelRobot,
    import_sdk,
)
from quadcatch.robot.go1_constants import JOINT_NAMES, N_JOINTS, kneel_q
from quadcatch.robot.interface import JointCommand
from quadcatch.robot.safety import SafeRobot, SafetyConfig
from quadcatch.sim.world import World


class FakeClock:
    """Episode clock that advances only when slept on."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.t += dt


class SimPlant:
    """The simulator behind the stand-in link: a LowCmd is decoded as the Go1's motors read it
    (PosStopF/VelStopF switch the loops off), each Recv is one control tick later."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.tick = 0
        self.frozen = False

    def apply(self, cmd: fake.LowCmd) -> None:
        m = [cmd.motorCmd[int(i)] for i in SDK_MOTOR_INDEX]
        kp = np.array([x.Kp for x in m])
        kd = np.array([x.Kd for x in m])
        q = np.array([x.q if x.Kp > 0 else 0.0 for x in m])
        dq = np.array([0.0 if x.dq == np.float32(VEL_STOP_F) else x.dq for x in m])
        self.world.robot.command(JointCommand(q, dq, kp, kd, np.array([x.tau for x in m])))

    def read(self, low: fake.LowState) -> None:
        if self.frozen:
            return
        if self.tick > 0:
            self.world.robot.step()
        self.tick += 1
        st = self.world.robot.state()
        for j, i in enumerate(SDK_MOTOR_INDEX):
            ms = low.motorState[int(i)]
            ms.q, ms.dq, ms.tauEst = st.q_rad[j], st.dq_rad_s[j], st.tau_nm[j]
        low.imu.quaternion = [float(np.float32(x)) for x in st.imu_quat_wxyz]
        low.imu.gyroscope = [float(np.float32(x)) for x in st.imu_gyro_rad_s]
        low.imu.accelerometer = [float(np.float32(x)) for x in st.imu_acc_m_s2]
        low.tick = self.tick


@pytest.fixture
def sdk():
    fake.reset()
    yield fake
    fake.reset()


@pytest.fixture(scope="module")
def world() -> World:
    return World()


def test_missing_binding_says_how_to_build_it(monkeypatch):
    monkeypatch.delenv("QUADCATCH_UNITREE_SDK", raising=False)
    with pytest.raises(HardwareError, match=r"PYTHON_BUILD.*docs/hardware.md"):
        import_sdk()
    with pytest.raises(HardwareError, match="not a directory"):
        import_sdk("/nonexistent/unitree_legged_sdk/lib/python/amd64")
    with pytest.raises(HardwareError, match="robot_interface"):
        Go1LowLevelRobot()


def test_config_validated():
    with pytest.raises(ConfigError, match="power_protect_level"):
        Go1Config(power_protect_level=0)
    with pytest.raises(ConfigError, match="local_port"):
        Go1Config(local_port=70000)


def test_motor_index_mapping_is_the_sdk_order():
    assert SDK_MOTOR_NAMES[:3] == ("FR_0", "FR_1", "FR_2")
    assert SDK_MOTOR_NAMES[9:] == ("RL_0", "RL_1", "RL_2")
    for j, name in enumerate(JOINT_NAMES):  # FR_hip_joint ↔ FR_0, ..., RL_calf_joint ↔ RL_2
        leg, k = SDK_MOTOR_NAMES[int(SDK_MOTOR_INDEX[j])].split("_")
        assert name.startswith(leg) and ("hip", "thigh", "calf")[int(k)] in name


def test_state_read_from_lowstate(sdk):
    class Static:
        def apply(self, cmd):
            pass

        def read(self, low):
            for i in range(12):
                low.motorState[i].q = 0.1 * i
                low.motorState[i].dq = -0.01 * i
                low.motorState[i].tauEst = 0.5 * i
            low.imu.quaternion = [0.7373, 0.0, -0.6756, 0.0]
            low.imu.gyroscope = [0.1, 0.2, 0.3]
            low.imu.accelerometer = [9.8, 0.0, 0.1]
            low.tick = 1

    sdk.UDP.plant = Static()
    clock = FakeClock()
    robot = Go1LowLevelRobot(clock=clock, sleep=clock.sleep, sdk=sdk)
    st = robot.state()
    np.testing.assert_allclose(st.q_rad, np.float32(0.1 * np.arange(12)), rtol=1e-6)
    np.testing.assert_allclose(st.tau_nm, 0.5 * np.arange(12), rtol=1e-6)
    np.testing.assert_allclose(st.imu_quat_wxyz, [0.7373, 0.0, -0.6756, 0.0])
    udp = sdk.UDP.instances[0]
    assert (udp.level, udp.local_port, udp.target_ip, udp.target_port) == (
        LOWLEVEL,
        8080,
        "192.168.123.10",
        8007,
    )
    assert sdk.Safety.instances[0].legged_type == sdk.LeggedType.Go1


def test_command_stream_power_protect_and_stop_values(sdk, world):
    world.reset(0)
    sdk.UDP.plant = SimPlant(world)
    clock = FakeClock()
    robot = Go1LowLevelRobot(
        Go1Config(power_protect_level=3), clock=clock, sleep=clock.sleep, sdk=sdk
    )
    q = kneel_q()
    kp = np.full(N_JOINTS, 60.0)
    kd = np.full(N_JOINTS, 2.0)
    kp[3:6] = 0.0  # FL: pure torque
    kd[3:6] = 0.0
    tau = np.linspace(-1.0, 1.0, N_JOINTS)
    robot.command(JointCommand(q, np.zeros(N_JOINTS), kp, kd, tau))
    robot.step()
    udp = sdk.UDP.instances[0]
    assert udp.record.calls[:3] == ["InitCmdData", "Recv", "GetRecv"]
    assert udp.record.calls[3:6] == ["PowerProtect", "SetSend", "Send"]
    assert udp.record.power_protect == [3]
    sent = udp.record.sent[0]
    assert sent.levelFlag == LOWLEVEL
    for j in range(N_JOINTS):
        m = sent.motorCmd[int(SDK_MOTOR_INDEX[j])]
        assert m.mode == MOTOR_MODE_SERVO
        assert m.Kp == pytest.approx(kp[j]) and m.Kd == pytest.approx(kd[j])
        assert m.tau == pytest.approx(tau[j], abs=1e-6)
        if kp[j] > 0:
            assert m.q == pytest.approx(q[j], abs=1e-6) and m.dq == 0.0
        else:
            assert m.q == pytest.approx(POS_STOP_F, rel=1e-6) and m.dq == pytest.approx(VEL_STOP_F)
    assert clock.t == pytest.approx(0.001)  # waited one control period


def test_dry_run_reads_state_and_sends_nothing(sdk, world):
    world.reset(0)
    sdk.UDP.plant = SimPlant(world)
    clock = FakeClock()
    raw = Go1LowLevelRobot(clock=clock, sleep=clock.sleep, sdk=sdk, send_enabled=False)
    robot = SafeRobot(raw, dry_run=True, wall_clock=clock, keep_records=True)
    for _ in range(20):
        robot.command(world.kneel_hold_command())
        robot.step()
    udp = sdk.UDP.instances[0]
    assert "Send" not in udp.record.calls and udp.record.sent == []
    assert raw.n_received == 21 and len(robot.records) == 20


def test_short_episode_through_the_stand_in_matches_the_simulator(sdk):
    """The kneel hold for 0.3 s through SafeRobot → Go1LowLevelRobot → stand-in → simulator
    gives the joint trajectory of the simulator driven directly (to float32 rounding), and the
    stream the stand-in recorded is exactly the safety layer's output."""
    n = 300
    direct = World()
    direct.reset(0)
    q_direct = []
    for _ in range(n):
        direct.robot.command(direct.kneel_hold_command())
        q_direct.append(direct.robot.step().q_rad)

    world = World()
    world.reset(0)
    sdk.UDP.plant = SimPlant(world)
    clock = FakeClock()
    raw = Go1LowLevelRobot(clock=clock, sleep=clock.sleep, sdk=sdk)
    robot = SafeRobot(raw, SafetyConfig(), wall_clock=clock, keep_records=True)
    q_hw = []
    for _ in range(n):
        robot.command(world.kneel_hold_command())
        q_hw.append(robot.step().q_rad)
    assert not robot.stopped, robot.stop_reason
    np.testing.assert_allclose(np.array(q_hw), np.array(q_direct), atol=2e-4)
    assert abs(np.degrees(world.trunk_pitch_rad() - direct.trunk_pitch_rad())) < 0.05
    sent = sdk.UDP.instances[0].record.sent
    assert len(sent) == n
    for rec, low in zip(robot.records, sent, strict=True):
        got = np.array([low.motorCmd[int(i)].tau for i in SDK_MOTOR_INDEX])
        np.testing.assert_allclose(got, rec.sent.tau_ff_nm.astype(np.float32), rtol=1e-6, atol=1e-6)


def test_robot_that_stops_answering_trips_the_watchdog(sdk, world):
    world.reset(0)
    plant = SimPlant(world)
    sdk.UDP.plant = plant
    clock = FakeClock()
    raw = Go1LowLevelRobot(clock=clock, sleep=clock.sleep, sdk=sdk)
    robot = SafeRobot(raw, SafetyConfig(stale_state_timeout_s=0.005), wall_clock=clock)
    for _ in range(10):
        robot.command(world.kneel_hold_command())
        robot.step()
    assert not robot.stopped
    plant.frozen = True  # no new LowState (cable out, robot off)
    for _ in range(10):
        robot.command(world.kneel_hold_command())
        robot.step()
    assert "stale state" in (robot.stop_reason or "")
    last = sdk.UDP.instances[0].record.sent[-1]
    assert all(last.motorCmd[i].Kp == 0.0 for i in range(12))
    assert all(
        last.motorCmd[i].Kd == pytest.approx(robot.layer.cfg.kd_stop_nms_rad) for i in range(12)
    )


def test_guard_sends_damping_when_the_control_loop_hangs(sdk, world):
    world.reset(0)
    sdk.UDP.plant = SimPlant(world)
    clock = FakeClock()
    robot = Go1LowLevelRobot(
        Go1Config(guard_timeout_s=0.05), clock=clock, sleep=clock.sleep, sdk=sdk
    )
    for _ in range(5):
        robot.command(world.kneel_hold_command())
        robot.step()
    assert not robot.guard_check()  # the loop is alive
    clock.t += 0.2  # Python hangs for 200 ms: no step()
    assert robot.guard_check()
    last = sdk.UDP.instances[0].record.sent[-1]
    assert all(
        last.motorCmd[i].Kp == 0.0 and last.motorCmd[i].Kd == pytest.approx(2.0) for i in range(12)
    )
    assert robot.n_guard_stops == 1
    robot.close()
    dry = Go1LowLevelRobot(clock=clock, sleep=clock.sleep, sdk=sdk, send_enabled=False)
    clock.t += 1.0
    assert not dry.guard_check()  # a dry run never sends, not even from the guard
    with pytest.raises(ConfigError, match="guard_timeout_s"):
        Go1Config(guard_timeout_s=0.001)
